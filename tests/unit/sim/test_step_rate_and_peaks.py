"""What feeds back into a run happens at every step, and the peaks are the cutting's.

* The output rate changes no result: knife arming, the outline window, the slip count,
  the stall monitor and the operator policy run after every step, so a run sampled at
  100 Hz and at 1 kHz has the same KPIs and books, both models, every drive.
* ``peak_roller_torque_Nm`` / ``peak_power_kW`` are the per-step peaks of the branch
  contacts (a knife in a branch and the feed's response after it) once the start-up from
  rest is over; the start-up's are ``startup_peak_*``. A constant cutting force F met
  at a steady feed gives, by hand, a torque F·R/n per roller and a power F·V.
"""

import math

import numpy as np
import pytest

from headopt.sim import BranchSpec, Settings, StallPolicy, TrunkProfile, simulate
from headopt.sim.core import cutting
from headopt.sim.core.control import STARTUP_SPEED_FRACTION
from headopt.sim.names import HYDRAULIC_KPI_NAMES, KPI_NAMES, STUB_KPI_NAMES
from headopt.trees import paper_standard_trunk

# the same run twice but for its samples: equal to rounding (they are the same IEEE
# operations in the same order, so in practice bit for bit)
RTOL = 1e-9
# except the time lost to re-attacks, read from the output samples (the regain of the
# stall's position, linear between samples): within one period of the coarser output
SAMPLED = {"reattack_time_s": 1.0 / 100.0}


def _two_rates(fidelity, drive, policy=None, head="kesla25rh_like"):
    trunk = TrunkProfile.synthetic_crooked(6.0, 12, 5)
    # dt = 0.5 ms: 1 kHz output is every 2nd step, 100 Hz every 20th
    return [simulate(head, trunk, feed_speed=4.0, fidelity=fidelity, drive=drive,
                     stall_policy=policy, settings=Settings(dt=5e-4, sample_rate=rate))
            for rate in (100.0, 1000.0)]


def _same(a: dict, b: dict, atol: float = 0.0):
    assert set(a) == set(b)
    for k in a:
        assert a[k] == pytest.approx(b[k], rel=RTOL, abs=SAMPLED.get(k, atol)), k


@pytest.mark.parametrize("fidelity", ["planar", "reduced"])
@pytest.mark.parametrize("drive", ["ideal", "torque_limited", "hydraulic"])
def test_kpis_do_not_depend_on_the_output_rate(fidelity, drive):
    coarse, fine = _two_rates(fidelity, drive)
    assert coarse.ok and fine.ok
    names = set(KPI_NAMES) | (set(HYDRAULIC_KPI_NAMES) if drive == "hydraulic" else set())
    names |= set(STUB_KPI_NAMES)  # the knives lift off the stem in both models
    assert set(coarse.kpis) == names
    _same(coarse.kpis, fine.kpis)
    _same(coarse.energy, fine.energy, atol=1e-9)  # (a residual may be 0 to rounding)
    assert len(fine.timeseries) > 5 * len(coarse.timeseries)
    # the runs end at the same step, whatever their last sample
    assert coarse.meta["end_reason"] == fine.meta["end_reason"]


@pytest.mark.parametrize("fidelity", ["planar", "reduced"])
def test_stall_monitor_and_operator_policy_do_not_depend_on_the_output_rate(fidelity):
    # the hydraulic drive stalls on this trunk: the operator backs off and attacks again
    policy = StallPolicy(back_distance=0.2, max_attempts=2)
    coarse, fine = _two_rates(fidelity, "hydraulic", policy)
    assert coarse.kpis["stalls"] >= 1 and coarse.meta["attempts"] >= 1
    _same(coarse.kpis, fine.kpis)
    assert coarse.meta["attempts"] == fine.meta["attempts"]
    ev_c, ev_f = coarse.events, fine.events
    for kind in ("stall", "backoff"):
        np.testing.assert_allclose(ev_c[ev_c.kind == kind]["start_s"].to_numpy(),
                                   ev_f[ev_f.kind == kind]["start_s"].to_numpy(), rtol=RTOL)


def test_subframe_dampers_do_not_depend_on_the_output_rate():
    # the articulated head's subframes have dampers: their loss is booked every step
    coarse, fine = _two_rates("planar", "torque_limited", head="articulated")
    assert coarse.energy["damper_losses_J"] > 0.0
    _same(coarse.kpis, fine.kpis)
    _same(coarse.energy, fine.energy, atol=1e-9)


@pytest.fixture(scope="module")
def paper_ideal():
    # one sample per step (dt = 1 ms): the torque columns are the per-step torques
    return {rate: simulate("kesla25rh_like", paper_standard_trunk(), feed_speed=4.0,
                           drive="ideal", settings=Settings(sample_rate=rate, dt=1e-3))
            for rate in (100.0, 1000.0)}


def _startup_end(ts, settings: Settings, feed_speed: float) -> float:
    """The sample time at which the start-up ends (the ramp over, the feed speed reached)."""
    t = ts["time_s"].to_numpy()
    over = (t - settings.dt >= settings.ramp_time - 1e-12) & (
        ts["trunk_speed_m_s"].to_numpy() >= STARTUP_SPEED_FRACTION * feed_speed)
    return float(t[np.argmax(over)])


def _roller_torque(ts) -> np.ndarray:
    cols = [c for c in ts.columns if c.startswith("torque_")]
    return np.max(np.abs(ts[cols].to_numpy()), axis=1)


