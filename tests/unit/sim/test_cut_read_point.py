"""The planar cutting law is read where the edge is after the step's motion.

Chipmunk's step moves the bodies with their velocities first and then applies the
forces to the velocities, so a force the loop applies before a step acts at the state
that motion reaches. The cutting law is read there: at the edge's station one step's
travel ahead (the last step's travel and change of lift, extrapolated;
``headopt.sim.planar.step_loop._kerf_force``). Read half a step's travel ahead, as
before, the law lagged the edge's motion by half a step, a first-order error in dt that
let a trunk braked by a cut go deeper at a coarser step (as-harvested oak 5 of the
reference population, 2,500 N·m drive: a re-attack on branch 35 got through at 0.1 ms
and above only; docs/simulator.md, Convergence on populations).

Checked on the samples of every step: the penetration at which the law was read in a
step (the ``penetration_*`` column) less the upper knife's station after that step (the
feed position, ``trunk_position_m``) is the branch's start plus the lift's share, the
same in every step of a cut on the stem up to the change of the edge's travel from one
step to the next, O(dt²): its spread over the cut fell by 4 when the step halved (13 µm
at 0.25 ms). Read half a step ahead it varied with the trunk's speed by V·dt/2 (124 µm
at 0.25 ms, by 2 when the step halves). Since the edge's position after the step is
taken from the bodies' velocities (the motion Chipmunk's step makes) instead of the last
step's travel, extrapolated, the read point is the station the step reaches to rounding.
"""

from __future__ import annotations

import functools
import math

from headopt.sim import BranchSpec, Settings, TrunkProfile, simulate

STEPS = (5e-4, 2.5e-4, 1.25e-4)


@functools.cache
def _spread(dt: float) -> float:
    """The spread [m] of the law's read point less the station reached, over the cut."""
    trunk = TrunkProfile.straight_cylinder(4.0, 0.3, branches=[
        BranchSpec(1.8, 1.0, 0.04, math.pi / 2)])
    res = simulate("kesla25rh_like", trunk, feed_speed=4.0, fidelity="planar",
                   drive="torque_limited", settings=Settings(dt=dt, sample_rate=1.0 / dt))
    assert res.ok, res.failure_reason
    ev = res.events
    row = ev[(ev["kind"] == "branch") & (ev["branch"] == 0)].iloc[0]
    assert row["subject"] == "upper_knife_left"  # the feed position is an upper knife's
    ts = res.timeseries
    cutting = (ts["force_upper_knife_left_N"] > 0.0).to_numpy()
    assert cutting.sum() > 20
    ahead = (ts["penetration_upper_knife_left_m"].to_numpy()
             - ts["trunk_position_m"].to_numpy())[cutting]
    return float(ahead.max() - ahead.min())


def test_cut_law_read_at_the_motion_of_the_step():
    spreads = [_spread(dt) for dt in STEPS]
    # ~1e-15 m at each step (13 µm at 0.25 ms with the last step's travel extrapolated,
    # 124 µm with the law read half a step's travel ahead), against ~1 mm of travel in a
    # step
    for spread in spreads:
        assert spread < 1e-9
