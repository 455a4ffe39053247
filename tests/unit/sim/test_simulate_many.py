"""A population through the reduced model at once (headopt.sim.batch.simulate_many).

Each stem's result in a batch is the one the one-stem route (``simulate``) gives it, to
the bit: KPIs, time series, events, energy books and meta (its run time aside), for
bucked stems (log by log), whole trunks (one pass), the hydraulic drive, a head and a
parameter set per stem, tables built for the whole batch at once, and any number of
numba threads.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.head import load_head
from headopt.params import load_parameter_set
from headopt.sim import Settings, TrunkProfile, simulate, simulate_many
from headopt.sim import batch as batch_module
from headopt.sim.core import scene as scene_module
from headopt.sim.result import NO_REATTACK
from headopt.trees import generate_population

HEAD = load_head("kesla25rh_like")


@pytest.fixture(scope="module")
def stems():
    """As-harvested oaks (first-level branches, the preset's harvest rule): bucked stems."""
    return generate_population("oak", 5, 20261213, levels=2, sweep_class="2-4", harvest=True)


def _meta(meta: dict) -> dict:
    """The meta without its run times (the batch times its rounds, not each run)."""
    out = {k: v for k, v in meta.items() if k != "wall_time_s"}
    return out


def _same_float(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def assert_same_result(a, b) -> None:
    """Two results equal to the bit (NaN where the other has NaN)."""
    assert a.ok == b.ok and a.failure_reason == b.failure_reason
    assert a.kpis.keys() == b.kpis.keys()
    bad = [k for k in a.kpis if not _same_float(a.kpis[k], b.kpis[k])]
    assert not bad, {k: (a.kpis[k], b.kpis[k]) for k in bad}
    assert a.timeseries.equals(b.timeseries)
    assert a.events.equals(b.events)
    assert a.energy == b.energy
    assert repr(_meta(a.meta)) == repr(_meta(b.meta))


def _fresh_tables() -> None:
    """Forget the cutting tables built so far: each route builds its own."""
    scene_module._TABLE_CACHE.clear()


def test_bucked_stems_in_a_batch_equal_each_stem_alone(stems):
    _fresh_tables()
    alone = [simulate(HEAD, s, feed_speed=4.0, fidelity="reduced") for s in stems]
    assert all(r.ok for r in alone)
    assert max(len(r.meta["logs"]) for r in alone) >= 3  # really bucked, log by log
    _fresh_tables()  # the batch tabulates all the stems' branches in one evaluation
    together = simulate_many(HEAD, stems, feed_speed=4.0)
    for a, b in zip(alone, together, strict=True):
        assert_same_result(a, b)
    # a stem's result does not depend on the stems it ran with (nor their order)
    reordered = simulate_many(HEAD, stems[::-1][:3], feed_speed=4.0)
    for a, b in zip(alone[::-1][:3], reordered, strict=True):
        assert_same_result(a, b)


def test_one_pass_runs_per_stem_inputs_and_the_hydraulic_drive_equal_the_one_stem_route():
    trunks = [TrunkProfile.synthetic_crooked(8.0, 12, seed) for seed in (1, 2, 3)]
    heads = [HEAD, HEAD.with_cylinder_pressure("roller", 8e6), HEAD]
    base = dict(load_parameter_set("paper_reference"))
    # their own k's: the batch tabulates the three stems' cuts in one law evaluation
    params = [base, base | {"stress_parallel": 30e6, "cutting_coefficient_x": 9e6},
              base | {"stress_perpendicular": 6e6, "cutting_coefficient_edge": 7e4}]
    speeds = [4.0, 3.0, 5.0]
    for drive, policy in (("torque_limited", None), ("hydraulic", NO_REATTACK)):
        _fresh_tables()
        alone = [simulate(h, t, feed_speed=v, fidelity="reduced", drive=drive, params=p,
                          stall_policy=policy)
                 for h, t, v, p in zip(heads, trunks, speeds, params, strict=True)]
        _fresh_tables()
        together = simulate_many(heads, trunks, feed_speed=speeds, drive=drive,
                                 params=params, stall_policy=policy)
        for a, b in zip(alone, together, strict=True):
            assert a.ok
            assert_same_result(a, b)
    # the per-stem inputs reach their stems: the low clamp pressure changes its run
    assert together[1].kpis["peak_power_kW"] != simulate(
        HEAD, trunks[1], feed_speed=3.0, fidelity="reduced", drive="hydraulic",
        params=params[1], stall_policy=NO_REATTACK).kpis["peak_power_kW"]


def test_the_threads_change_no_number(stems):
    one = simulate_many(HEAD, stems[:3], feed_speed=4.0)
    two = simulate_many(HEAD, stems[:3], feed_speed=4.0, threads=2)
    for a, b in zip(one, two, strict=True):
        assert_same_result(a, b)


def test_two_worker_processes_change_no_number(stems):
    """A batch shared between this process and a loky worker gives each stem its result."""
    _fresh_tables()
    one = simulate_many(HEAD, stems, feed_speed=4.0)
    two = simulate_many(HEAD, stems, feed_speed=4.0, workers=2)
    assert len(two) == len(stems)
    for a, b in zip(one, two, strict=True):
        assert_same_result(a, b)
    # its workers are joblib's own: a joblib call after it runs on them as usual
    from joblib import Parallel, delayed

    assert Parallel(n_jobs=2, backend="loky")(delayed(abs)(-k) for k in range(4)) == [0, 1, 2, 3]
    with pytest.raises(ValueError, match=r"workers must be an integer >= 1, got 0"):
        simulate_many(HEAD, stems, feed_speed=4.0, workers=0)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.5, 40.0), max_size=30), st.integers(1, 4))
