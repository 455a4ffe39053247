"""An interrupted study: one line, exit 130, what was stored kept; the run store's rows.

The runner is driven with a small kind defined here that stores rows in the results
store of its work folder (as every kind does) and is then interrupted, so these tests do
not depend on the simulator.
"""

import json
import os
import signal
import sys
import types

import numpy as np
import pandas as pd
import pytest

from headopt.cli import main
from headopt.sim.result import EVENT_COLUMNS, SimulationResult
from headopt.study.interrupt import EXIT_INTERRUPTED, StudyInterrupted
from headopt.study.kinds import KIND_MODULES, KindResult
from headopt.study.kinds.runstore import RunStore, run_key
from headopt.study.kinds.simulation import build_head
from headopt.study.runner import run_study, work_folder_of
from headopt.uq.store import ResultStore

from .test_validate import BASE

HOW = {"signal": None, "rows": 3}


def _run(study, ctx):
    with ResultStore(ctx.store_dir / "evaluations.sqlite") as db:
        for i in range(HOW["rows"]):
            db.write([(f"key{i}", i, "ok", None, {"y": float(i)}, 0.0)])
    if HOW["signal"] == "raise":
        raise KeyboardInterrupt
    if HOW["signal"] is not None:
        os.kill(os.getpid(), HOW["signal"])
    return KindResult(summary={"rows": HOW["rows"]})


@pytest.fixture
def interrupted_kind(monkeypatch, tmp_path):
    module = types.ModuleType("headopt_test_interrupted_kind")
    module.check, module.run = (lambda study, doc: []), _run
    module.used_fields = lambda study: {"cadh_map": "the sweep", "parameters": "stresses"}
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(KIND_MODULES, "cadh_map", module.__name__)
    HOW.update(signal=None, rows=3)
    path = tmp_path / "s.yaml"
    path.write_text(BASE)
    return path


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_ctrl_c_ends_the_run_with_one_line_and_exit_130(interrupted_kind, tmp_path, capsys):
    HOW["signal"] = signal.SIGINT
    rc = main(["run", str(interrupted_kind), "--reports-dir", str(tmp_path / "r"), "-q"])
    assert rc == EXIT_INTERRUPTED == 130
    work = work_folder_of((tmp_path / "r" / "check").resolve())
    line = _one_line(capsys.readouterr().err)
    assert line == (f"headopt run: interrupted: 3 finished units of work stored in {work}; "
                    "run the same command again to resume")
    assert not (tmp_path / "r" / "check" / "report.html").exists()  # no report yet
    assert json.loads((work / "state.json").read_text())["fingerprint"]
    # the same command resumes: the stored rows are still there
    HOW["signal"] = None
    assert main(["run", str(interrupted_kind), "--reports-dir", str(tmp_path / "r"),
                 "-q"]) == 0
    with ResultStore(tmp_path / "r" / "check" / "store" / "evaluations.sqlite") as db:
        assert len(db) == 3


def test_sigterm_is_handled_like_ctrl_c_and_the_handler_restored(interrupted_kind, tmp_path,
                                                                 capsys):
    before = signal.getsignal(signal.SIGTERM)
    HOW.update(signal=signal.SIGTERM, rows=1)
    rc = main(["run", str(interrupted_kind), "--reports-dir", str(tmp_path / "r"), "-q"])
    assert rc == 130
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("headopt run: stopped by SIGTERM: 1 finished unit of work stored")
    assert signal.getsignal(signal.SIGTERM) is before


def test_run_study_raises_study_interrupted_with_what_was_stored(interrupted_kind, tmp_path):
    HOW.update(signal="raise", rows=2)
    with pytest.raises(StudyInterrupted) as info:
        run_study(interrupted_kind, reports_dir=tmp_path / "r", progress=None)
    assert info.value.stored == 2
    assert info.value.signal_name == "SIGINT"
    assert info.value.work_folder == work_folder_of((tmp_path / "r" / "check").resolve())
    assert isinstance(info.value, KeyboardInterrupt)  # Ctrl-C semantics kept for notebooks


def _result(stalls: float) -> SimulationResult:
    ts = pd.DataFrame({"time_s": np.arange(5) * 0.01,
                       "total_power_kW": np.array([0.0, 1 / 3, np.pi, 2.5e-17, 7.0]),
                       "slipping": [False, True, False, False, True]})
    events = pd.DataFrame([["stall", "run", -1, 0.1, 0.2, np.nan, np.nan, "stall"],
                           ["branch", "upper_knife_left", 3, 0.0, 0.05, 1.25e4, 3.5,
                            "diameter 19 mm"]], columns=list(EVENT_COLUMNS))
    meta = {"trunk": "oak 12.3 m", "stem_end": {"position_m": 1 / 7, "large_branch": None},
            "logs": [{"log": 0, "cut_m": 0.0, "stalls": stalls}], "branches": np.int64(4),
            "wall_time_s": 1.5, "candidates": (0.1, 0.2)}
    return SimulationResult(True, None, {"stalls": stalls, "peak_power_kW": 1 / 3},
                            ts, events, {"motor_J": 2 / 3}, meta, {"outline": [1, 2]})


def test_a_stored_run_reads_back_bit_for_bit(tmp_path):
    res = _result(1.0)
    with RunStore(tmp_path / "evaluations.sqlite") as runs:
        runs.save("k1", 0, res)
        assert runs.stored(["k1", "k2"]) == {"k1"}
        back = runs.load(["k1", "k2"])["k1"]
    pd.testing.assert_frame_equal(back.timeseries, res.timeseries, check_exact=True)
    pd.testing.assert_frame_equal(back.events, res.events, check_exact=True)
    assert back.kpis == res.kpis and back.energy == res.energy
    # meta as JSON: tuples become lists and numpy scalars Python ones, floats exact
    assert back.meta == {**res.meta, "branches": 4, "candidates": [0.1, 0.2]}
    assert back.geometry == {}  # the animation's geometry is not kept


def test_a_run_missing_its_frames_is_not_taken_as_stored(tmp_path):
    with RunStore(tmp_path / "evaluations.sqlite") as runs:
        runs.save("k1", 0, _result(0.0))
        (tmp_path / "runs" / "k1.events.parquet").unlink()
        assert runs.stored(["k1"]) == set()


def test_the_run_key_changes_with_every_input():
    from headopt.sim.api import as_trunk
    from headopt.trees import paper_standard_trunk

    trunk = as_trunk(paper_standard_trunk())
    head = build_head("kesla25rh_like")
    settings = {"feed_speed": 4.0, "drive": "ideal", "dt": 2.5e-4, "params": {"a": 1.0}}
    key = run_key(head, trunk, settings)
    assert key == run_key(build_head("kesla25rh_like"), as_trunk(paper_standard_trunk()),
                          dict(settings))
    changed = [run_key(build_head("kesla25rh_like", {"knife_friction": 0.31}), trunk,
                       settings),
               run_key(build_head("articulated"), trunk, settings),
               run_key(head, trunk, {**settings, "dt": 1e-3}),
               run_key(head, trunk, {**settings, "params": {"a": np.nextafter(1.0, 2)}}),
               run_key(head, trunk, {**settings, "drive": "torque_limited"})]
    assert len({key, *changed}) == 1 + len(changed)
