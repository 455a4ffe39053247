"""The hydraulic roller drive (sim.core.hydraulics) and its use in the reduced model.

Closed forms of the oil column and the valve lag, the per-step books' identity, the
relief's torque limit, and the reduced model's books and execution routes.
"""

import dataclasses
import math

import numpy as np
import pytest

from headopt.sim import Settings, simulate
from headopt.sim.core.hydraulics import (
    HYDRAULIC,
    hydraulic_config,
    hydraulic_step,
    oil_column,
    valve_flow,
)
from headopt.sim.names import HYDRAULIC_KPI_NAMES


def _params(head):
    h = head.drive.hydraulic
    rec = hydraulic_config(displacement=h.displacement, efficiency=h.efficiency,
                           relief_pressure=h.relief_pressure, pump_flow=h.pump_flow,
                           n_motors=len(head.rollers), bulk_modulus=h.bulk_modulus,
                           line_volume=h.line_volume, leakage=h.leakage,
                           loop_bandwidth=h.loop_bandwidth)[0]
    return tuple(float(rec[n]) for n in HYDRAULIC.names)


def test_head_data_and_torque_limit(head):
    """The relief pressure sets the torque limit: η D p / 2π, about the paper's 2500 N·m."""
    h = head.drive.hydraulic
    assert h.relief_pressure == pytest.approx(35e6)
    assert h.pump_flow == pytest.approx(340e-3 / 60.0)
    assert h.max_torque == pytest.approx(h.efficiency * h.displacement * h.relief_pressure
                                         / (2 * math.pi), rel=1e-12)
    assert h.max_torque == pytest.approx(2500.0, rel=0.01)


def test_oil_column_is_exact_for_any_step():
    """With the speed held the pressure follows p_eq (1 - exp(-β C_L t / V)) whatever dt."""
    q_m, stiff, leak, p_rel = 8e-5, 1.4e12, 4e-12, 1e12
    q, w = 2e-3, 10.0
    p_eq = (q - q_m * w) / leak
    for n in (1, 7, 100):
        p = 0.0
        for _ in range(n):
            p, _, _ = oil_column(p, q, w, q_m, stiff, leak, p_rel, 0.05 / n)
        assert p == pytest.approx(p_eq * -math.expm1(-stiff * leak * 0.05), rel=1e-12)
    # no leakage: the linear limit
    p, p_leak, v_rel = oil_column(1e6, q, w, q_m, stiff, 0.0, p_rel, 1e-3)
    assert p == pytest.approx(1e6 + stiff * 1e-3 * (q - q_m * w), rel=1e-14)
    assert p_leak == 0.0 and v_rel == 0.0


def test_relief_holds_the_pressure_and_books_the_excess():
    q_m, stiff, p_rel = 8e-5, 1.4e12, 35e6
    p, _, v_rel = oil_column(34e6, 3e-3, 0.0, q_m, stiff, 0.0, p_rel, 1e-3)
    assert p == p_rel
    assert v_rel == pytest.approx((34e6 + stiff * 3e-6 - p_rel) / stiff, rel=1e-12)
    p, _, v_rel = oil_column(-34e6, -3e-3, 0.0, q_m, stiff, 0.0, p_rel, 1e-3)
    assert p == -p_rel and v_rel < 0


def test_valve_lag_is_exact_and_limited():
    """First-order lag towards q_m ω_cmd, clipped at the motor's share of the pump flow."""
    q_m, q_max, tau = 8e-5, 2.8e-3, 0.03
    for n in (1, 10):
        q = 0.0
        for _ in range(n):
            q = valve_flow(q, 20.0, q_m, q_max, tau, 0.02 / n)
        assert q == pytest.approx(q_m * 20.0 * -math.expm1(-0.02 / tau), rel=1e-12)
    q = 0.0
    for _ in range(2000):
        q = valve_flow(q, 1e3, q_m, q_max, tau, 1e-3)
    assert q == pytest.approx(q_max, rel=1e-12)


def test_step_books_identity(head):
    """Below the relief: input − leakage − oil energy = the displaced work q_m p_mid ω dt."""
    prm = _params(head)
    q_m = prm[0]
    rng = np.random.default_rng(16)
    for _ in range(50):
        p, q = rng.uniform(-20e6, 20e6), rng.uniform(-2e-3, 2e-3)
        w_cmd, w = rng.uniform(-30, 30), rng.uniform(-30, 30)
        p_new, q_new, torque, inp, rel, leak, oil = hydraulic_step(p, q, w_cmd, w, 1e-3,
                                                                   *prm)
        if rel:
            continue
        displaced = q_m * 0.5 * (p + p_new) * w * 1e-3
        assert inp - leak - oil == pytest.approx(displaced, abs=1e-9 * (abs(inp) + 1.0))
        assert torque == pytest.approx(prm[1] * q_m * p_new, rel=1e-14)


@pytest.fixture(scope="module")
def hydraulic_runs(head, two_branch_trunk):
    return {dt: simulate(head, two_branch_trunk, feed_speed=4.0, fidelity="reduced",
                         drive="hydraulic", settings=Settings(dt=dt))
            for dt in (1e-3, 2.5e-4)}


