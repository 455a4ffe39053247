"""The planar model's compliant roller contact (the grip law, headopt.sim.core.grip)."""

import math

import numpy as np
import pytest

from headopt.laws import feeding
from headopt.sim import Settings, TrunkProfile, simulate
from headopt.sim.core import grip as G
from headopt.sim.core.scene import build_scene
from headopt.sim.planar import run as planar
from headopt.sim.planar.space import build_space
from headopt.trees import generate_tree, paper_standard_trunk


@pytest.fixture
def grip():
    """The grip law is the default contact (issue #16); the fixture names the tests' intent."""
    assert Settings().roller_contact == "grip"


@pytest.mark.parametrize("d", [0.12, 0.30, 0.52])
@pytest.mark.parametrize("frac", [0.1, 0.37, 0.8, 1.0])
def test_table_is_the_gripping_law(head, d, frac):
    """The table's ΣA_t(h, d) is the law's scalar ΣA_t at the depth (0.5 %; on nodes of d)."""
    roller = head.roller_geometry()
    tab = G.grip_table(roller, Settings().drum_stiffness_factor)
    h = frac * float(roller.spike_height)
    i = int(np.argmin(np.abs(tab.diameters - d)))
    assert tab.diameters[i] == pytest.approx(d, abs=1e-12)
    hg = np.arange(tab.area.shape[1]) * tab.h_step
    got = np.interp(h, hg, tab.area[i])
    want = feeding.roller_contact_areas(h, d, roller)[0]
    assert got == pytest.approx(want, rel=5e-3, abs=2e-7)
    # the stored energy is the integral of the curve (trapezoid on the table's nodes)
    assert tab.volume[i, -1] == pytest.approx(np.trapezoid(tab.area[i], hg), rel=1e-12)


DEFAULT = Settings()


def test_explicit_step_is_stable_at_one_millisecond(head, two_branch_trunk):
    """ω·dt of the stiffest normal (drum) and tangential branches below 1 at dt = 1 ms."""
    scene = build_scene(head, two_branch_trunk, feed_speed=4.0, drive="ideal",
                        params={"stress_perpendicular": 22.14e6, "stress_parallel": 24.14e6,
                                "cutting_coefficient_x": 7.76e6,
                                "cutting_coefficient_z": 182.09e6,
                                "cutting_coefficient_edge": 85.27e3},
                        end_margin=0.3)
    arm = head.rollers[0]
    m_roller = 2.0 * head.drive.roller_inertia / scene.roller_radius ** 2
    law = G.grip_law(scene.roller,
                     tip_mass=G.effective_tip_mass(arm.mass, arm.inertia, arm.pivot, arm.tip,
                                                   m_roller),
                     trunk_mass=two_branch_trunk.mass, roller_inertia=head.drive.roller_inertia,
                     contact_radius=scene.roller_radius,
                     nominal_clamp=scene.nominal_roller_clamp, nominal_c_adh=1.0,
                     normal_damping_ratio=DEFAULT.normal_damping_ratio,
                     tangential_damping_ratio=DEFAULT.tangential_damping_ratio,
                     stick_displacement=DEFAULT.stick_displacement)
    factor = DEFAULT.drum_stiffness_factor
    st = G.stability(G.grip_table(scene.roller, factor), law, scene.stress_perpendicular,
                     1e-3, factor)
    assert st["normal_spikes"] <= st["normal_drum"] < 1.0
    assert st["tangential"] < 1.0
    # the spikes' stiffness is σ⊥ times the curve's greatest slope
    assert st["k_drum_N_m"] == pytest.approx(factor * st["k_spikes_N_m"])


def test_grip_rollers_have_no_chipmunk_shape(head, two_branch_trunk):
    scene = build_scene(head, two_branch_trunk, feed_speed=4.0, drive="ideal",
                        params={"stress_perpendicular": 22.14e6, "stress_parallel": 24.14e6,
                                "cutting_coefficient_x": 7.76e6,
                                "cutting_coefficient_z": 182.09e6,
                                "cutting_coefficient_edge": 85.27e3},
                        end_margin=0.3)
    rigid = build_space(scene, Settings())
    soft = build_space(scene, Settings(), grip=True)
    n_rollers = sum(1 for a in rigid["arms"] if a.kind == "roller")
    assert n_rollers == 2 and len(rigid["arms"]) == 6
    # neither rollers nor knife edges collide in Chipmunk: the loop applies their contacts
    assert all(a.shape is None for a in soft["arms"])
    assert len(rigid["space"].shapes) - len(soft["space"].shapes) == len(rigid["arms"])


