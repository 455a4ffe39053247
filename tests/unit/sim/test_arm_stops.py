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
from headopt.sim.planar.contacts import _carried_load, _implicit_spring, _stop_force

#: a 10 kg mass on a 10 MN/m stop, damping ratio 0.7
_M, _K = 10.0, 1e7
_C = 2.0 * 0.7 * math.sqrt(_K * _M)


def _stepped(omega_dt: float, v0: float, load: float, n: int) -> tuple[float, float, float]:
    """The mass stepped as the loop steps a stop: the force from the step's start (the
    penetration the step's motion reaches, the rest of the load carried from the last
    step), then Chipmunk's step, which moves the bodies with their velocities first and
    then applies the forces (pymunk 7.4). Returns its deepest penetration x ω / v0 (NaN
    without ``v0``), its speed at the end [m/s] and its penetration x k / P at the end."""
    dt = omega_dt / math.sqrt(_K / _M)
    x, v, v_prev, f_prev, x_max = 0.0, v0, math.nan, 0.0, 0.0
    for _ in range(n):
        x1 = x + v * dt
        f = 0.0
        if x1 > 0.0:
            load_est = _carried_load.py_func(_M, v, v_prev, f_prev, dt)
            f = _stop_force.py_func(_K, _C, _M, x1, v, dt, load_est)
            v_prev, f_prev = v, f
        else:
            v_prev, f_prev = math.nan, 0.0
        x += v * dt
        v += (load - f) / _M * dt
        x_max = max(x_max, x)
    omega = math.sqrt(_K / _M)
    return (x_max * omega / v0 if v0 else math.nan), v, (x * _K / load if load else math.nan)


def _impact(omega_dt: float) -> tuple[float, float]:
    """The mass hitting the stop at 1 m/s: its deepest penetration x ω / v0 and its speed
    after the bounce [m/s]."""
    depth, v, _ = _stepped(omega_dt, 1.0, 0.0, int(round(40.0 / omega_dt)))
    return depth, v


def test_the_stop_update_is_one_sided_and_bounces_an_impact_off_slower():
    """No tension; an impact never gains speed up to ω·dt = 1.2 (a knife arm on its stop
    at 1 ms: 0.82; the linear update is stable to 2), and the impact converges in the
    step: its deepest penetration is 12 % beyond the resolved one's at ω·dt = 0.2 (a knife
    arm at 0.25 ms), 5 % at 0.1, and the bounce as the resolved impact's (ω·dt = 0.025:
    21 % of the impact speed; the one-sided dashpot lets go before the spring is relaxed,
    so more than a linear oscillator's e^(-ζπ/√(1-ζ²)) = 4.6 %). The former update (the
    knife edges' backward Euler on a free mass at the state before the step) went in a
    step late: 55 % deeper at ω·dt = 0.2."""
    h = 0.5 * 1e-3 / _M
    assert _stop_force.py_func(_K, _C, _M, 1e-4, -50.0, 1e-3, 0.0) == 0.0  # leaving: no pull
    assert _stop_force.py_func(_K, _C, _M, 1e-4, 0.0, 1e-3, 0.0) == pytest.approx(
        _K * 1e-4 / (1.0 + _C * h))
    for omega_dt in (1.2, 0.82, 0.5, 0.2, 0.05):
        depth, v = _impact(omega_dt)
        assert -1.0 < v < 0.0  # bounced off, slower than it came
    resolved = _impact(0.025)
    assert resolved[1] == pytest.approx(-0.214, abs=0.01)
    assert _impact(0.2)[0] == pytest.approx(resolved[0], rel=0.13)
    assert _impact(0.1)[0] == pytest.approx(resolved[0], rel=0.06)
    assert _impact(0.2)[1] == pytest.approx(resolved[1], rel=0.15)


@pytest.mark.parametrize("omega_dt", [0.05, 0.2, 0.82, 1.5])
def test_an_arm_held_on_its_stop_bears_the_load_at_the_stops_stiffness(omega_dt):
    """Pressed onto the stop by a steady 1 kN it comes to rest at x = P / k at any step:
    the former update (the arm taken as a free mass) settled at 1 + (k dt + c) dt / m
    times that, 1.32 at ω·dt = 0.2 (a knife arm at 0.25 ms), which moved a trunk held
    between a cut and a roller arm on its stop with the step."""
    _, v, depth = _stepped(omega_dt, 0.0, 1e3, int(round(400.0 / omega_dt)))
    assert depth == pytest.approx(1.0, rel=1e-9)
    assert abs(v) < 1e-9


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
