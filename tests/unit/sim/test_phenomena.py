"""Stall, slip, over-centre locking and biting: each detected, each with a control case."""

import numpy as np
import pytest

from headopt.sim import BranchSpec, Settings, StallPolicy, TrunkProfile, simulate
from headopt.sim.result import NO_REATTACK


def kinds(res):
    return set(res.events["kind"])


@pytest.fixture(scope="module")
def big():
    # F(p) of a 90 mm perpendicular branch peaks near 140 kN: far above the ~27 kN that
    # two rollers limited to 2500 N*m can push at R ~ 0.185 m
    return TrunkProfile.straight_cylinder(5.0, 0.3, branches=[BranchSpec(1.8, 1.0, 0.09,
                                                                          np.pi / 2)])


@pytest.fixture(scope="module")
def small():
    return TrunkProfile.straight_cylinder(5.0, 0.3, branches=[BranchSpec(1.8, 1.0, 0.015,
                                                                          np.pi / 2)])


@pytest.fixture(scope="module")
def medium():
    return TrunkProfile.straight_cylinder(5.0, 0.3, branches=[BranchSpec(1.8, 1.0, 0.04,
                                                                          np.pi / 2)])


@pytest.mark.parametrize("fidelity", ["planar", "reduced"])
def test_stall_on_a_branch_too_strong_for_the_torque_limit(head, big, small, fidelity):
    res = simulate(head, big, feed_speed=4.0, drive="torque_limited", fidelity=fidelity,
                   stall_policy=NO_REATTACK, dt=1e-3)  # the first stall ends the run
    assert res.ok
    assert res.kpis["stalls"] == 1 and res.kpis["branches_uncut"] == 1
    stall = res.events[res.events["kind"] == "stall"].iloc[0]
    assert stall["branch"] == 0 and stall["subject"] == "upper_knife_left"
    assert res.kpis["peak_roller_torque_Nm"] == pytest.approx(2500.0, rel=1e-9)
    control = simulate(head, small, feed_speed=4.0, drive="torque_limited",
                       fidelity=fidelity, dt=1e-3)
    assert control.kpis["stalls"] == 0 and control.kpis["branches_uncut"] == 0
    assert "stall" not in kinds(control)


def test_operator_policy_backs_off_and_attacks_again(head, big):
    res = simulate(head, big, feed_speed=4.0, drive="torque_limited",
                   stall_policy=StallPolicy(back_distance=0.2, max_attempts=2), dt=1e-3)
    backoffs = res.events[res.events["kind"] == "backoff"]
    assert len(backoffs) <= 2 and len(backoffs) >= 1
    assert res.kpis["stalls"] >= 1
    # after each back-off the command reverses (slewing from +4 to -2 m/s at 16 m/s^2
    # takes 0.375 s) and the trunk feeds back, unless the last millimetres of the stalled
    # branch give way while the command is still slewing down (the trunk then goes on
    # forward, and here reaches the end of the feed)
    ts = res.timeseries
    cut_at = res.events.loc[res.events["kind"] == "branch", "end_s"].to_numpy()
    moved_back = 0
    for t0 in backoffs["start_s"]:
        after = ts[(ts["time_s"] > t0) & (ts["time_s"] < t0 + 0.5)]
        if np.any((cut_at > t0) & (cut_at < t0 + 0.5)):
            continue
        assert after["command_speed_m_s"].min() < -0.5
        assert after["trunk_speed_m_s"].min() < -0.1
        moved_back += 1
    assert moved_back >= 1


@pytest.mark.parametrize("fidelity", ["planar", "reduced"])
def test_weak_clamp_slips(head, medium, small, fidelity):
    weak = head.with_cylinder_pressure("roller", 4e6)  # a quarter of the nominal clamp
    res = simulate(weak, medium, feed_speed=2.0, drive="ideal", fidelity=fidelity, dt=1e-3)
    assert res.ok
    assert res.kpis["slip_fraction"] > 0.1
    assert "slip" in kinds(res)
    control = simulate(head, small, feed_speed=2.0, drive="ideal", fidelity=fidelity, dt=1e-3)
    assert control.kpis["slip_fraction"] == 0.0
    assert "slip" not in kinds(control)


def test_over_centre_locking_of_a_constructed_linkage(head, medium):
    """Pivot moved inboard of the edge: the feed load's moment closes the knife.

    Only the constructed knife locks. With the grip law (issue #16) the locked left knife
    pushes the trunk sideways until the right knife sits on its opening stop with up to
    74 kN on it. That is not over centre: the stop reacts that force, not a closing moment.
    The detector therefore leaves out arms on their opening stop
    (``planar.measures._over_centre``); with rigid contacts the run ended before then.
    """
    locking = head.with_arm("upper_knife_left", pivot=(-0.80, 0.05))
    # at 0.5 ms: at 1 ms, since the cutting law is read one step's travel ahead, the left
    # roller's arm locks too for 30 ms (0.64-0.67 s), not at 0.5 or 0.25 ms
    res = simulate(locking, medium, feed_speed=2.0, drive="ideal", dt=5e-4)
    ev = res.events[res.events["kind"] == "locking"]
    assert list(ev["subject"]) == ["upper_knife_left"]
    control = simulate(head, medium, feed_speed=2.0, drive="ideal", dt=5e-4)
    assert "locking" not in kinds(control)


def test_crook_makes_a_knife_bite(head):
    s = np.linspace(0.0, 5.0, 201)
    # a kink rising 17 deg towards +y (steeper than the 10 deg clearance of plain_knife)
    kink = np.where(s > 2.0, np.minimum((s - 2.0) * 0.3, 0.03), 0.0)
    r = np.full_like(s, 0.15)
    crooked = TrunkProfile.from_arrays(s, kink, r, density=1080.0, label="kink")
    straight = TrunkProfile.from_arrays(s, 0.0 * kink, r, density=1080.0, label="straight")
    settings = Settings(dt=1e-3, feed_length=2.0)
    res = simulate(head, crooked, feed_speed=2.0, drive="ideal", settings=settings)
    bites = res.events[res.events["kind"] == "biting"]
    assert "upper_knife_left" in set(bites["subject"])
    assert set(bites["subject"]) <= {"upper_knife_left", "lower_knife_left"}
    control = simulate(head, straight, feed_speed=2.0, drive="ideal", settings=settings)
    assert "biting" not in kinds(control)
