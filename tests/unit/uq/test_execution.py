"""Execution: failures recorded, backends and worker counts bit-identical, resume."""

import sys

import cloudpickle
import distributed
import numpy as np
import pandas as pd
import pytest

from headopt import uq
from headopt.errors import UnknownNameError
from headopt.uq.execution import FAILURE_KEY
from headopt.uq.testfunctions import ishigami, ishigami_model, ishigami_space

# ship this module's model functions by value to loky and dask workers
cloudpickle.register_pickle_by_value(sys.modules[__name__])


def noisy(inputs, rng):
    """A stochastic point model: uses the sample's own stream."""
    return {"y": inputs["x1"] * inputs["x2"] + rng.standard_normal(),
            "z": float(np.sin(inputs["x3"]))}


def fragile(inputs):
    """Raises for x1 > 2, returns NaN for x1 < -2.5, fine elsewhere."""
    if inputs["x1"] > 2.0:
        raise RuntimeError(f"cannot evaluate at x1={inputs['x1']:.3f}")
    if inputs["x1"] < -2.5:
        return {"y": float("nan")}
    return {"y": inputs["x1"] + inputs["x2"]}


def fragile_vector(inputs):
    """Vectorised: the whole call raises if any x1 > 2.8 (isolated by bisection)."""
    if np.any(inputs["x1"] > 2.8):
        raise ValueError("x1 beyond 2.8 in this chunk")
    return ishigami(inputs)


def declared(inputs):
    """Vectorised with declared per-sample failures."""
    out = ishigami(inputs)
    out[FAILURE_KEY] = np.where(inputs["x2"] > 2.5, "x2 above 2.5", None)
    return out


def _outputs(res, names):
    return res.frame[["sample_index", *names, "status"]].reset_index(drop=True)


def test_point_failures_are_recorded_and_the_rest_completes(tmp_path):
    model = uq.PointModel(fragile, ("y",), name="fragile")
    res = uq.run_monte_carlo(model, ishigami_space(), 400, 3, progress=False,
                             store=tmp_path / "s.sqlite")
    f = res.frame
    x1 = f["x1"].to_numpy()
    raised = x1 > 2.0
    nan = x1 < -2.5
    assert res.n_failed == int(raised.sum() + nan.sum()) > 0
    assert res.metadata["counts"]["failed"] == res.n_failed
    assert all(r.startswith("RuntimeError: cannot evaluate at x1=") for r in f.reason[raised])
    assert all(r == "non-finite output: y=nan" for r in f.reason[nan])
    ok = ~(raised | nan)
    assert np.array_equal(f["y"].to_numpy()[ok], (f["x1"] + f["x2"]).to_numpy()[ok])
    assert (f["status"][ok] == "ok").all() and f["reason"][ok].isna().all()
    # the failures are in the store with their reasons, and not retried on resume
    again = uq.run_monte_carlo(model, ishigami_space(), 400, 3, progress=False,
                               store=tmp_path / "s.sqlite")
    assert again.metadata["counts"]["evaluated"] == 0
    pd.testing.assert_frame_equal(again.frame.drop(columns=["reused", "elapsed_s"]),
                                  res.frame.drop(columns=["reused", "elapsed_s"]))


def test_vector_exceptions_are_isolated_by_bisection():
    model = uq.VectorModel(fragile_vector, ("y",), name="fragile_vector")
    res = uq.run_monte_carlo(model, ishigami_space(), 3000, 4, chunk_size=512, progress=False)
    f = res.frame
    bad = f["x1"].to_numpy() > 2.8
    assert res.n_failed == int(bad.sum()) > 0
    assert (f.loc[bad, "reason"].str.startswith("ValueError: x1 beyond 2.8")).all()
    direct = ishigami({k: f[k].to_numpy() for k in ("x1", "x2", "x3")})["y"]
    assert np.array_equal(f["y"].to_numpy()[~bad], direct[~bad])


def test_declared_failures():
    model = uq.VectorModel(declared, ("y",), name="declared")
    res = uq.run_monte_carlo(model, ishigami_space(), 500, 5, progress=False)
    bad = res.frame["x2"].to_numpy() > 2.5
    assert res.n_failed == int(bad.sum()) > 0
    assert (res.frame.loc[bad, "reason"] == "x2 above 2.5").all()
    assert res.frame.loc[bad, "y"].isna().all()


def test_missing_inputs_fail_before_anything_runs():
    model = uq.VectorModel(ishigami, ("y",), required=("x1", "x2", "x4"))
    with pytest.raises(ValueError, match="'x4'"):
        uq.run_monte_carlo(model, ishigami_space(), 10, 1, progress=False)


