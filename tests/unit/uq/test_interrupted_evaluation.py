"""An evaluation interrupted mid-way keeps its finished chunks; chunks are sized by time."""

import time

import numpy as np
import pandas as pd
import pytest

from headopt import uq
from headopt.uq.execution import (
    DEFAULT_VECTOR_CHUNK,
    MIN_CHUNKS,
    PROBE_CHUNK,
    TARGET_CHUNK_S,
    adaptive_chunk,
)
from headopt.uq.store import ResultStore


def test_adaptive_chunk_takes_about_the_target_time():
    # 1 ms per sample: the power of two below TARGET_CHUNK_S / 1 ms
    size = adaptive_chunk(PROBE_CHUNK * 1e-3, PROBE_CHUNK)
    assert size <= TARGET_CHUNK_S / 1e-3 < 2 * size
    assert adaptive_chunk(1e-9, PROBE_CHUNK) == DEFAULT_VECTOR_CHUNK  # fast: capped
    assert adaptive_chunk(60.0, PROBE_CHUNK) == PROBE_CHUNK  # slow: never below the probe
    assert all(bin(adaptive_chunk(s, 64)).count("1") == 1 for s in (0.01, 0.3, 1.7, 9.0))


def _slow(inputs):
    x = np.asarray(inputs["x"])
    time.sleep(1e-3 * len(x))  # 1 ms per sample, whatever the chunk
    return {"y": np.sin(x) * x, "z": np.exp(-x)}


def test_default_chunks_are_stored_as_they_finish_and_a_rerun_reuses_them(tmp_path,
                                                                           monkeypatch):
    model = uq.VectorModel(_slow, ("y", "z"), name="slow")
    space = [uq.Marginal("x", "norm", {"loc": 0.0, "scale": 1.0})]
    store = tmp_path / "s.sqlite"
    # a signal right after the first (timed) chunk is committed, as a Ctrl-C there
    monkeypatch.setenv("HEADOPT_TEST_SIGNAL_AFTER_ROWS", f"{PROBE_CHUNK}:SIGINT")
    with pytest.raises(KeyboardInterrupt):
        uq.run_monte_carlo(model, space, 1500, 5, store=store, progress=False)
    with ResultStore(store) as db:
        assert len(db) == PROBE_CHUNK
    monkeypatch.delenv("HEADOPT_TEST_SIGNAL_AFTER_ROWS")
    resumed = uq.run_monte_carlo(model, space, 1500, 5, store=store, progress=False)
    fresh = uq.run_monte_carlo(model, space, 1500, 5, progress=False)
    counts = resumed.metadata["counts"]
    assert counts["reused"] == PROBE_CHUNK and counts["evaluated"] == 1500 - PROBE_CHUNK
    ex = fresh.metadata["execution"]
    # >= 1 ms per sample: the rest (1436 samples, > SHARED_STUDY_S) is cut into
    # MIN_CHUNKS chunks, shorter than the power of two below 2 s / 1 ms (1024; 512 if the
    # sleeps overshoot by half), not one chunk of 8192
    share = -(-(1500 - PROBE_CHUNK) // MIN_CHUNKS)
    assert ex["adaptive_chunks"] and ex["chunk_size"] == share < 512
    assert ex["tasks"] == 1 + len(np.unique(np.arange(PROBE_CHUNK, 1500) // ex["chunk_size"]))
    cols = ["x", "y", "z", "status"]
    pd.testing.assert_frame_equal(resumed.frame[cols], fresh.frame[cols], check_exact=True)


def _slower(inputs):
    x = np.asarray(inputs["x"])
    time.sleep(2e-2 * len(x))  # 20 ms per sample: 1.6 s for the 80
    return {"y": np.cos(x)}


def test_a_short_slow_study_is_cut_into_chunks_for_the_workers():
    # 80 samples of 20 ms: a timed chunk of 10 (1/MIN_CHUNKS), then the rest (1.4 s, more
    # than SHARED_STUDY_S) in chunks of 9, not one chunk of 70 that one worker takes
    model = uq.VectorModel(_slower, ("y",), name="slower")
    space = [uq.Marginal("x", "norm", {"loc": 0.0, "scale": 1.0})]
    res = uq.run_monte_carlo(model, space, 80, 5, progress=False)
    ex = res.metadata["execution"]
    assert ex["chunk_size"] == -(-70 // MIN_CHUNKS) == 9
    assert ex["tasks"] == 1 + len(np.unique(np.arange(10, 80) // 9))
    assert (res.frame["status"] == "ok").all()
