"""The reduced model's knife lift and self-energised rollers, quasi-statically.

A knife arm is held shut by its clamp cylinder only: the cutting force it holds on the
stem is the one whose moment about the pivot balances the cylinder's
(:func:`headopt.head.linkage.static_cut_holds`). A cut whose force would exceed it lifts
the knife up the branch (its penetration p = s - start - g·cot θ_b, the planar model's
rule, :func:`headopt.sim.core.cutting.lifted_penetration`), and lifted farther than the
branch's diameter (and 5 cm) the knife lets it pass uncut
(:func:`headopt.sim.core.cutting.off_stem`). A roller arm's clamp grows with its traction
(:func:`headopt.head.linkage.static_traction_gains`). The case: a 3 m x 200 mm cylinder
with one perpendicular 40 mm branch at 1.2 m, the ideal drive at 4 m/s: the reference
head's knives (16 MPa) let it pass in both models (11-12 of its 40 mm cut, the knife
50 mm off the stem), at 24 MPa both cut it through (after a stall and the re-attack).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from headopt.head import load_head
from headopt.head.design import apply_design
from headopt.head.linkage import (
    arm_angle_for_tip_y,
    rotate_about,
    stack_arms,
    static_clamps,
    static_clamps_and_gains,
    static_cut_holds,
    static_traction_gains,
)
from headopt.sim import BranchSpec, Settings, TrunkProfile, simulate, simulate_many
from headopt.sim.core.cutting import EDGE_RADIUS, PASS_LIFT_MIN
from headopt.sim.reduced.arms import _HOLD_DY, hold_tables

BASE = load_head("kesla25rh_like")
RADIUS, BRANCH_D = 0.1, 0.04  # the stem's radius, the branch's diameter [m]
_ROWS = ("branch", "branch_passed", "branch_uncut")


def _trunk() -> TrunkProfile:
    return TrunkProfile.straight_cylinder(3.0, 2 * RADIUS, branches=[
        BranchSpec(1.2, 1.0, BRANCH_D, math.pi / 2)])


@functools.cache
def _head(knife_pressure: float):
    return apply_design(BASE, {"knife_clamp_pressure": knife_pressure})


@functools.cache
def _run(knife_pressure: float, fidelity: str = "reduced", compiled: bool = True):
    settings = Settings(dt=1e-3 if fidelity == "reduced" else 5e-4,
                        compiled_reduced=compiled)
    return simulate(_head(knife_pressure), _trunk(), feed_speed=4.0, drive="ideal",
                    fidelity=fidelity, settings=settings)


def _outcome(res) -> list[tuple[str, int]]:
    ev = res.events
    rows = ev[ev["kind"].isin(_ROWS)]
    return list(zip(rows["kind"], rows["branch"].astype(int), strict=True))


# ------------------------------------------------------------ the linkage, by virtual work

def _virtual_work(arm, angle: float, h: float = 1e-7):
    """d(cylinder length)/dθ and d(tip)/dθ by central differences."""
    def state(a):
        b = rotate_about(arm.cylinder.arm_anchor, arm.pivot, a)
        f = arm.cylinder.frame_anchor
        return math.hypot(b[0] - f[0], b[1] - f[1]), rotate_about(arm.tip, arm.pivot, a)
    (l1, t1), (l0, t0) = state(angle + h), state(angle - h)
    return (l1 - l0) / (2 * h), ((t1[0] - t0[0]) / (2 * h), (t1[1] - t0[1]) / (2 * h))


@pytest.mark.parametrize("height", [0.06, 0.1, 0.13])
def test_the_hold_balances_the_cylinder_by_virtual_work(height):
    """At F_hold the stem carries nothing: the cylinder's virtual work (it pushes out,
    F_c·dL) and the cutting force's (F·dx_tip, along +x) sum to 0 (an independent route
    to the moment balance)."""
    for arm in BASE.knives:
        angle = arm_angle_for_tip_y(arm, arm.side * height)
        d_len, d_tip = _virtual_work(arm, angle)
        hold = float(static_cut_holds(arm, np.array([angle]))[0])
        assert math.isfinite(hold) and hold > 0
        assert hold * d_tip[0] + arm.cylinder.force * d_len == pytest.approx(
            0.0, abs=1e-6 * arm.cylinder.force)


def test_the_hold_has_no_bound_where_the_cut_closes_the_arm():
    arm = BASE.knives[0]  # its edge 30 mm inboard of its pivot at the reference pose
    above = arm_angle_for_tip_y(arm, arm.side * 0.2)  # the edge outboard of the pivot
    assert np.isinf(static_cut_holds(arm, np.array([above]))[0])


@pytest.mark.parametrize("radius", [0.08, 0.15])
def test_the_traction_gain_by_virtual_work(radius):
    """N side dy_c + (-T) dx_c + F_c dL = 0 for the contact rigid with the arm (the motor
    locked): dN/dT = dx_c / (side dy_c)."""
    roller_radius, h = 0.15, 1e-7
    for arm in BASE.rollers:
        angle = arm_angle_for_tip_y(arm, arm.side * (radius + roller_radius))
        axis = rotate_about(arm.tip, arm.pivot, angle)
        contact = (axis[0], axis[1] - arm.side * roller_radius)  # on the stem's surface
        ahead, behind = (rotate_about(contact, arm.pivot, e) for e in (h, -h))
        dx, dy = ((a - b) / (2 * h) for a, b in zip(ahead, behind, strict=True))
        gain = float(static_traction_gains(arm, np.array([angle]), roller_radius)[0])
        assert gain == pytest.approx(dx / (arm.side * dy), rel=1e-6)
        assert gain > 0  # pulling closes the arm: it self-energises


def test_the_clamps_and_gains_at_once_are_each_ones_bit_for_bit():
    """:func:`static_clamps_and_gains` (one moment balance, the reduced model's arm
    tables) gives :func:`static_clamps`' and :func:`static_traction_gains`' numbers
    exactly, on the stacked arms of a head at many poses."""
    stack = stack_arms(BASE.arms)
    contact = np.array([[0.15 if a.kind == "roller" else 0.0] for a in BASE.arms])
    angles = np.linspace(-0.6, 0.6, 241)[None, :] * np.ones((len(BASE.arms), 1))
    clamps, gains = static_clamps_and_gains(stack, angles, contact)
    assert clamps.tobytes() == static_clamps(stack, angles, contact).tobytes()
    assert gains.tobytes() == static_traction_gains(stack, angles, contact).tobytes()


# ---------------------------------------------------------------- the reduced model's lift

def test_a_branch_beyond_the_knife_hold_passes_uncut():
    res = _run(16e6)
    assert res.ok, res.failure_reason
    assert _outcome(res) == [("branch_passed", 0)]
    assert res.kpis["branches_uncut"] == 1 and res.meta["stubs"] == []
    row = res.events[res.events["kind"] == "branch_passed"].iloc[0]
    lift = float(row["detail"].split("the knife ")[1].split(" mm")[0]) * 1e-3
    assert lift >= max(BRANCH_D, PASS_LIFT_MIN) - 1e-3
    # the balance: the cut's force rose beyond what the knife holds on the stem and no
    # higher than what it holds at the lift where it let the branch pass
    knives = [a.name for a in BASE.knives]  # the rows of the hold tables
    hold = hold_tables(_head(16e6))[knives.index(row["subject"])]
    on_stem = np.interp(RADIUS, np.arange(hold.size) * _HOLD_DY, hold)
    passing = np.interp(RADIUS + max(BRANCH_D, PASS_LIFT_MIN),
                        np.arange(hold.size) * _HOLD_DY, hold)
    assert on_stem < 0.5 * row["peak_force_N"]
    assert row["peak_force_N"] <= passing * (1 + 1e-9)


def test_a_stronger_knife_clamp_cuts_it():
    res = _run(24e6)
    assert res.ok, res.failure_reason
    assert _outcome(res) == [("branch", 0)]
    assert res.kpis["branches_uncut"] == 0
    assert [s["branch"] for s in res.meta["stubs"]] == [0]
    assert res.meta["stubs"][0]["stub_m"] < max(BRANCH_D, PASS_LIFT_MIN)


@pytest.mark.parametrize("pressure", [16e6, 24e6])
def test_the_planar_model_has_the_same_outcome(pressure):
    red, pla = _run(pressure), _run(pressure, "planar")
    assert pla.ok, pla.failure_reason
    assert _outcome(red) == _outcome(pla)
    for k in ("branches_uncut", "cannot_process"):
        assert red.kpis[k] == pla.kpis[k], k


def test_the_interpreted_loop_lifts_alike():
    a, b = _run(16e6), _run(16e6, compiled=False)
    for k, v in a.kpis.items():
        assert b.kpis[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
    assert list(a.events["kind"]) == list(b.events["kind"])
    assert list(a.events["detail"]) == list(b.events["detail"])


def test_the_edge_radius_is_the_planar_edge():
    from headopt.sim.planar.space import EDGE_RADIUS as planar_edge
    assert planar_edge is EDGE_RADIUS


def test_the_batch_route_gives_each_stem_its_one_stem_result():
    from headopt.trees import generate_population

    oaks = generate_population("oak", 2, 20261213, levels=2, sweep_class="2-4", harvest=True)
    heads = [_head(16e6), _head(24e6), BASE, apply_design(BASE, {"clamp_pressure": 9e6})]
    trunks = [_trunk(), _trunk(), oaks[0], oaks[1]]
    alone = [simulate(h, t, feed_speed=4.0, drive="ideal", fidelity="reduced")
             for h, t in zip(heads, trunks, strict=True)]
    together = simulate_many(heads, trunks, feed_speed=4.0, drive="ideal")
    passed = 0
    for a, b in zip(alone, together, strict=True):
        assert a.ok and b.ok
        assert a.kpis.keys() == b.kpis.keys()
        assert all(a.kpis[k] == b.kpis[k] or (a.kpis[k] != a.kpis[k] and
                                              b.kpis[k] != b.kpis[k]) for k in a.kpis)
        assert a.events.equals(b.events) and a.energy == b.energy
        assert a.meta["stubs"] == b.meta["stubs"]
        passed += int((a.events["kind"] == "branch_passed").sum())
    assert passed >= 2  # the batch does carry knives lifted off the stem
