"""The shipped data is package data: found through importlib.resources, all of it in a wheel.

``headopt.params.data_dir`` is the one locator of the shipped data (``src/headopt/data``).
These tests check that it resolves inside the ``headopt`` package, that every folder the
code builds from it exists there and that every file of it is covered by the package-data
globs of ``pyproject.toml`` (so a wheel, a non-editable install, carries it all: the CI
job ``wheel`` installs one and runs the quickstart outside the repository), and that
``HEADOPT_DATA`` overrides it.
"""

from __future__ import annotations

import importlib.resources
import re
import shutil
import tomllib
from pathlib import Path

import pytest

from headopt.head import available_heads, load_head
from headopt.opt.problem import available_design_problems, design_dir
from headopt.params import available_parameter_sets, data_dir, load_parameter_set
from headopt.trees.paper_standard import paper_standard_file
from headopt.trees.species import available_species, load_species

ROOT = Path(__file__).resolve().parents[3]
PACKAGE = ROOT / "src" / "headopt"
# a folder of the data named in the code: data_dir() / "x", or os.path.join(data_dir(), "x")
_USE = re.compile(r"data_dir\(\)(?:\.resolve\(\))?\s*/\s*\"([^\"]+)\""
                  r"|data_dir\(\)\),\s*\"([^\"]+)\"")


@pytest.fixture
def shipped(monkeypatch):
    monkeypatch.delenv("HEADOPT_DATA", raising=False)
    return data_dir()


def _data_files() -> set[str]:
    """Every file under the data folder, relative to the package (``data/x/y.yaml``)."""
    return {p.relative_to(PACKAGE).as_posix() for p in (PACKAGE / "data").rglob("*")
            if p.is_file() and "__pycache__" not in p.parts}


def test_data_dir_is_the_packages_data_folder(shipped):
    assert shipped == Path(str(importlib.resources.files("headopt") / "data"))
    assert shipped.resolve() == (PACKAGE / "data").resolve()  # the tree under test


def test_every_folder_the_code_reads_is_shipped(shipped):
    used = set()
    for path in PACKAGE.rglob("*.py"):
        for match in _USE.finditer(path.read_text(encoding="utf-8")):
            used.add(match.group(1) or match.group(2))
    # parameters, heads, species, trunks, design (and whatever a new loader adds)
    assert {"parameters", "heads", "species", "trunks", "design"} <= used, used
    for folder in used:
        files = list((shipped / folder).glob("*.yaml"))
        assert files, f"data_dir() / {folder!r} holds no YAML file"


def test_every_shipped_file_loads_through_its_loader(shipped):
    params = available_parameter_sets()
    assert {"paper_reference", "rollers", "knives", "spikes", "steel", "calibrated_oak",
            "wood_handbook_green", "wood_handbook_dry"} <= set(params)
    for name in params:
        assert load_parameter_set(name).data, name
    assert {"kesla25rh_like", "articulated"} <= set(available_heads())
    for name in available_heads():
        assert load_head(name).name == name
    assert {"oak", "beech", "chestnut", "ash"} <= set(available_species())
    for name in available_species():
        assert load_species(name).name == name
    assert "harvester_head" in available_design_problems()
    assert design_dir().parent == shipped
    assert paper_standard_file().is_file() and paper_standard_file().parent.parent == shipped


def test_package_data_globs_cover_every_data_file():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    tool = config["tool"]["setuptools"]
    # only the globs count (no MANIFEST.in or version-control file list decides)
    assert tool["include-package-data"] is False
    # the data folders are not packages: a Python file there would not be shipped
    assert "headopt.data*" in tool["packages"]["find"]["exclude"]
    globs = tool["package-data"]["headopt"]
    covered = {p.relative_to(PACKAGE).as_posix() for g in globs for p in PACKAGE.glob(g)}
    files = _data_files()
    assert len(files) >= 25  # 8 parameter sets, 2 heads, 4 species, 1 trunk, 3 designs, ...
    assert files <= covered, f"not in the wheel: {sorted(files - covered)}"
    assert not [f for f in files if f.endswith(".py")]
    assert "py.typed" in covered


def test_headopt_data_overrides_the_shipped_folder(shipped, monkeypatch, tmp_path):
    shutil.copytree(shipped / "parameters", tmp_path / "parameters")
    steel = tmp_path / "parameters" / "steel.yaml"
    text = steel.read_text(encoding="utf-8")
    assert text.count("{value: 900 MPa,") == 1
    steel.write_text(text.replace("{value: 900 MPa,", "{value: 901 MPa,"), encoding="utf-8")
    monkeypatch.setenv("HEADOPT_DATA", str(tmp_path))
    assert data_dir() == tmp_path
    got = load_parameter_set("steel")
    ref = load_parameter_set(shipped / "parameters" / "steel.yaml")
    changed = {k: (ref[k], got[k]) for k in ref if ref[k] != got[k]}
    assert changed and all(v == (900e6, 901e6) for v in changed.values()), changed

def test_headopt_data_naming_no_folder_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.setenv("HEADOPT_DATA", str(tmp_path / "absent"))
    with pytest.raises(FileNotFoundError, match="HEADOPT_DATA=.*absent.* is not a folder"):
        data_dir()