def test_reported_peaks_are_the_branch_contacts_not_the_start_up(paper_ideal):
    res = paper_ideal[1000.0]
    k, ts, settings = res.kpis, res.timeseries, Settings(dt=1e-3)
    t, tau = ts["time_s"].to_numpy(), _roller_torque(ts)
    t_up = _startup_end(ts, settings, 4.0)
    assert settings.ramp_time <= t_up < settings.ramp_time + 0.1
    # the reported peak torque is one of the steps' torques, after the start-up
    at = np.flatnonzero(np.isclose(tau, k["peak_roller_torque_Nm"], rtol=1e-12, atol=0))
    assert at.size and np.all(t[at] >= t_up)
    # the start-up's peak is the largest torque before it, and the larger of the two
    # here (the trunk and rollers accelerated from rest; on paper_standard 2.6 kN·m
    # against about 1.5 kN·m in the cuts)
    assert k["startup_peak_roller_torque_Nm"] == pytest.approx(tau[t < t_up].max(), rel=1e-12)
    assert k["startup_peak_roller_torque_Nm"] > 1.5 * k["peak_roller_torque_Nm"]
    assert k["startup_peak_power_kW"] > 1.5 * k["peak_power_kW"] > 0.0
    # at speed, a contact's peak is near the 28 kN branches at 4 m/s: F·V = 112 kW is the
    # cut's power at its peak force, which the trunk's momentum mostly pays
    assert 0.2 * 112.0 < k["peak_power_kW"] < 112.0


def test_per_step_peaks_bound_the_output_samples(paper_ideal):
    # every 100 Hz sample inside a branch's cut after the start-up lies at or below the
    # per-step peak (the sampled torque is that step's), and both rates report one peak
    coarse, fine = paper_ideal[100.0], paper_ideal[1000.0]
    _same(coarse.kpis, fine.kpis)
    ts, ev = coarse.timeseries, coarse.events
    t, tau = ts["time_s"].to_numpy(), _roller_torque(ts)
    t_up = _startup_end(fine.timeseries, Settings(dt=1e-3), 4.0)
    cut = np.zeros(len(t), dtype=bool)
    for start, end in ev[ev.kind == "branch"][["start_s", "end_s"]].to_numpy():
        cut |= (t > start) & (t <= end + 1e-3) & (t >= t_up)
    assert cut.any()
    assert tau[cut].max() <= coarse.kpis["peak_roller_torque_Nm"] * (1 + 1e-12)
    assert tau[t < t_up].max() <= coarse.kpis["startup_peak_roller_torque_Nm"] * (1 + 1e-12)


_F = 20e3  # the constant cutting force [N]
_RISE = 0.06  # over which it rises smoothly from 0, of a 150 mm section [m]


def _constant_force_tables(diameters, angles, knife, coefficients):
    """Tables of F(p) = F · smoothstep(p / rise), then F: a constant force, met softly."""
    out = []
    for d, a in zip(diameters, angles, strict=True):
        tab = cutting.CuttingTable.build(d, a, knife, coefficients)
        theta = np.linspace(0.0, np.pi, len(tab.values))
        p = 0.5 * tab.axis_parallel * (1.0 - np.cos(theta))
        u = np.clip(p / _RISE, 0.0, 1.0)
        tab.values = [float(v) for v in _F * u * u * (3.0 - 2.0 * u)]
        tab.peak = _F
        out.append(tab)
    return out


@pytest.mark.parametrize("fidelity", ["reduced", "planar"])
def test_a_constant_cutting_force_gives_its_torque_and_power_by_hand(
        fidelity, check_head, monkeypatch):
    monkeypatch.setattr(cutting.CuttingTable, "build_many",
                        classmethod(lambda cls, *a: _constant_force_tables(*a)))
    # one branch of a diameter no other test uses (the tables are cached by size) at a
    # sharp angle: Φ// = 150 mm, 0.3 s in the knife at 0.5 m/s, long against the grip's
    # response; frictionless knives and a firm clamp (the paper's check case)
    diameter = 0.15 * math.sin(0.2113)
    trunk = TrunkProfile.straight_cylinder(4.0, 0.3, branches=[
        BranchSpec(1.6, 1.0, diameter, 0.2113)])
    V = 0.5
    # the planar model at 0.5 ms: at 1 ms its edge chatters in and out of the kerf of this
    # 12° branch every ~7 steps and the peak power is what the chatter leaves (10.03 kW
    # with the cutting law read half a step's travel ahead, 9.62 kW since it is read one
    # step's travel ahead; 10.01 kW with either at 0.5 ms)
    dt = 5e-4 if fidelity == "planar" else 1e-3
    res = simulate(check_head, trunk, feed_speed=V, drive="ideal", fidelity=fidelity, dt=dt)
    assert res.ok
    # the planar knife, lifted a few mm by the cut's moment, meets the branch's section
    # that far up its axis (p less lift·cot 12°) and is still in it when the feed ends
    # (p = 133.4 of 150 mm at 0.5 / 0.25 / 0.125 ms; with the rollers' contacts read
    # before the step's motion it cut through at 1 and 0.5 ms only)
    kinds = ("branch",) if fidelity == "reduced" else ("branch", "branch_uncut")
    ev = res.events[res.events.kind.isin(kinds)]
    assert ev["peak_force_N"].iloc[0] == pytest.approx(_F, rel=1e-6)
    # all the rollers' power goes into the cut: F·V (the trunk keeps its speed)
    assert res.kpis["peak_power_kW"] == pytest.approx(_F * V / 1e3, rel=0.03)
    if fidelity == "reduced":  # identical rollers share the force: F·R/n each
        n = len(check_head.rollers)
        R = res.meta["roller_radius_m"]
        assert res.kpis["peak_roller_torque_Nm"] == pytest.approx(_F * R / n, rel=0.01)
    else:  # the planar rollers share it unequally (their stick springs' travel)
        R = res.meta["roller_radius_m"]
        assert _F * R / 2 * 0.9 < res.kpis["peak_roller_torque_Nm"] < _F * R
