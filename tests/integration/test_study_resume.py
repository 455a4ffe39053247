"""Every study kind resumes: interrupted at a known point, rerun, equal to an uninterrupted run.

Each study runs at reduced size (overrides). The interrupt comes from the results
store's testing hook (``HEADOPT_TEST_SIGNAL_AFTER_ROWS="N:SIGNAL"``: the signal is sent
to the study's process right after the commit that brings the store to N rows), so the
point is deterministic: in this process for SIGINT and SIGTERM (the kind is run on its
own, without writing a report: the report of the same tables is the runner's, tested
with the SIGKILL case), in a subprocess for SIGKILL through the command line; and a real
Ctrl-C to the process group of a study running on two loky workers. The rerun must reuse
what was stored and give the uninterrupted run's tables and summary bit for bit
(timings aside).
"""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from headopt.study import validate_study
from headopt.study.interrupt import StudyTerminated, terminate_as_interrupt
from headopt.study.kinds import RunContext, run_kind
from headopt.study.kinds.sensitivity import build_inputs, build_model
from headopt.study.runner import work_folder_of
from headopt.uq.execution import evaluate
from headopt.uq.samplers import morris_sample, saltelli_sample

ROOT = Path(__file__).resolve().parents[2]
HOOK = "HEADOPT_TEST_SIGNAL_AFTER_ROWS"
#: columns and keys that are timings (differ between any two runs)
TIMINGS = {"wall_time_s", "elapsed_s", "reused", "reused_from_store"}

SIM = {"fidelity": "reduced", "trees.count": 3, "execution.workers": 1}
OPT = {"optimisation.pareto_points": 0, "simulated_design.trees": 3,
       "simulated_design.generations": 2, "simulated_design.popsize": 4,
       "simulated_design.retest_trees": 3,
       "verification.trees": 3, "verification.fidelity": "reduced",
       "execution.workers": 1}
CASES = {
    "simulation": ("reference_delimbing", SIM, "3:SIGINT"),
    "design_comparison": ("architectures", SIM, "2:SIGTERM"),
    "sobol": ("sobol", {"sampler.n": 64, "sampler.bootstrap": 50, "execution.workers": 1,
                        "execution.chunk_size": 64}, "192:SIGINT"),
    "optimisation": ("optimise", OPT, "7:SIGINT"),
    # the simulator as a per-sample UQ model: one row per simulated sample
    "monte_carlo": ("monte_carlo", {"sampler.n": 6, "execution.workers": 1}, "3:SIGTERM"),
    "morris": ("morris", {"sampler.n": 8, "sampler.bootstrap": 50, "execution.workers": 1,
                          "execution.chunk_size": 10}, "20:SIGINT"),
    # nine designs and the baseline on 3 stems each
    "parameter_study": ("parameter_study", {"trees.count": 3, "execution.workers": 1},
                        "7:SIGTERM"),
}
# robust_optimisation runs the optimisation kind's code (run_design_study) with a robust
# solve first, whose SLSQP alone takes ~1.5 min even on 4 scenarios; its store is tested
# on robust_solve itself (tests/unit/opt/test_robust_resume.py)


def _strip(value):
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def _rows(db: Path) -> int:
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as con:
            return con.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
    except sqlite3.Error:
        return 0


def _run_kind(study, store_dir: Path):
    """The kind's result with its store in ``store_dir`` (figures closed: not compared)."""
    import matplotlib.pyplot as plt

    store_dir.mkdir(parents=True, exist_ok=True)
    ctx = RunContext(workdir=store_dir.parent, store_dir=store_dir, progress=lambda m: None)
    try:
        return run_kind(study, ctx)
    finally:
        plt.close("all")


def assert_same_result(a, b) -> None:
    """Two kind results have the same summary and tables, timings aside."""
    assert _strip(a.summary) == _strip(b.summary)
    assert list(a.tables) == list(b.tables)
    for name, x in a.tables.items():
        y = b.tables[name]
        drop = [c for c in x.columns if c in TIMINGS]
        pd.testing.assert_frame_equal(x.drop(columns=drop), y.drop(columns=drop),
                                      check_exact=True, obj=name)
    assert list(a.figures) == list(b.figures)
    assert a.warnings == b.warnings and a.notes == b.notes


#: further interrupt points: the first unit, and late in the run
MORE_POINTS = {"simulation": ["1:SIGINT", "5:SIGTERM", "3:SIGINT:swallowed"],
               "sobol": ["64:SIGTERM", "448:SIGINT", "192:SIGTERM:swallowed"],
               "monte_carlo": ["1:SIGINT", "5:SIGINT"]}
POINTS = [(k, CASES[k][2]) for k in CASES] + [(k, h) for k, hs in MORE_POINTS.items()
                                              for h in hs]


@pytest.mark.parametrize("kind,hook", [pytest.param(k, h, marks=pytest.mark.slow)
                                       if k == "optimisation" else (k, h) for k, h in POINTS],
                         ids=[f"{k}-{h}" for k, h in POINTS])