def test_edge_stiffness_is_crushing_under_the_wedge(head):
    """k = σ⊥·b·(cot α + cot(α + β)): plain knife, 200 mm, α = 10°, β = 30°, 22.14 MPa."""
    knife = head.knife_geometry("plain_knife")
    want = 22.14e6 * 0.2 * (1 / math.tan(math.radians(10)) + 1 / math.tan(math.radians(40)))
    assert G.edge_stiffness(knife, 22.14e6) == pytest.approx(want, rel=1e-12)
    assert want == pytest.approx(3.03e7, rel=0.01)


def test_unknown_contact_names_the_choices(head, two_branch_trunk):
    with pytest.raises(KeyError, match="grip"):
        Settings(roller_contact="soft")
    scene = build_scene(head, two_branch_trunk, feed_speed=4.0, drive="ideal",
                        params={"stress_perpendicular": 22.14e6, "stress_parallel": 24.14e6,
                                "cutting_coefficient_x": 7.76e6,
                                "cutting_coefficient_z": 182.09e6,
                                "cutting_coefficient_edge": 85.27e3},
                        end_margin=0.3)
    with pytest.raises(KeyError, match="rigid"):
        planar.run_planar(scene, Settings(), None, {}, roller_contact="soft")


@pytest.mark.parametrize("drive", ["torque_limited", "ideal"])
def test_energy_books_close_with_the_grip_terms(head, two_branch_trunk, grip, drive):
    """The books close (1 % of the motor work) with the grip law's losses in them.

    Each contact's loss is measured as the force pairs' work on the two bodies less the
    change of the contact's stored energy; its parts are that work and stored energy split
    along the contact's normal and tangent, so they add up to it to round-off (1e-9). On
    this round stem the knife edges' normal part is the crushing contact's damping less
    the explicit step's own error on the normal work: -5.8 J at 1 ms, +6.8 and +8.3 J at
    0.5 and 0.25 ms, of a 7.4 kJ loss; it is held within 0.5 % of the knives' loss.
    """
    res = simulate(head, two_branch_trunk, feed_speed=4.0, drive=drive, dt=1e-3)
    assert res.ok, res.failure_reason
    e = res.energy
    assert e["residual_J"] == pytest.approx(0.0, abs=0.01 * e["motor_J"])
    parts = e["roller_damping_losses_J"] + e["roller_traction_losses_J"]
    assert e["roller_damping_losses_J"] > 0 and e["roller_traction_losses_J"] > 0
    assert parts == pytest.approx(e["roller_contact_losses_J"], rel=1e-9)
    knife_parts = e["knife_damping_losses_J"] + e["knife_friction_losses_J"]
    assert e["knife_friction_losses_J"] > 0
    assert abs(e["knife_damping_losses_J"]) < 0.005 * e["knife_contact_losses_J"]
    assert knife_parts == pytest.approx(e["knife_contact_losses_J"], rel=1e-9)
    # the clamp is the law's: at the sampled clamps the rollers' traction stays within
    # c_adh × clamp (1 N of round-off)
    ts = res.timeseries
    for side in ("left", "right"):
        tr = ts[f"traction_roller_{side}_N"].to_numpy()
        lim = ts[f"c_adh_roller_{side}"].to_numpy() * ts[f"clamp_roller_{side}_N"].to_numpy()
        assert np.all(tr <= lim + 1.0)


_CONVERGING = [(c, d) for c in ("benchmark", "paper_standard")
               for d in ("ideal", "torque_limited", "hydraulic")
               if (c, d) != ("paper_standard", "hydraulic")]
# one supply: the start-up's peak power (t = 0.34 s, the ramp at the cut-off's torque)
# moved 88.5 -> 83.0 -> 78.1 -> 75.2 kW from 1 to 0.125 ms (mean power 21.2-21.4 kW); the
# branch contacts' peaks 1,435 -> 1,187 N·m and 61.7 -> 52.0 kW from 1 to 0.25 ms; from
# 0.25 ms the peak is the first step of a window, the torque carried in from before it
# (docs/simulator.md, Drives: a second-order stop update does not converge it); with the
# knife edges' carried load and the windows' drive lag 1,298 -> 1,199 N·m, 59.5 -> 55.5 kW;
# since the arms' stops are read at the rotation the step's motion reaches 1,174 -> 848 N·m,
# 54.6 -> 39.6 kW (38 %): at 0.25 ms only, the start-up ends at 0.440 s (the speed's
# maximum after the 0.345 s impact 3.968 m/s, 3.954 at 0.0625 ms, the start-up's end at
# 3.96) and a window's tail counts; without it 1,043 N·m at branch 12's window, where the
# upper left knife's strike on its opening stop comes 19 ms later (test_convergence's note)
_CONVERGING += [pytest.param("paper_standard", "hydraulic", marks=pytest.mark.xfail(
    strict=True, reason="the parallel circuit's peaks move 38 % "
                        "(test_convergence: two thresholds at 0.25 ms)"))]
