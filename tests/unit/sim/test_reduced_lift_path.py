"""The reduced model's knife lift follows one path in the feed whatever the time step.

The quasi-static lift (:func:`headopt.sim.reduced.lift._lift`) is a function of the feed
position, not of time. Beyond the section's middle the cut's force and the clamp's hold
both fall as the knife rises, and the balance the knife rides on can reach the pass lift
(5 cm) and fold back below it within one step's feed travel: a step that jumps over that
window closes the knife onto the stem and cuts the branch through where a finer step lets
it pass. The loop follows the path through stations 0.5 mm apart in the feed where that
can happen (:func:`headopt.sim.reduced.lift._follow`).

The case: a 3 m x 160 mm cylinder with one 18 mm branch at 45 degrees (its section 25 mm
along the stem) at 1.2 m, the reference head's knives at 15 MPa, the ideal drive at
4 m/s. Its balance reaches the pass lift over ~1.3 mm of feed and the knife lets the
branch pass at p = 14 of 25 mm at 1, 0.5, 0.25, 0.125 and 0.0625 ms. Followed step by
step only (stations disabled), the 1 ms run cuts it through (the knife closes from 49.9 mm
onto the stem). It sits 0.05-0.1 MPa from the pressure where the followed 1 ms run cuts it
through too (15.05-15.10 MPa; 15.10-15.15 MPa at the finer steps): a change to the cutting
law or the hold that moves these may need the pressure chosen again (the last test says
when).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from headopt.head import load_head
from headopt.head.design import apply_design
from headopt.sim import BranchSpec, Settings, TrunkProfile, simulate
from headopt.sim.reduced import kernel
from headopt.sim.reduced import run as reduced_run

_ROWS = ("branch", "branch_passed", "branch_uncut")


def _trunk() -> TrunkProfile:
    return TrunkProfile.straight_cylinder(3.0, 0.16, branches=[
        BranchSpec(1.2, -1.0, 0.018, math.radians(45.0))])


@functools.cache
def _head():
    return apply_design(load_head("kesla25rh_like"), {"knife_clamp_pressure": 15e6})


@functools.cache
def _run(dt: float):
    return simulate(_head(), _trunk(), feed_speed=4.0, drive="ideal", fidelity="reduced",
                    settings=Settings(dt=dt, sample_rate=1000.0))


def _row(res):
    ev = res.events
    rows = ev[ev["kind"].isin(_ROWS)]
    assert len(rows) == 1
    return rows.iloc[0]


def _path(res, dt: float):
    """The right knife's penetration against the feed where the step read it (mid-step)."""
    ts = res.timeseries
    x = ts["trunk_position_m"].to_numpy() - 0.5 * ts["trunk_speed_m_s"].to_numpy() * dt
    return x, ts["penetration_upper_knife_right_m"].to_numpy()


def _pass_position(res) -> float:
    ts = res.timeseries
    return float(np.interp(_row(res)["end_s"], ts["time_s"], ts["trunk_position_m"]))


@pytest.mark.parametrize("dt", [1e-3, 5e-4])
def test_the_knife_lets_the_branch_pass_where_the_finer_step_does(dt):
    coarse, fine = _run(dt), _run(2.5e-4)
    assert coarse.ok and fine.ok
    a, b = _row(coarse), _row(fine)
    assert a["kind"] == b["kind"] == "branch_passed"
    assert a["detail"] == b["detail"] == "reached p = 14 of 25 mm, the knife 50 mm off the stem"
    # let pass at the same feed, within the coarse step's travel there (~1.8 mm at 1 ms)
    assert _pass_position(coarse) == pytest.approx(_pass_position(fine), abs=2e-3)
    assert a["energy_J"] == pytest.approx(b["energy_J"], rel=0.03)


def test_the_penetration_path_is_the_finer_steps():
    """The right knife's penetration at each 1 ms sample from the cut's start to 5 mm of
    feed past the pass, against the 0.25 ms run's at the same feed: within 0.5 mm but at
    the one sample that straddles the pass (14 mm against 0 there)."""
    x1, p1 = _path(_run(1e-3), 1e-3)
    x4, p4 = _path(_run(2.5e-4), 2.5e-4)
    start, end = x4[p4 > 0.0][0], _pass_position(_run(2.5e-4)) + 5e-3
    w = (x1 >= start) & (x1 <= end)
    assert w.sum() >= 20  # the cut's samples, 1 ms apart, and the feed after it
    off = np.abs(p1[w] - np.interp(x1[w], x4, p4)) > 0.5e-3
    assert off.sum() <= 1, np.round(1e3 * (p1[w] - np.interp(x1[w], x4, p4)), 2)


@pytest.fixture
def path_not_followed(monkeypatch):
    """The interpreted loop with no station in any step: the lift read step by step."""
    loop = kernel.interpreted_step_loop.__wrapped__()  # its own namespaces (not the cached)
    loop.__globals__["_cut_forces"].__globals__["_PATH_STEP"] = math.inf
    monkeypatch.setattr(reduced_run, "interpreted_step_loop", lambda: loop)


def test_read_step_by_step_the_1_ms_run_cuts_it_through(path_not_followed):
    """The case is one the step decides: without the stations the 1 ms knife closes onto
    the stem past the window where its balance reaches the pass lift."""
    res = simulate(_head(), _trunk(), feed_speed=4.0, drive="ideal", fidelity="reduced",
                   settings=Settings(dt=1e-3, sample_rate=1000.0, compiled_reduced=False))
    assert _row(res)["kind"] == "branch"


def test_the_interpreted_loop_follows_the_same_path():
    res = simulate(_head(), _trunk(), feed_speed=4.0, drive="ideal", fidelity="reduced",
                   settings=Settings(dt=1e-3, sample_rate=1000.0, compiled_reduced=False))
    assert _row(res)["kind"] == "branch_passed"
    assert _row(res)["energy_J"] == pytest.approx(_row(_run(1e-3))["energy_J"], rel=1e-9)
