"""A feed braking to a log mark follows a curve the slewed command can catch up with.

The curve sqrt(2 a d) at the drive's full slew rate a falls at that rate for a trunk on
it and faster for a trunk overrunning it on its springs, so a command slewed down at a
that fell behind it never caught up, by more at a coarser step: the first log of a
bucked 8 m x 300 mm cylinder took 0.852 / 0.858 / 0.863 s at 1 / 0.5 / 0.125 ms (ideal
drive, reduced model, 1.3 %). At 0.9 a (``BRAKE_RATE_FRACTION``) it takes 0.881 / 0.883
/ 0.884 s (0.3 %), the command within the drive's slew rate.
"""

from __future__ import annotations

import math

import pytest

from headopt.head import load_head
from headopt.sim.api import simulate
from headopt.sim.core.control import BRAKE_RATE_FRACTION, braked
from headopt.sim.result import Settings
from headopt.sim.trunk import TrunkProfile

HEAD = load_head("kesla25rh_like")


def test_the_braking_curve_is_at_a_margin_below_the_slew_rate():
    down = braked.py_func
    f = BRAKE_RATE_FRACTION
    assert 0.0 < f < 1.0
    assert down(4.0, 16.0, 0.125) == pytest.approx(math.sqrt(2.0 * f * 16.0 * 0.125),
                                                   rel=1e-15)
    assert down(4.0, 16.0, 0.0) == pytest.approx(0.2, rel=1e-15)  # the creep at the mark
    assert down(4.0, 16.0, 10.0) == 4.0


@pytest.mark.parametrize("drive", ["ideal", "hydraulic"])
def test_the_first_logs_time_to_its_mark_converges_in_the_step(drive):
    """Reduced model: the first log's time at 1 ms within 0.5 % of its time at 0.125 ms,
    the command never falling faster than the drive's slew rate."""
    times = []
    for dt in (1e-3, 1.25e-4):
        trunk = TrunkProfile.straight_cylinder(8.0, 0.30)
        trunk.meta["log_length_m"] = 2.5
        res = simulate(HEAD, trunk, feed_speed=4.0, fidelity="reduced", drive=drive,
                       settings=Settings(dt=dt))
        assert res.ok
        ts = res.timeseries
        cmd = ts.loc[ts["log"] == 0, "command_speed_m_s"].to_numpy()
        step = 1.0 / Settings().sample_rate  # the samples' spacing [s]
        assert (cmd[1:] - cmd[:-1]).min() / step >= -4.0 / Settings().ramp_time * (1 + 1e-9)
        log = res.meta["logs"][0]
        assert log["fed_m"] == pytest.approx(2.5, abs=2e-3)
        times.append(log["time_s"])
    assert math.isclose(times[0], times[1], rel_tol=5e-3), times