_CONVERGING += [("oak_seed7", "torque_limited")]
# the v1 oak's hydraulic peaks scattered with the step (1,252 -> 1,129 N·m from 0.25 to
# 0.0625 ms, 1,184 at 0.03125 ms: the drive's recovery after a knife rides off a branch)
# until the arms' stops were read at the rotation the step's motion reaches: 1,153 ->
# 1,134 N·m (docs/simulator.md, Convergence on populations)
_CONVERGING += [("oak_seed7", "hydraulic")]


@pytest.mark.slow
@pytest.mark.parametrize("case,drive", _CONVERGING)
def test_kpis_converge_in_dt_with_the_grip_law(head, grip, case, drive):
    """The KPIs move < 5 % from the planar default step, 0.25 ms, to a quarter of it with
    the grip law (4 m/s). (From 1 ms they no longer converge on the benchmark trunk with
    the hydraulic drive, peak power 12.9 %, nor on the v1 oak with the torque-limited one,
    8.8 %, since a knife lifted off the stem cuts a branch where its edge is.)

    Compliant rollers and knife edges. With rigid roller contacts the ideal drive's peak
    torque on the benchmark trunk went 8.3 -> 20.8 kN·m; with the grip law 5,493 ->
    5,459 N·m. Not here: the v1 oak under the ideal drive (it moved 5.5 % in peak power,
    then 11 % in peak torque; since the arms' stops are compliant 4.8 %, asserted in
    ``test_convergence``).
    """
    if case == "benchmark":
        trunk = TrunkProfile.synthetic_crooked(15, 40, 5)
    elif case == "paper_standard":
        trunk = paper_standard_trunk()
    else:
        trunk = generate_tree("oak", seed=7, levels=2)
    k = [simulate(head, trunk, feed_speed=4.0, drive=drive,
                  settings=Settings(dt=dt)).kpis for dt in (2.5e-4, 6.25e-5)]
    for name in ("peak_roller_torque_Nm", "peak_power_kW", "mean_power_kW",
                 "energy_per_metre_kJ_m"):
        assert math.isfinite(k[0][name])
        assert k[1][name] == pytest.approx(k[0][name], rel=0.05), name


@pytest.mark.parametrize("contact", ["rigid", "grip"])
def test_hydraulic_drive_books_close_in_the_planar_model(head, two_branch_trunk,
                                                         contact):
    """The planar model's hydraulic drive (sim.core.hydraulics' step, torques applied by the loop).

    Mechanical books close (1 % of the motor work); the hydraulic books close to their
    O(dt) coupling residual (0.5 % of the input); the torque never exceeds the relief's
    η q_m p_relief; the pressure columns stay within the relief pressure.
    """
    res = simulate(head, two_branch_trunk, feed_speed=4.0, drive="hydraulic",
                   settings=Settings(roller_contact=contact, dt=1e-3))
    assert res.ok, res.failure_reason
    e = res.energy
    assert e["motor_J"] > 0 and e["hydraulic_input_J"] > e["motor_J"]
    assert e["residual_J"] == pytest.approx(0.0, abs=0.01 * e["motor_J"])
    assert e["hydraulic_residual_J"] == pytest.approx(0.0, abs=5e-3 * e["hydraulic_input_J"])
    # motoring the loss is (1/η - 1) x the shaft work, pumping (1 - η) x it: never less
    # than (1/η - 1) x the net shaft work (1 %: the books' start- and mid-step speeds)
    assert e["motor_losses_J"] >= 0.99 * (1.0 / head.drive.hydraulic.efficiency - 1.0) \
        * e["motor_J"]
    parts = ("relief_losses_J", "leakage_losses_J", "oil_energy_J", "motor_losses_J",
             "margin_losses_J", "throttle_losses_J")
    assert all(e[k] >= 0.0 for k in parts)
    limit = head.drive.hydraulic.max_torque
    assert res.kpis["peak_roller_torque_Nm"] <= limit * (1 + 1e-9)
    ts = res.timeseries
    p_relief = head.drive.hydraulic.relief_pressure
    for side in ("left", "right"):
        assert np.all(np.abs(ts[f"pressure_roller_{side}_Pa"]) <= p_relief * (1 + 1e-12))
    # one supply: both motors in parallel see the one pressure difference at every sample
    assert np.array_equal(ts["pressure_roller_left_Pa"], ts["pressure_roller_right_Pa"])
    assert res.kpis["peak_pressure_MPa"] * 1e6 <= p_relief * (1 + 1e-12)
