"""The robust solve stores each evaluation: interrupted, it replays to the same design."""

import dataclasses

import pytest

from headopt.opt import robust_solve
from headopt.uq.store import ResultStore


def _same(a, b):
    da, db = dataclasses.asdict(a), dataclasses.asdict(b)
    for key in ("wall_time_s", "reused"):
        da.pop(key), db.pop(key)
    assert repr(da) == repr(db)  # floats by repr: bit for bit, NaN equal to NaN


def test_an_interrupted_robust_solve_replays_from_the_store(head_problem, tmp_path,
                                                            monkeypatch):
    store = tmp_path / "s.sqlite"
    opts = {"n": 4, "seed": 11, "maxiter": 3}
    # Ctrl-C right after the 15th evaluation is committed
    monkeypatch.setenv("HEADOPT_TEST_SIGNAL_AFTER_ROWS", "15:SIGINT")
    with pytest.raises(KeyboardInterrupt):
        robust_solve(head_problem, store=store, **opts)
    with ResultStore(store) as db:
        assert len(db) == 15
    monkeypatch.delenv("HEADOPT_TEST_SIGNAL_AFTER_ROWS")
    resumed = robust_solve(head_problem, store=store, **opts)
    fresh = robust_solve(head_problem, **opts)
    assert resumed.reused >= 15 and fresh.reused == 0
    assert resumed.evaluations == fresh.evaluations > 15
    _same(resumed, fresh)  # design, statistics, status, message, history: bit for bit
    # a second rerun computes nothing: every evaluation is stored
    again = robust_solve(head_problem, store=store, **opts)
    assert again.reused >= again.evaluations
    _same(again, fresh)
    # other settings are other keys: nothing reused
    other = robust_solve(head_problem, store=store, **{**opts, "seed": 12})
    assert other.reused == 0
