"""numba gets a writable cache folder when neither the sources nor the user's cache are.

A wheel installed in a read-only site-packages, run by an account without a writable home:
numba would refuse ``cache=True`` at import ("no locator available"). The folders are made
unwritable by putting them under a regular file (that holds even for root).
"""

import os
import tempfile

import numba
import pytest

from headopt.sim.numba_cache import ensure_cache_dir, writable


@pytest.fixture
def blocked(tmp_path, monkeypatch):
    """Sources and the user's cache unwritable, numba's own setting empty."""
    plain = tmp_path / "plain-file"
    plain.write_text("not a folder")
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(numba.config, "CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(plain / "cache"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    return plain / "sim"


def test_writable_tells_a_folder_from_a_path_under_a_file(tmp_path):
    assert writable(tmp_path / "new" / "deep")
    assert (tmp_path / "new" / "deep").is_dir() and not any((tmp_path / "new" / "deep").iterdir())
    (tmp_path / "f").write_text("x")
    assert not writable(tmp_path / "f" / "sub")


def test_a_temporary_folder_when_nothing_else_is_writable(blocked, tmp_path):
    got = ensure_cache_dir(blocked)
    uid = os.getuid() if hasattr(os, "getuid") else 0
    assert got == str(tmp_path / "tmp" / f"headopt-numba-{uid}")
    assert numba.config.CACHE_DIR == got and os.path.isdir(got)
    assert os.stat(got).st_mode & 0o777 == 0o700


def test_a_temporary_folder_others_can_write_is_not_used(blocked, tmp_path):
    uid = os.getuid() if hasattr(os, "getuid") else 0
    shared = tmp_path / "tmp" / f"headopt-numba-{uid}"
    shared.mkdir()
    shared.chmod(0o777)
    assert ensure_cache_dir(blocked) is None
    assert numba.config.CACHE_DIR == ""


def test_numba_keeps_its_own_places(blocked, tmp_path, monkeypatch):
    sources = tmp_path / "sources"
    sources.mkdir()
    assert ensure_cache_dir(sources) is None  # beside the sources
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "home-cache"))
    assert ensure_cache_dir(blocked) is None  # the user's cache folder
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocked / "cache"))
    assert ensure_cache_dir(blocked) is None  # the user's own setting
    assert numba.config.CACHE_DIR == ""