def test_reduced_hydraulic_books_close(hydraulic_runs, head):
    res = hydraulic_runs[1e-3]
    assert res.ok, res.failure_reason
    e = res.energy
    # the mechanical books close exactly in discrete time, as with the other drives
    assert abs(e["residual_J"]) < 1e-9 * e["motor_J"]
    # the hydraulic books: input = relief + leakage + oil + motor losses + shaft work
    assert e["hydraulic_input_J"] > e["motor_J"] > 0
    assert e["motor_losses_J"] == pytest.approx(
        (1 / head.drive.hydraulic.efficiency - 1) * e["motor_J"], rel=1e-9)
    assert abs(e["hydraulic_residual_J"]) < 5e-3 * e["hydraulic_input_J"]
    # the residual is the semi-implicit coupling's O(dt) term: it shrinks with the step
    fine = hydraulic_runs[2.5e-4].energy
    assert abs(fine["hydraulic_residual_J"]) < 0.5 * abs(e["hydraulic_residual_J"])


def test_reduced_hydraulic_limits_and_records(hydraulic_runs, head, two_branch_trunk):
    res = hydraulic_runs[1e-3]
    h = head.drive.hydraulic
    assert res.kpis["peak_roller_torque_Nm"] <= h.max_torque * (1 + 1e-12)
    assert res.kpis["peak_pressure_MPa"] <= h.relief_pressure / 1e6 * (1 + 1e-12)
    assert set(HYDRAULIC_KPI_NAMES) <= set(res.kpis)
    ts = res.timeseries
    name = head.rollers[0].name
    p, q = ts[f"pressure_{name}_Pa"].to_numpy(), ts[f"flow_{name}_m3_s"].to_numpy()
    assert np.allclose(ts[f"hydraulic_power_{name}_kW"], p * q / 1e3, rtol=1e-12)
    assert ts["total_hydraulic_power_kW"].max() == pytest.approx(
        res.kpis["peak_hydraulic_power_kW"], rel=1e-12)
    # the torque column is the motor's η q_m p at the same sample
    q_m = h.displacement / (2 * math.pi)
    assert np.allclose(ts[f"torque_{name}_Nm"], h.efficiency * q_m * p, rtol=1e-9, atol=1e-6)
    # the valve flow never exceeds the motor's share of the pump
    assert np.max(np.abs(q)) <= h.pump_flow / len(head.rollers) * (1 + 1e-12)
    # other drives carry no hydraulic KPI and zero hydraulic books
    other = simulate(head, two_branch_trunk, feed_speed=4.0, fidelity="reduced",
                     drive="torque_limited")
    assert not set(HYDRAULIC_KPI_NAMES) & set(other.kpis)
    assert other.energy["hydraulic_input_J"] == 0.0


def test_reduced_hydraulic_interpreted_route_is_identical(head, two_branch_trunk,
                                                          hydraulic_runs):
    res = simulate(head, two_branch_trunk, feed_speed=4.0, fidelity="reduced",
                   drive="hydraulic", settings=Settings(compiled_reduced=False))
    assert res.kpis == hydraulic_runs[1e-3].kpis
    assert res.energy == hydraulic_runs[1e-3].energy


def test_hydraulic_drive_needs_its_data(head, two_branch_trunk):
    bare = dataclasses.replace(head, drive=dataclasses.replace(head.drive, hydraulic=None))
    with pytest.raises(ValueError, match="drive.hydraulic"):
        simulate(bare, two_branch_trunk, feed_speed=4.0, fidelity="reduced",
                 drive="hydraulic")


def test_reduced_hydraulic_stall_blows_the_relief(head):
    """A branch too strong for the relief's torque stalls the trunk: the pressure sits at
    the relief setting while the stall clock runs, and the pump's flow goes over the
    relief valves (their loss is most of the input during the stall)."""
    from headopt.sim import BranchSpec, TrunkProfile

    trunk = TrunkProfile.straight_cylinder(5.0, 0.3, branches=[BranchSpec(2.0, 1.0, 0.16,
                                                                          np.pi / 2)])
    res = simulate(head, trunk, feed_speed=4.0, fidelity="reduced", drive="hydraulic")
    assert res.ok and res.meta["stalled"] and res.kpis["stalls"] == 1
    stall = res.events[res.events["kind"] == "stall"].iloc[0]
    ts = res.timeseries
    during = ts[(ts["time_s"] > stall["start_s"] + 0.1) & (ts["time_s"] <= stall["end_s"])]
    name = head.rollers[0].name
    p_relief = head.drive.hydraulic.relief_pressure
    assert len(during) > 10
    assert np.allclose(during[f"pressure_{name}_Pa"], p_relief, rtol=1e-9)
    assert np.all(np.abs(during["trunk_speed_m_s"]) < 0.05)
    e = res.energy
    assert e["relief_losses_J"] > 0.3 * e["hydraulic_input_J"]
    assert abs(e["hydraulic_residual_J"]) < 5e-3 * e["hydraulic_input_J"]
