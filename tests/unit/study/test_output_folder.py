"""headopt never deletes a file it did not write: the output folder rules of ``run``.

The runs use the small closed-form kind of ``test_runner`` (the ``fake_kind`` fixture), so
these tests exercise only the runner and :mod:`headopt.study.outfolder`.
"""

import json
import os
import stat

import pandas as pd
import pytest

from headopt.cli import main
from headopt.study import StudyRunError, run_study
from headopt.study.outfolder import WORK_NAME, OutputFolderError, check_output_folder

from .test_runner import FAIL_AT, _study, fake_kind  # noqa: F401  (the fixture)

pytestmark = pytest.mark.usefixtures("fake_kind")


def _tree(folder):
    """Every path below ``folder`` with its content (files) or ``<dir>``/``-> target``."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = os.path.join(root, name)
            rel = os.path.relpath(path, folder)
            if os.path.islink(path):
                out[rel] = "-> " + os.readlink(path)
            elif os.path.isdir(path):
                out[rel] = "<dir>"
            else:
                with open(path, "rb") as f:
                    out[rel] = f.read()
    return out


def _report_names(folder):
    manifest = json.loads((folder / "manifest.json").read_text())
    return set(manifest["files"])


def test_a_folder_of_someone_elses_files_is_refused_and_untouched(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "sub").mkdir(parents=True)
    (out / "thesis.tex").write_text("draft")
    (out / "sub" / "data.csv").write_text("1,2")
    before = _tree(out)
    rc = main(["run", str(_study(tmp_path)), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert str(out) in err and "not empty and holds no headopt report" in err
    assert "thesis.tex" in err and "--out" in err  # names what is there and what to do
    assert err.count("not empty") == 1
    assert _tree(out) == before  # nothing created, nothing removed


def test_out_dot_in_a_scratch_folder_keeps_the_study_file(tmp_path, monkeypatch, capsys):
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    study = _study(scratch)  # the study file lives in the folder itself
    monkeypatch.chdir(scratch)
    before = _tree(scratch)
    assert main(["run", study.name, "--out", "."]) == 2
    assert _tree(scratch) == before
    assert [p.name for p in tmp_path.iterdir()] == ["scratch"]  # nothing beside it either


def test_a_new_nested_folder_and_an_empty_folder_are_used(tmp_path):
    nested = tmp_path / "a" / "b" / "c"
    out = run_study(_study(tmp_path), out=nested, progress=None)
    assert (nested / "report.html").is_file() and out.folder == nested
    empty = tmp_path / "empty"
    empty.mkdir()
    run_study(_study(tmp_path), out=empty, progress=None)
    assert (empty / "report.html").is_file()
    assert not (empty / WORK_NAME).exists()
    assert check_output_folder(empty).kind == "report"


def test_rerun_replaces_listed_files_and_keeps_a_users_files(tmp_path):
    path = _study(tmp_path)
    out = tmp_path / "rep"
    run_study(path, out=out, progress=None)
    listed = _report_names(out)
    assert {"report.html", "summary.json", "manifest.json", "results/areas.csv"} <= listed
    (out / "notes.md").write_text("my notes")
    (out / "figures" / "my_sketch.png").write_bytes(b"\x89PNG mine")
    (out / "mine").mkdir()
    (out / "mine" / "x.txt").write_text("x")
    (out / "report.html").write_text("edited by the user")  # a listed file: headopt's
    run_study(path, out=out, progress=None, overrides={"cadh_map.trunk_diameters.num": 3})
    assert (out / "notes.md").read_text() == "my notes"
    assert (out / "figures" / "my_sketch.png").read_bytes() == b"\x89PNG mine"
    assert (out / "mine" / "x.txt").read_text() == "x"
    assert "edited by the user" not in (out / "report.html").read_text()
    assert len(pd.read_csv(out / "results" / "areas.csv")) == 3
    assert not (out / WORK_NAME).exists()
    # every file the manifest lists exists, and it lists none of the user's
    names = _report_names(out)
    assert all((out / n).is_file() for n in names)
    assert not names & {"notes.md", "figures/my_sketch.png", "mine/x.txt"}


def test_a_file_the_new_report_no_longer_has_is_removed_only_if_listed(tmp_path, monkeypatch):
    path = _study(tmp_path)
    out = tmp_path / "rep"
    run_study(path, out=out, progress=None)
    # pretend the old report also wrote results/old.csv (listed) and the user wrote
    # results/kept.csv (not listed)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["files"].append("results/old.csv")
    (out / "manifest.json").write_text(json.dumps(manifest))
    (out / "results" / "old.csv").write_text("old")
    (out / "results" / "kept.csv").write_text("mine")
    run_study(path, out=out, progress=None)
    assert not (out / "results" / "old.csv").exists()
    assert (out / "results" / "kept.csv").read_text() == "mine"


def test_a_tampered_manifest_cannot_reach_outside_the_folder(tmp_path):
    path = _study(tmp_path)
    out = tmp_path / "rep"
    run_study(path, out=out, progress=None)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["files"] += ["../victim.txt", str(victim), ".headopt-run/x"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    run_study(path, out=out, progress=None)
    assert victim.read_text() == "precious"


def test_symbolic_links_are_never_followed_to_delete(tmp_path):
    path = _study(tmp_path)
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    run_study(path, out=link, progress=None)  # an output folder given as a link: used
    assert (real / "report.html").is_file()
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "keep.csv").write_text("keep")
    (real / "my_link").symlink_to(outside / "keep.csv")   # a user's link in the folder
    # the user replaced a listed report file by a link to a file of theirs
    (real / "study.yaml").unlink()
    (real / "study.yaml").symlink_to(outside / "keep.csv")
    run_study(path, out=link, progress=None)
    assert (outside / "keep.csv").read_text() == "keep"
    assert (real / "my_link").is_symlink()
    # a listed folder replaced by a link to the user's folder: refused, nothing written
    # through it
    import shutil
    shutil.rmtree(real / "results")
    (real / "results").symlink_to(outside, target_is_directory=True)
    with pytest.raises(OutputFolderError, match="symbolic link"):
        run_study(path, out=link, progress=None)
    assert sorted(p.name for p in outside.iterdir()) == ["keep.csv"]


def test_read_only_files_of_the_user_are_kept(tmp_path):
    path = _study(tmp_path)
    out = tmp_path / "rep"
    run_study(path, out=out, progress=None)
    mine = out / "final.pdf"
    mine.write_bytes(b"%PDF mine")
    mine.chmod(stat.S_IRUSR)
    (out / "summary.json").chmod(stat.S_IRUSR)  # a listed file made read-only: replaced
    run_study(path, out=out, progress=None)
    assert mine.read_bytes() == b"%PDF mine"
    assert json.loads((out / "summary.json").read_text())["total_area_m2"] > 0


def test_a_file_as_output_folder_is_refused(tmp_path, capsys):
    target = tmp_path / "report.txt"
    target.write_text("not a folder")
    assert main(["run", str(_study(tmp_path)), "--out", str(target)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert target.read_text() == "not a folder"


def test_an_interrupted_run_in_a_folder_with_user_files_resumes(tmp_path):
    path = _study(tmp_path)
    out = tmp_path / "rep"
    FAIL_AT["index"] = 4
    with pytest.raises(StudyRunError):
        run_study(path, out=out, progress=None)
    (out / "notes.md").write_text("written while it was stopped")
    FAIL_AT["index"] = None
    outcome = run_study(path, out=out, progress=None)
    assert outcome.resumed
    assert (out / "notes.md").read_text() == "written while it was stopped"


def test_manifest_records_headopt_version_and_commit(tmp_path):
    import headopt

    run_study(_study(tmp_path), out=tmp_path / "rep", progress=None)
    manifest = json.loads((tmp_path / "rep" / "manifest.json").read_text())
    rev = manifest["headopt"]
    assert rev["version"] == headopt.__version__
    src = os.path.dirname(os.path.dirname(os.path.dirname(headopt.__file__)))
    if os.path.isdir(os.path.join(src, ".git")) or os.path.isfile(os.path.join(src, ".git")):
        assert len(rev["commit"]) == 40 and int(rev["commit"], 16) >= 0
        assert isinstance(rev["dirty"], bool)
    else:  # an installed wheel: no checkout to name
        assert rev["commit"] is None