def test_the_shares_hold_each_stem_once_in_order_and_about_equal_length(lengths, workers):
    shares = batch_module._shares(lengths, workers)
    assert sorted(i for sh in shares for i in sh) == list(range(len(lengths)))
    assert all(sh == sorted(sh) and sh for sh in shares)
    assert len(shares) <= workers
    if len(shares) > 1:  # longest first to the shortest share: within one stem's length
        totals = [sum(lengths[i] for i in sh) for sh in shares]
        assert max(totals) - min(totals) <= max(lengths) + 1e-9
        assert lengths.index(max(lengths)) in shares[0]  # this process's: the longest stem


def test_the_interpreted_loop_runs_in_a_batch_too():
    trunk = TrunkProfile.synthetic_crooked(4.0, 4, 7)
    settings = Settings(compiled_reduced=False)
    alone = simulate(HEAD, trunk, feed_speed=4.0, fidelity="reduced", settings=settings)
    (together,) = simulate_many(HEAD, [trunk], feed_speed=4.0, settings=settings)
    assert_same_result(alone, together)


def test_a_batch_needs_one_input_per_stem():
    trunks = [TrunkProfile.synthetic_crooked(4.0, 4, 7)] * 2
    with pytest.raises(ValueError, match=r"feed_speed: expected one per stem \(2\), got 3"):
        simulate_many(HEAD, trunks, feed_speed=[4.0, 4.0, 4.0])
    assert simulate_many(HEAD, [], feed_speed=4.0) == []
    assert np.isfinite(simulate_many(HEAD, trunks[:1], feed_speed=4.0)[0].kpis["stalls"])


def test_the_collector_is_put_back_as_it_was(stems):
    """A batch freezes the objects made before it and collects its own less often; after it
    (and after a batch that raises) the collector's thresholds and frozen objects are as
    they were, and a process that froze objects itself keeps them frozen."""
    import gc

    before = gc.get_threshold()
    seen = []
    real_round = batch_module._round

    def spy(pending, threads):  # the collector's state inside the batch
        seen.append((gc.get_freeze_count() > 0, gc.get_threshold()[0]))
        return real_round(pending, threads)

    batch_module._round = spy
    try:
        simulate_many(HEAD, stems[:1], feed_speed=4.0)
    finally:
        batch_module._round = real_round
    assert seen and all(frozen and young >= batch_module._YOUNG_THRESHOLD
                        for frozen, young in seen)
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0

    def broken(pending, threads):
        raise RuntimeError("a round that raises")

    batch_module._round = broken
    try:
        with pytest.raises(RuntimeError, match="a round that raises"):
            simulate_many(HEAD, stems[:1], feed_speed=4.0)
    finally:
        batch_module._round = real_round
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        simulate_many(HEAD, stems[:1], feed_speed=4.0)
        assert gc.get_freeze_count() >= frozen and gc.get_threshold() == before
    finally:
        gc.unfreeze()
