"""The runner: atomic report folder, resume from the work folder, escaping, manifest.

These tests run the runner with a small kind defined here (a closed form: the area of
a circle of each trunk diameter of the study) so they do not depend on other layers.
"""

import json
import sys
import types
from html.parser import HTMLParser

import numpy as np
import pandas as pd
import pytest

from headopt.cli import main
from headopt.study import StudyRunError, run_study
from headopt.study.kinds import KIND_MODULES, KindResult
from headopt.study.runner import work_folder_of

from .test_validate import BASE

FAIL_AT = {"index": None}
COMPUTED: list[int] = []


def _check(study, doc):
    return []


def _used_fields(study):
    return {"cadh_map": "the diameters", "parameters": "unused here"}


def _run(study, ctx):
    import matplotlib.pyplot as plt

    spec = study.cadh_map
    d = np.linspace(spec.trunk_diameters.start, spec.trunk_diameters.stop,
                    spec.trunk_diameters.num)
    values = []
    for i, di in enumerate(d):
        stored = ctx.store_dir / f"{i}.json"
        if stored.exists():
            values.append(json.loads(stored.read_text())["area"])
            continue
        if FAIL_AT["index"] == i:
            raise RuntimeError("evaluation crashed")
        area = float(np.pi * di**2 / 4)
        stored.write_text(json.dumps({"area": area}))
        COMPUTED.append(i)
        values.append(area)
    table = pd.DataFrame({"trunk_diameter_m": d, "area_m2": values})
    fig, ax = plt.subplots()
    ax.plot(d, values)
    return KindResult(tables={"areas": table}, figures={"area <b>plot</b>": fig},
                      summary={"total_area_m2": float(sum(values)), "bad": float("nan")},
                      warnings=["1 sample <i>failed</i>"], references=["circle area"])


@pytest.fixture
def fake_kind(monkeypatch):
    module = types.ModuleType("headopt_test_fake_kind")
    module.check, module.run, module.used_fields = _check, _run, _used_fields
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(KIND_MODULES, "cadh_map", module.__name__)
    FAIL_AT["index"] = None
    COMPUTED.clear()
    return module


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.links, self.scripts = [], [], 0
        self.text = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.imgs.append(attrs["src"])
        if tag == "a":
            self.links.append(attrs["href"])
        if tag == "script":
            self.scripts += 1

    def handle_data(self, data):
        self.text.append(data)


def _study(tmp_path, text=BASE):
    path = tmp_path / "s.yaml"
    path.write_text(text.replace("description: validation test",
                                 "description: <script>alert('x')</script> & co"))
    return path


def test_run_writes_every_report_file(tmp_path, fake_kind):
    out = run_study(_study(tmp_path), reports_dir=tmp_path / "reports", progress=None)
    folder = tmp_path / "reports" / "check"
    assert out.folder == folder
    for name in ("report.html", "summary.json", "manifest.json", "study.yaml",
                 "results/areas.parquet", "results/areas.csv", "figures/area_b_plot_b.png",
                 "figures/area_b_plot_b.svg"):
        assert (folder / name).is_file(), name
    table = pd.read_parquet(folder / "results/areas.parquet")
    np.testing.assert_allclose(table["area_m2"], np.pi * table["trunk_diameter_m"] ** 2 / 4,
                               rtol=1e-15)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["bad"] is None  # NaN never escapes silently: null plus a warning
    assert any("summary value bad" in w for w in out.warnings)
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["seed"] == 7 and len(manifest["study_file_sha256"]) == 64
    assert manifest["versions"]["numpy"] == np.__version__
    assert set(manifest["timings_s"]) >= {"validate", "run", "report", "total"}
    assert manifest["host"]["cpu_count"] >= 1
    assert not work_folder_of(folder).exists()


