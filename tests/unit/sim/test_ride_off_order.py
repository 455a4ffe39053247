"""How deep a knife gets before it rides off a branch converges in the step.

A 4 m × 200 mm cylinder with a perpendicular 45 mm branch at 1.8 m, fed at 4 m/s by the
ideal drive: the cut's moment opens the upper left knife's arm against its clamp and the
knife rides up the branch until it is 50 mm off the stem and lets it pass (a
perpendicular branch: lifting does not unload the cut, p = s − s_branch). How far the
trunk gets into the branch while the arm swings up is set by how fast the cut brakes it,
and the rollers' traction pushes it on against the cut. Chipmunk's step moves the bodies
with their velocities first and then applies the forces; the loop applied the rollers'
compliant contacts of the state before the step (their normal force a whole step behind
the motion: explicit Euler) and their dampers at the mid-step rates (half a step
behind): both first order in dt, the traction rising late at a coarser step, the trunk
braked more, the knife riding off shallower. The ride-off depth (the deepest
penetration the law was read at) was 27.36 / 27.79 / 27.98 / 28.06 mm at 0.5 / 0.25 /
0.125 / 0.0625 ms (changes 0.43, 0.19, 0.085 mm: halving with the step); read where the
step's motion takes the bodies, with the dampers at the rates at the end of the step
(``headopt.sim.planar.contacts``), 28.05 / 28.10 / 28.13 / 28.14 mm (changes 0.055,
0.026, 0.009 mm). The feed position at which the arm has swung 75 mrad off its rest
(about half way to the pass) is free of the pass's detection in steps: it moved 0.35 /
0.13 / 0.06 mm per halving (2.6, 2.3 times less), now 0.081 / 0.018 / 0.005 mm (4.6,
3.4 times less: second order).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from headopt.sim import BranchSpec, Settings, TrunkProfile, simulate

STEPS = (5e-4, 2.5e-4, 1.25e-4)
KNIFE = "upper_knife_left"


@functools.cache
def _ride_off(dt: float) -> tuple[float, float]:
    """The ride-off depth [m] and the feed position [m] at half the arm's swing."""
    trunk = TrunkProfile.straight_cylinder(4.0, 0.2, branches=[
        BranchSpec(1.8, 1.0, 0.045, math.pi / 2)])
    res = simulate("kesla25rh_like", trunk, feed_speed=4.0, fidelity="planar",
                   drive="ideal", settings=Settings(dt=dt, sample_rate=1.0 / dt))
    assert res.ok, res.failure_reason
    ev = res.events
    row = ev[ev["kind"].str.startswith("branch")].iloc[0]
    assert row["kind"] == "branch_passed" and row["subject"] == KNIFE
    ts = res.timeseries
    force = ts[f"force_{KNIFE}_N"].to_numpy()
    cutting = np.nonzero(force > 0.0)[0]
    first, last = cutting[0], cutting[-1]
    depth = float(ts[f"penetration_{KNIFE}_m"].to_numpy()[first:last + 1].max())
    angle = ts[f"angle_{KNIFE}_rad"].to_numpy()[first:last + 1]
    feed = ts["trunk_position_m"].to_numpy()[first:last + 1]
    target = angle[0] + 0.075
    j = int(np.nonzero(angle > target)[0][0])
    u = (target - angle[j - 1]) / (angle[j] - angle[j - 1])
    return depth, float(feed[j - 1] + u * (feed[j] - feed[j - 1]))


def test_the_ride_off_depth_moves_little_with_the_step():
    depths = [_ride_off(dt)[0] for dt in STEPS]
    # 0.055 and 0.026 mm (0.43 and 0.19 mm with the contacts read before the step)
    assert abs(depths[1] - depths[0]) < 1.2e-4
    assert abs(depths[2] - depths[1]) < 6e-5


def test_the_arm_swing_converges_at_second_order():
    feeds = [_ride_off(dt)[1] for dt in STEPS]
    d1, d2 = abs(feeds[1] - feeds[0]), abs(feeds[2] - feeds[1])
    # a quarter when the step halves: 4.6 times less (2.6 before)
    assert d2 < 0.3 * d1
    assert d1 < 1.5e-4  # 0.081 mm (0.35 mm before)