def test_an_interrupted_study_resumes_to_the_uninterrupted_result(kind, hook, tmp_path,
                                                                   monkeypatch):
    name, sets, _ = CASES[kind]
    study = validate_study(ROOT / "studies" / f"{name}.yaml", sets).study
    assert study.kind == kind
    # "swallowed": the signal comes from a finaliser, which swallows its exception; the
    # stop must get through all the same
    rows, signame, *_ = hook.split(":")
    monkeypatch.setenv(HOOK, hook)
    with terminate_as_interrupt(), pytest.raises(KeyboardInterrupt) as info:
        _run_kind(study, tmp_path / "a")
    assert isinstance(info.value, StudyTerminated) == (signame == "SIGTERM")
    assert _rows(tmp_path / "a" / "evaluations.sqlite") >= int(rows)
    monkeypatch.delenv(HOOK)
    resumed = _run_kind(study, tmp_path / "a")
    assert resumed.summary["reused_from_store"] >= int(rows)
    fresh = _run_kind(study, tmp_path / "b")
    assert fresh.summary["reused_from_store"] == 0
    assert_same_result(resumed, fresh)


def _cli(name, sets, out):
    cmd = [sys.executable, "-m", "headopt.cli", "run", str(ROOT / "studies" / f"{name}.yaml"),
           "--reports-dir", str(out), "-q"]
    for k, v in sets.items():
        cmd += ["--set", f"{k}={v}"]
    return cmd


def test_without_its_remembering_a_swallowed_interrupt_is_lost(tmp_path, monkeypatch):
    # what the "swallowed" hook stands for: outside terminate_as_interrupt, Python's own
    # SIGINT handler raises into the code the signal landed in, which discards it, and the
    # study runs to its end (what a Ctrl-C in a finaliser did to a study on two workers)
    name, sets, _ = CASES["simulation"]
    study = validate_study(ROOT / "studies" / f"{name}.yaml", sets).study
    monkeypatch.setenv(HOOK, "3:SIGINT:swallowed")
    swallowed = []
    monkeypatch.setattr(sys, "unraisablehook", swallowed.append)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    result = _run_kind(study, tmp_path / "a")
    assert [type(u.exc_value) for u in swallowed] == [KeyboardInterrupt]
    assert result.summary["reused_from_store"] == 0
    assert _rows(tmp_path / "a" / "evaluations.sqlite") > 3


@pytest.mark.slow
def test_a_killed_simulation_study_resumes_from_its_stored_runs(tmp_path):
    env = {**os.environ, HOOK: "2:SIGKILL",
           "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    killed = subprocess.run(_cli("reference_delimbing", SIM, tmp_path / "a"), env=env,
                            capture_output=True, text=True, timeout=300)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    work = work_folder_of((tmp_path / "a" / "reference_delimbing").resolve())
    db = work / "store" / "evaluations.sqlite"
    assert _rows(db) == 2
    study = validate_study(ROOT / "studies" / "reference_delimbing.yaml", SIM).study
    resumed = _run_kind(study, db.parent)
    assert resumed.summary["reused_from_store"] == 2
    assert_same_result(resumed, _run_kind(study, tmp_path / "b"))


@pytest.mark.slow
def test_ctrl_c_on_two_workers_prints_one_line_and_keeps_the_finished_runs(tmp_path):
    # a real Ctrl-C: SIGINT to the whole process group (the study and its loky workers)
    # once two runs are stored (of 33); nothing but the one line may reach stderr
    sets = {**SIM, "trees.count": 30, "execution.workers": 2}
    env = {**os.environ,
           "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen(_cli("reference_delimbing", sets, tmp_path), env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    work = work_folder_of((tmp_path / "reference_delimbing").resolve())
    deadline = time.time() + 240
    while _rows(work / "store" / "evaluations.sqlite") < 2 and proc.poll() is None \
            and time.time() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the study ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    stored = _rows(work / "store" / "evaluations.sqlite")
    assert 2 <= stored < 33
    assert err.strip() == (f"headopt run: interrupted: {stored} finished units of work "
                           f"stored in {work.resolve()}; run the same command again to "
                           "resume")
    assert len(list((work / "store" / "runs").glob("*.timeseries.parquet"))) >= stored


@pytest.mark.parametrize("name", ["sobol", "morris"])
def test_vector_models_give_each_sample_the_same_outputs_in_any_chunk(name):
    # resuming with time-sized chunks relies on it: a sample's outputs do not depend on
    # the samples that share its chunk
    study = validate_study(ROOT / "studies" / f"{name}.yaml").study
    model, space = build_model(study), build_inputs(study)
    samples = (saltelli_sample(space, 16, 3) if name == "sobol"
               else morris_sample(space, 20, 3))
    runs = [evaluate(model, samples, chunk_size=c).frame[list(model.outputs)]
            for c in (3, 8192)]
    for other in runs[1:]:
        np.testing.assert_array_equal(other.to_numpy(), runs[0].to_numpy())