def test_html_is_escaped_and_every_referenced_file_exists(tmp_path, fake_kind):
    out = run_study(_study(tmp_path), reports_dir=tmp_path, progress=None)
    page = (out.folder / "report.html").read_text()
    parser = _Collect()
    parser.feed(page)
    assert parser.scripts == 0  # the user's <script> is text, not a tag
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert "<b>plot</b>" not in page and "<i>failed</i>" not in page
    assert parser.imgs and all(src.startswith("data:image/png;base64,") for src in parser.imgs)
    import base64
    for src in parser.imgs:
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert parser.links
    for href in parser.links:
        assert (out.folder / href).is_file(), href


def test_failed_run_leaves_no_report_folder_and_resumes(tmp_path, fake_kind):
    path = _study(tmp_path)
    FAIL_AT["index"] = 5
    with pytest.raises(StudyRunError, match="evaluation crashed"):
        run_study(path, reports_dir=tmp_path / "r", progress=None)
    folder = tmp_path / "r" / "check"
    assert [p.name for p in folder.iterdir()] == [".headopt-run"]  # no report file yet
    assert COMPUTED == [0, 1, 2, 3, 4]
    FAIL_AT["index"] = None
    out = run_study(path, reports_dir=tmp_path / "r", progress=None)
    assert out.resumed
    assert COMPUTED == [0, 1, 2, 3, 4, 5, 6, 7]  # nothing stored was computed again
    assert json.loads((out.folder / "manifest.json").read_text())["resumed"] is True


def test_changed_study_does_not_resume_a_stale_run(tmp_path, fake_kind):
    path = _study(tmp_path)
    FAIL_AT["index"] = 3
    with pytest.raises(StudyRunError):
        run_study(path, reports_dir=tmp_path, progress=None)
    FAIL_AT["index"] = None
    COMPUTED.clear()
    out = run_study(path, reports_dir=tmp_path, overrides={"cadh_map.trunk_diameters.num": 4},
                    progress=None)
    assert not out.resumed and COMPUTED == [0, 1, 2, 3]


def test_rerun_replaces_the_old_report(tmp_path, fake_kind):
    path = _study(tmp_path)
    run_study(path, reports_dir=tmp_path, progress=None)
    out = run_study(path, reports_dir=tmp_path, progress=None,
                    overrides={"cadh_map.trunk_diameters.num": 3})
    assert len(pd.read_csv(out.folder / "results/areas.csv")) == 3
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    assert [p.name for p in out.folder.iterdir() if p.name.startswith(".")] == []


def test_report_command_rebuilds_from_stored_results(tmp_path, fake_kind, capsys):
    out = run_study(_study(tmp_path), reports_dir=tmp_path, progress=None)
    before = (out.folder / "report.html").read_text()
    (out.folder / "report.html").unlink()
    assert main(["report", str(out.folder)]) == 0
    assert (out.folder / "report.html").read_text() == before
    assert main(["report", str(tmp_path / "nothing")]) == 2  # bad input: a missing folder
    assert "not a headopt report folder" in capsys.readouterr().err


def test_cli_run_with_out_and_set(tmp_path, fake_kind, capsys):
    target = tmp_path / "elsewhere"
    rc = main(["run", str(_study(tmp_path)), "--out", str(target), "--set",
               "cadh_map.trunk_diameters.num=5"])
    captured = capsys.readouterr()
    assert rc == 0
    assert str(target / "report.html") in captured.out
    assert "[headopt]" in captured.err  # progress messages
    assert len(pd.read_csv(target / "results/areas.csv")) == 5
    assert main(["run", str(tmp_path / "missing.yaml")]) == 2  # bad input
    assert "does not exist" in capsys.readouterr().err


def test_same_study_gives_identical_results(tmp_path, fake_kind):
    a = run_study(_study(tmp_path), out=tmp_path / "a", progress=None)
    b = run_study(_study(tmp_path), out=tmp_path / "b", progress=None)
    for name in ("results/areas.csv", "summary.json", "figures/area_b_plot_b.svg"):
        assert (a.folder / name).read_bytes() == (b.folder / name).read_bytes(), name