def test_chunking_does_not_change_results():
    a = uq.run_monte_carlo(ishigami_model(), ishigami_space(), 1000, 2, progress=False)
    b = uq.run_monte_carlo(ishigami_model(), ishigami_space(), 1000, 2, chunk_size=7,
                           progress=False)
    assert np.array_equal(a.frame["y"].to_numpy(), b.frame["y"].to_numpy())
    assert b.metadata["execution"]["tasks"] == 143


@pytest.fixture(scope="module")
def dask_cluster():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1,
                                       dashboard_address=None, processes=True)
    yield cluster
    cluster.close()


@pytest.mark.slow  # worker start-up: 4 s idle, ~27 s measured on the loaded 2-core machine
def test_loky_1_2_workers_and_dask_are_bit_identical(dask_cluster):
    space = ishigami_space()
    point = uq.PointModel(noisy, ("y", "z"), name="noisy", uses_stream=True)
    runs = {
        "serial": uq.run_monte_carlo(point, space, 40, 21, workers=1, progress=False),
        "loky2": uq.run_monte_carlo(point, space, 40, 21, workers=2, progress=False),
        "dask": uq.run_monte_carlo(point, space, 40, 21, scheduler=dask_cluster.scheduler_address,
                                   progress=False),
    }
    ref = _outputs(runs["serial"], ["y", "z"])
    for name, res in runs.items():
        pd.testing.assert_frame_equal(_outputs(res, ["y", "z"]), ref, check_exact=True,
                                      obj=name)
    assert runs["loky2"].metadata["execution"]["processes"] == 2  # really two workers
    assert runs["dask"].metadata["execution"]["backend"] == "dask"
    # the noise is each sample's own stream, not a shared one
    rng3 = np.random.default_rng(uq.sample_seed_sequence(21, 3))
    f = runs["serial"].frame
    assert f["y"][3] == f["x1"][3] * f["x2"][3] + rng3.standard_normal()
    # vectorised model in small chunks through the same three routes
    vec = {w: uq.run_monte_carlo(ishigami_model(), space, 2048, 8, workers=w, chunk_size=256,
                                 progress=False) for w in (1, 2)}
    vec["dask"] = uq.run_monte_carlo(ishigami_model(), space, 2048, 8, chunk_size=256,
                                     scheduler=dask_cluster.scheduler_address, progress=False)
    for res in vec.values():
        assert np.array_equal(res.frame["y"].to_numpy(), vec[1].frame["y"].to_numpy())


def test_resume_in_process_reuses_every_stored_evaluation(tmp_path):
    store = tmp_path / "s.sqlite"
    point = uq.PointModel(noisy, ("y", "z"), name="noisy", uses_stream=True)
    first = uq.run_monte_carlo(point, ishigami_space(), 30, 4, store=store, progress=False)
    assert first.metadata["counts"]["written"] == 30
    bigger = uq.run_monte_carlo(point, ishigami_space(), 50, 4, store=store, progress=False)
    # MC samples are a prefix: the first 30 are reused, only 20 evaluated
    assert bigger.metadata["counts"]["reused"] == 30
    assert bigger.metadata["counts"]["evaluated"] == 20
    assert np.array_equal(bigger.frame["y"][:30].to_numpy(), first.frame["y"].to_numpy())


def test_progress_bar_runs(capsys):
    res = uq.run_monte_carlo(ishigami_model(), ishigami_space(), 64, 1, progress=True)
    assert len(res.frame) == 64


def test_bad_arguments():
    with pytest.raises(ValueError, match="workers"):
        uq.run_monte_carlo(ishigami_model(), ishigami_space(), 10, 1, workers=0)
    with pytest.raises(TypeError, match="VectorModel or PointModel"):
        uq.run_monte_carlo(ishigami, ishigami_space(), 10, 1)
    with pytest.raises(ValueError, match="uses_stream"):
        uq.run_monte_carlo(uq.PointModel(fragile, ("y",), uses_stream=True), ishigami_space(),
                           10, 1)


def test_one_execution_record_for_every_entry_point(tmp_path):
    ex = uq.ExecutionOptions(store=tmp_path / "s.sqlite", chunk_size=50, progress=False)
    a = uq.run_monte_carlo(ishigami_model(), ishigami_space(), 200, 9, execution=ex)
    # the record's fields as keywords, and a keyword over a record, mean the same
    b = uq.run_monte_carlo(ishigami_model(), ishigami_space(), 200, 9, execution=ex,
                           store=None)
    pd.testing.assert_frame_equal(a.frame.drop(columns=["elapsed_s", "reused"]),
                                  b.frame.drop(columns=["elapsed_s", "reused"]))
    again = uq.run_monte_carlo(ishigami_model(), ishigami_space(), 200, 9, execution=ex)
    assert again.frame["reused"].all()  # the record's store was used
    with pytest.raises(UnknownNameError, match="did you mean 'workers'"):
        uq.run_monte_carlo(ishigami_model(), ishigami_space(), 10, 1, worker=2)
    assert uq.ExecutionOptions.of(None, {"workers": 2}).progress is None
