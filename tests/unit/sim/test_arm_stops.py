"""The arms' compliant rotation stops (planar model, grip law).

Chipmunk's rigid limit joint stopped an arm within one step, and the roller its motor
holds to the arm with it: with the ideal drive the roller's torque there was J·Δω/dt,
6.1 / 12.6 / 22.0 kN·m at 0.5 / 0.25 / 0.125 ms on as-harvested oak 33 of the reference
population (its right roller arm reaching its opening stop). A one-sided spring and
dashpot about the pivot (``Settings.stop_stiffness``, ``stop_damping_ratio``) stops it
over a few milliseconds instead, which the step resolves.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from headopt.sim import Settings, simulate
from headopt.sim.planar.contacts import _implicit_spring


def _spring(k, c, m, x, xdot, dt):
    """The stops' update: the mass taken as free (no other load)."""
    return _implicit_spring.py_func(k, c, m, x, xdot, dt, 0.0)


def _impact(omega_dt: float) -> tuple[float, float]:
    """A 10 kg mass hitting a 10 MN/m stop (damping ratio 0.7) at 1 m/s, stepped as the
    loop steps (the force from the step's start, then Chipmunk's semi-implicit Euler):
    its deepest penetration x ω / v0 and its speed after the bounce [m/s]."""
    m, k = 10.0, 1e7
    omega = math.sqrt(k / m)
    c = 2.0 * 0.7 * math.sqrt(k * m)
    dt = omega_dt / omega
    x, v, x_max = 0.0, 1.0, 0.0
    for _ in range(int(round(40.0 / omega_dt))):
        f = _spring(k, c, m, x, v, dt) if x > 0.0 else 0.0
        v -= f / m * dt
        x += v * dt
        x_max = max(x_max, x)
    return x_max * omega, v


def test_the_stop_update_is_one_sided_and_stable_at_any_step():
    """Backward Euler of m x'' = -F(x, x'): no tension; an impact never gains speed,
    even at ω·dt = 20 (the explicit update's limit is 2), and at ω·dt = 0.5 (a roller arm
    on its stop at 1 ms) it bounces as the resolved impact does (ω·dt = 0.05: 21 % of
    the impact speed; the one-sided dashpot lets go before the spring is relaxed, so
    more than a linear oscillator's e^(-ζπ/√(1-ζ²)) = 4.6 %)."""
    k, c, m = 1e7, 2.0 * 0.7 * math.sqrt(1e8), 10.0
    assert _spring(k, c, m, -1e-3, 0.0, 1e-3) == 0.0  # off the stop: nothing
    assert _spring(k, c, m, 1e-4, -50.0, 1e-3) == 0.0  # leaving fast: no pull
    assert _spring(k, c, m, 1e-4, 0.0, 1e-3) > 0.0
    for omega_dt in (20.0, 2.0, 0.5, 0.05):
        depth, v = _impact(omega_dt)
        assert -1.0 < v < 0.0  # bounced off, slower than it came
        assert depth <= max(omega_dt, 1.0)  # at most the first step's travel
    resolved, coarse = _impact(0.05)[1], _impact(0.5)[1]
    assert coarse == pytest.approx(resolved, rel=0.25)
    assert resolved == pytest.approx(-0.213, abs=0.01)


def _held(omega_dt: float, carried: bool) -> float:
    """A 10 kg mass pressed onto a 10 MN/m contact (damping ratio 0.7) by a steady 1 kN,
    stepped as the loop steps, the rest of the load carried from the last step as the
    knife edges do (or the mass taken as free): its depth at rest x·k / P."""
    m, k, p_load = 10.0, 1e7, 1e3
    c = 2.0 * 0.7 * math.sqrt(k * m)
    dt = omega_dt / math.sqrt(k / m)
    x, v, v_prev, f_prev = 0.0, 0.0, math.nan, 0.0
    for _ in range(int(round(400.0 / omega_dt))):
        load = m * (v - v_prev) / dt + f_prev if carried and v_prev == v_prev else 0.0
        f = _implicit_spring.py_func(k, c, m, x, v, dt, load) if x > 0.0 else 0.0
        v_prev, f_prev = (v, f) if x > 0.0 else (math.nan, 0.0)
        v += (p_load - f) / m * dt
        x += v * dt
    return x * k / p_load


def test_a_contact_held_by_a_steady_load_bears_it_at_its_own_stiffness():
    """Backward Euler on a free mass settles under a steady load P at F = k x / (1 + (k dt
    + c) dt / m): the spring softer by the step (1.63 for the knife edges at 0.25 ms).
    With the rest of the load carried from the last step F = k x at rest, at any step."""
    for omega_dt in (0.05, 0.35, 1.42, 5.0):
        k, m = 1e7, 10.0
        dt = omega_dt / math.sqrt(k / m)
        kc = k * dt + 2.0 * 0.7 * math.sqrt(k * m)
        assert _held(omega_dt, carried=False) == pytest.approx(1.0 + kc * dt / m, rel=1e-6)
        assert _held(omega_dt, carried=True) == pytest.approx(1.0, rel=1e-6)


@functools.cache
def _oak(index: int):
    from headopt.trees import generate_population
    from headopt.trees.api import resolve_spec

    trees = generate_population("oak", 48, 20261213, sweep_class="2-4", levels=2,
                                harvest=resolve_spec("oak").harvest)
    return trees[index]


@functools.cache
def _run(dt: float, contact: str = "grip"):
    return simulate("kesla25rh_like", _oak(4), feed_speed=4.0, drive="ideal",
                    settings=Settings(dt=dt, roller_contact=contact))


@pytest.mark.slow
def test_an_arm_on_its_stop_does_not_jolt_the_ideal_drive():
    """As-harvested oak 4, ideal drive: the peak torque of the branch contacts is a
    cut's (~4.3 kN·m) at 0.25 and 0.125 ms alike (the planar model's default step and
    half of it), not the stop's J·Δω/dt; the stops act and their book is a loss. (Oak
    33, where the rigid stop jolted the roller, no longer swings an arm onto its stop
    since a knife lifted off the stem cuts the branch where its edge is.)"""
    half, quarter = _run(2.5e-4), _run(1.25e-4)
    assert half.ok and quarter.ok
    peaks = [r.kpis["peak_roller_torque_Nm"] for r in (half, quarter)]
    assert peaks[1] == pytest.approx(peaks[0], rel=0.05)
    assert max(peaks) < 6e3
    for r in (half, quarter):
        assert r.energy["stop_losses_J"] > 0.0
        # a roller arm reaches its stop (0.3499 rad open; 0.362 rad on the left)
        ts = r.timeseries
        assert np.abs(ts["angle_roller_left_rad"]).max() > 0.3499
