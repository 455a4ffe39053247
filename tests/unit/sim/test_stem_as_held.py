"""The stem as the head holds it: re-attack outcomes, top and crown, ground drag, braking,
cross-cut time and the feed length of a bucked stem (reduced model: fast, and its books
close exactly, so the closed forms hold to round-off)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from headopt.head import load_head
from headopt.laws.ground import STANDARD_GRAVITY, ground_drag_force, ground_supported_mass
from headopt.sim import BranchSpec, Settings, TrunkProfile, simulate
from headopt.sim.core.control import BRAKE_CREEP_FRACTION
from headopt.sim.core.scene import build_scene, knife_start
from headopt.sim.names import KPI_NAMES, OUTCOME_KPI_NAMES, STUB_KPI_NAMES, TIME_KPI_NAMES
from headopt.sim.result import NO_REATTACK, StallPolicy, outcome_kpis
from headopt.sim.trunk import ATTACHED_TOP, HELD_TOP
from headopt.uq.intervals import wilson

HEAD = "kesla25rh_like"


def _branchy(diameter: float) -> TrunkProfile:
    return TrunkProfile.straight_cylinder(
        5.0, 0.3, branches=[BranchSpec(1.8, 1.0, diameter, math.pi / 2)])


def _with_top(trunk: TrunkProfile, mass: float, centre_s: float, inertia: float = 50.0,
              log_length: float | None = None) -> TrunkProfile:
    trunk.meta[ATTACHED_TOP] = {"mass_kg": mass, "inertia_kgm2": inertia,
                                "centre_m": (centre_s, 0.0)}
    trunk.meta["log_length_m"] = log_length
    return trunk


# ---------------------------------------------------------------- stall outcome KPIs

def test_every_run_reports_the_outcome_and_time_kpis():
    res = simulate(HEAD, _branchy(0.03), feed_speed=4.0, fidelity="reduced", dt=1e-3)
    assert set(OUTCOME_KPI_NAMES + TIME_KPI_NAMES) <= set(res.kpis)
    assert set(res.kpis) == set(KPI_NAMES) | set(STUB_KPI_NAMES)  # its knives may lift


def test_a_stall_cleared_by_a_reattack_is_a_first_attack_stall_not_cannot_process():
    # a 70 mm branch at 4 m/s: the first attack stalls, the head's re-attack (its file's
    # processing block: 0.5 m back, 3 attempts) passes it
    res = simulate(HEAD, _branchy(0.07), feed_speed=4.0, fidelity="reduced", dt=1e-3)
    k = res.kpis
    assert res.meta["stall_policy"] == vars(StallPolicy.of_head(load_head(HEAD)))
    assert k["stalls"] >= 1 and k["first_attack_stall"] == 1.0
    assert k["cannot_process"] == 0.0 and res.meta["end_reason"] == "delimbed"
    assert k["attempts"] == k["stalls"] >= 1
    # each re-attack costs at least the stall window and the back-off distance at the
    # reverse speed (0.3 s + 0.5 m / 2 m/s)
    assert k["reattack_time_s"] > k["attempts"] * (0.3 + 0.5 / 2.0)
    # without re-attack the same stem cannot be processed
    once = simulate(HEAD, _branchy(0.07), feed_speed=4.0, fidelity="reduced",
                    stall_policy=NO_REATTACK, dt=1e-3)
    assert once.kpis["first_attack_stall"] == 1.0 and once.kpis["cannot_process"] == 1.0
    assert once.kpis["attempts"] == 0.0 and once.kpis["reattack_time_s"] == 0.0


def test_reattack_time_on_a_constructed_run_is_the_closed_form():
    # forward to 1.0 m at t = 1 s (stall window from 0.7 s), back to 0.5 m at 1.5 s,
    # forward again, back at 1.0 m at t = 2.0 s, on to 2 m: 1.3 s lost
    t = np.linspace(0.0, 3.0, 301)
    x = np.interp(t, [0.0, 1.0, 1.5, 2.0, 3.0], [0.0, 1.0, 0.5, 1.0, 2.0])
    ts = pd.DataFrame({"time_s": t, "trunk_position_m": x})
    ev = pd.DataFrame({"kind": ["stall", "backoff", "end"], "start_s": [0.7, 1.0, 3.0],
                       "end_s": [1.0, np.nan, 3.0]})
    k = outcome_kpis(ev, ts, "delimbed", delimbing_time=3.0, distance=2.0)
    assert k["reattack_time_s"] == pytest.approx(1.3, abs=1e-9)
    assert (k["first_attack_stall"], k["cannot_process"], k["attempts"]) == (1.0, 0.0, 1.0)
    k = outcome_kpis(ev.iloc[:1], ts, "stalled", delimbing_time=1.0, distance=1.0)
    assert (k["first_attack_stall"], k["cannot_process"], k["attempts"],
            k["reattack_time_s"]) == (1.0, 1.0, 0.0, 0.0)


def test_population_shares_carry_wilson_intervals():
    from headopt.report.outcomes import stall_outcomes

    fa = np.array([1, 1, 0, 1, 0, 0, 0, 1, 0, 0], dtype=float)
    cp = np.array([0, 1, 0, 0, 0, 0, 0, 0, 0, 0], dtype=float)
    runs = pd.DataFrame({"first_attack_stall": fa, "cannot_process": cp,
                         "attempts": 2 * fa, "reattack_time_s": 1.5 * fa})
    rec = stall_outcomes(runs)
    assert rec["first_attack"]["stalled"] == 4 and rec["cannot_process"]["stalled"] == 1
    assert (rec["first_attack"]["lower"], rec["first_attack"]["upper"]) == pytest.approx(
        wilson(4, 10), abs=1e-15)
    assert (rec["cannot_process"]["lower"], rec["cannot_process"]["upper"]) == \
        pytest.approx(wilson(1, 10), abs=1e-15)
    assert rec["attempts_per_stem"] == pytest.approx(0.8)
    assert rec["reattack_time_s"] == pytest.approx(0.6)
    assert rec["reattack_time_stalled_s"] == pytest.approx(1.5)


# ---------------------------------------------------------------- top, crown, ground

def test_held_stem_adds_the_top_and_crown_by_parallel_axes():
    stem = TrunkProfile.straight_cylinder(6.0, 0.3)
    held = _with_top(TrunkProfile.straight_cylinder(6.0, 0.3), 80.0, 9.0, 40.0).held()
    m_s, s_s = stem.mass, stem.centre_of_mass[0]
    m = m_s + 80.0
    sc = (m_s * s_s + 80.0 * 9.0) / m
    assert held.mass == pytest.approx(m, rel=1e-12)
    assert held.centre_of_mass[0] == pytest.approx(sc, rel=1e-12)
    assert held.inertia == pytest.approx(stem.inertia + m_s * (s_s - sc) ** 2 + 40.0
                                         + 80.0 * (9.0 - sc) ** 2, rel=1e-12)
    assert held.held() is held  # a second call changes nothing
    assert held.meta["stem_mass_kg"] == pytest.approx(m_s) and HELD_TOP in held.meta
    # the rest after a cross-cut keeps the top, moved into its coordinates, and is held
    rest = held.above(2.0, [])
    assert rest.mass == pytest.approx(stem.above(2.0, []).mass + 80.0, rel=1e-12)
    assert rest.meta[HELD_TOP]["centre_m"][0] == pytest.approx(7.0, abs=1e-12)


def test_crown_mass_raises_the_restart_inertia_a_equals_f_over_m():
    # knife friction off and one sample per step: the trunk's acceleration in each step
    # is the rollers' traction less the ground's drag over the held mass
    head = dataclasses.replace(load_head(HEAD), knife_friction=0.0)
    settings = Settings(dt=1e-3, sample_rate=1000.0)
    bare = TrunkProfile.straight_cylinder(6.0, 0.3)
    topped = _with_top(TrunkProfile.straight_cylinder(6.0, 0.3), 300.0, 9.0)
    runs = {}
    for name, trunk in (("bare", bare), ("topped", topped)):
        res = simulate(head, trunk, feed_speed=4.0, fidelity="reduced", settings=settings)
        ts = res.timeseries.iloc[:80]  # the start: acceleration from rest
        # sample k ends step k (at (k + 1)·dt); the trunk is at rest at t = 0
        v = np.concatenate([[0.0], ts["trunk_speed_m_s"].to_numpy()])
        f = (ts["traction_roller_left_N"] + ts["traction_roller_right_N"]).to_numpy()
        moving = v[1:] > 1e-6
        assert moving.sum() > 40
        a = np.diff(v) / settings.dt
        mass = trunk.held().mass
        f_g = res.meta["ground_drag_N"]
        assert np.allclose(a[moving], (f[moving] - f_g) / mass, rtol=1e-6, atol=1e-6)
        # the rollers' impulse over the start is the held mass's momentum plus the drag's
        impulse = float(np.sum(f[moving] - f_g)) * settings.dt
        assert impulse == pytest.approx(mass * (v[-1] - v[np.argmax(moving)]), rel=1e-6)
        runs[name] = (mass, f_g)
    assert runs["topped"][0] == pytest.approx(runs["bare"][0] + 300.0)
    assert runs["bare"][1] == 0.0 and runs["topped"][1] > 0.0


def test_ground_drag_is_mu_m_ground_g():
    assert ground_drag_force(0.6, 100.0) == pytest.approx(0.6 * 100.0 * 9.80665)
    assert STANDARD_GRAVITY == 9.80665
    head = load_head(HEAD)
    trunk = _with_top(TrunkProfile.straight_cylinder(8.0, 0.3), 120.0, 11.0).held()
    scene = build_scene(head, trunk, feed_speed=4.0, drive="torque_limited",
                        params={"stress_perpendicular": 22e6, "stress_parallel": 24e6,
                                "cutting_coefficient_x": 7.76e6,
                                "cutting_coefficient_z": 182.09e6,
                                "cutting_coefficient_edge": 85.27e3}, end_margin=0.1)
    # the stem beyond the rollers and the top, on the head and the ground at the top
    hold = scene.start_s - (max(a.tip[0] for a in head.rollers)
                            - min(a.tip[0] for a in head.knives))
    stem_beyond = trunk.meta["stem_mass_kg"] * (8.0 - hold) / 8.0
    moment = stem_beyond * 0.5 * (8.0 + hold) + 120.0 * 11.0
    m_b = stem_beyond + 120.0
    m_g = m_b * ((moment / m_b) - hold) / (11.0 - hold)
    assert scene.ground_mass == pytest.approx(m_g, rel=1e-9)
    assert scene.ground_drag == pytest.approx(head.processing.ground_friction * m_g * 9.80665,
                                              rel=1e-9)
    assert ground_supported_mass(10.0, 3.0, 1.0, 5.0) == pytest.approx(5.0)
    assert ground_supported_mass(10.0, 9.0, 1.0, 5.0) == pytest.approx(10.0)  # bounded


# ---------------------------------------------------------------- braking, saw, length

def test_the_feed_brakes_to_its_mark_within_the_drive_slew_rate():
    settings = Settings(dt=1e-3, sample_rate=1000.0, feed_length=2.0)
    res = simulate(HEAD, TrunkProfile.straight_cylinder(6.0, 0.3), feed_speed=4.0,
                   fidelity="reduced", settings=settings)
    ts = res.timeseries
    accel = 4.0 / settings.ramp_time
    cmd = ts["command_speed_m_s"].to_numpy()
    assert np.min(np.diff(cmd)) / settings.dt >= -accel * (1 + 1e-9)  # the command's limit
    x, v = ts["trunk_position_m"].to_numpy(), ts["trunk_speed_m_s"].to_numpy()
    assert x[-1] == pytest.approx(2.0, abs=0.01)  # stopped at the mark
    assert v[-1] < 0.15 * 4.0  # near rest, not at the feed speed
    braking = np.nonzero(cmd < 0.99 * 4.0)[0]
    braking = braking[braking > np.argmax(cmd)]
    # the trunk's mean deceleration over the braking is the command's
    span = ts["time_s"].to_numpy()[braking[-1]] - ts["time_s"].to_numpy()[braking[0]]
    assert (v[braking[0]] - v[-1]) / span <= accel * 1.05
    assert cmd[-1] == pytest.approx(BRAKE_CREEP_FRACTION * 4.0, rel=0.05) or cmd[-1] < 0.5


def _bucked(length=12.0, log_length=4.0, branches=()):
    trunk = TrunkProfile.straight_cylinder(length, 0.3, branches=branches)
    return _with_top(trunk, 60.0, length + 2.0, log_length=log_length)


def test_cross_cut_time_adds_n_cuts_times_the_saw_cycle():
    head = load_head(HEAD)
    res = simulate(head, _bucked(), feed_speed=4.0, fidelity="reduced", dt=1e-3)
    k = res.kpis
    fed = [lg for lg in res.meta["logs"] if "fed_m" in lg]
    assert k["cross_cuts"] == len(fed) - 1 >= 1
    assert (res.events["kind"] == "buck").sum() == k["cross_cuts"]
    assert k["processing_time_s"] - k["delimbing_time_s"] == pytest.approx(
        k["cross_cuts"] * head.processing.cross_cut_time, abs=1e-12)
    distance = k["mean_speed_m_s"] * k["delimbing_time_s"]
    assert k["time_per_metre_s_m"] == pytest.approx(k["processing_time_s"] / distance)


def test_a_bucked_stem_is_fed_its_length_whatever_its_branches():
    head = load_head(HEAD)
    bare = simulate(head, _bucked(), feed_speed=4.0, fidelity="reduced", dt=1e-3)
    x_first = min(a.tip[0] for a in head.knives)
    grip = 12.0 - (max(a.tip[0] for a in head.rollers) - x_first) - 0.2
    total = sum(lg.get("fed_m", 0.0) for lg in bare.meta["logs"])
    assert total == pytest.approx(grip - knife_start(head), abs=0.05)  # not 0.1 m
    assert bare.kpis["cannot_process"] == 0.0
    logs = [lg for lg in bare.meta["logs"] if "fed_m" in lg]
    assert [lg["fed_m"] for lg in logs[:-1]] == pytest.approx([4.0] * (len(logs) - 1),
                                                              abs=0.01)
    branchy = simulate(head, _bucked(branches=[BranchSpec(2.0, 1.0, 0.02, 1.2)]),
                       feed_speed=4.0, fidelity="reduced", dt=1e-3)
    assert sum(lg.get("fed_m", 0.0) for lg in branchy.meta["logs"]) == pytest.approx(
        total, abs=0.05)
    # each restart records the distance from the knives to the next branch
    first = branchy.meta["logs"][0]
    b = BranchSpec(2.0, 1.0, 0.02, 1.2)
    assert first["knife_to_branch_m"] == pytest.approx(
        2 * b.position - b.upper_end - knife_start(head), abs=1e-12)
    assert branchy.meta["logs"][1]["knife_to_branch_m"] is None  # severed in log 0


def test_a_stem_stuck_on_a_branch_while_braking_to_its_mark_stalls():
    # an 80 mm branch met in the last 0.2 m before the mark, at the braking curve's speed:
    # the stall monitor runs at the braking command too, so the stem stalls (and is
    # re-attacked) instead of waiting for the time limit
    start = knife_start(load_head(HEAD))
    trunk = TrunkProfile.straight_cylinder(
        6.0, 0.3, branches=[BranchSpec(start + 0.85, 1.0, 0.08, math.pi / 2)])
    res = simulate(HEAD, trunk, feed_speed=4.0, fidelity="reduced",
                   settings=Settings(feed_length=1.0, dt=1e-3), stall_policy=NO_REATTACK)
    assert res.meta["end_reason"] == "stalled" and res.kpis["stalls"] == 1
    assert res.kpis["delimbing_time_s"] < 2.0
