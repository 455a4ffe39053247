"""The explorer's design values, the head they make, its views and its study file.

Checked against independent routes: the shipped head itself (an untouched design is the
reference), the study route (a saved study builds the same head), the simulator's own
scene (nominal clamp), a fine grid of F(p) (its peak), the simulator's own runs and the
Wilson interval (the shares), and a brute-force dominance check (the Pareto view).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.explore import design as ds
from headopt.explore import model as md
from headopt.head.design import DESIGN_VALUES, design_value_of
from headopt.head.model import load_head
from headopt.study import validate_text
from headopt.study.kinds.simulation import _head_of
from headopt.uq.intervals import wilson

HEAD = "kesla25rh_like"


def test_an_untouched_design_is_the_shipped_head():
    for name in ("kesla25rh_like", "articulated"):
        base = ds.base_values(name)
        assert set(base) == set(ds.CONTROL) <= set(DESIGN_VALUES)
        assert ds.designed_head(name, base) == load_head(name)
        assert ds.study_head_block(name, base) == {"set": name}


def _control_values(draw_index):
    """Control values on each slider's grid, as the app's widgets hold them [SI]."""
    values = {}
    for c in ds.CONTROLS:
        k = int(round((c.high - c.low) / c.step))
        values[c.name] = c.si(c.low + draw_index(c.name, k) * c.step)
    return values


@settings(max_examples=25, deadline=None)
@given(data=st.data(), head_name=st.sampled_from(("kesla25rh_like", "articulated")),
       share=st.floats(0.0, 1.0), sizing=st.sampled_from(ds.SIZINGS))
def test_the_saved_study_builds_the_head_the_app_builds(data, head_name, share, sizing):
    base = ds.base_values(head_name)
    drawn = _control_values(lambda name, k: data.draw(st.integers(0, k), label=name))
    # a random subset of the controls moved, the others at the head's own values
    moved = {n: v for n, v in drawn.items()
             if data.draw(st.floats(0, 1), label=f"move {n}") < share}
    values = {**base, **moved}
    app_head = ds.designed_head(head_name, values, sizing)
    text = ds.study_document(head_name=head_name, values=values, species="oak", count=3,
                             seed=5, feed_speed=4.5, drive="hydraulic", sizing=sizing)
    study = validate_text(text).study  # raises on any problem
    case = study.simulation.cases["design"]
    assert not case.head.overrides
    study_head = _head_of(study, case)
    assert study_head == app_head  # exact dataclass equality
    assert _head_of(study, study.simulation.cases["reference"]) == load_head(head_name)
    # every value the controls show is the head's (a plain knife's shown rib pitch and
    # width excepted while it stays plain)
    # width excepted while it stays plain); of the motors' torque and displacement, the
    # one the sizing sets, the other shown as the relation gives it
    plain = base["rib_height"] == 0.0 and values["rib_height"] == 0.0
    motor = ds.motor_sizing(head_name, values, sizing)
    follower = "motor_displacement" if sizing == "torque" else "motor_max_torque"
    shown = dict(values, **{follower: motor.displacement if sizing == "torque"
                            else motor.torque})
    for name, value in shown.items():
        if plain and name in ("rib_pitch", "rib_width"):
            continue
        assert design_value_of(study_head, name) == pytest.approx(value, rel=1e-9), name
    # once a motor value is set both drives see one motor: T = eta D p_max / 2 pi, the
    # circuit's own relation (the shipped head states its torque limit apart)
    hyd = study_head.drive.hydraulic
    p_max = min(hyd.cutoff_pressure, hyd.relief_pressure)
    motors = {"motor_max_torque", "motor_displacement", "relief_pressure", "cutoff_pressure",
              "pump_flow"}
    if motors & set(ds.design_of_controls(head_name, values, sizing)):
        assert study_head.drive.max_torque_per_roller == pytest.approx(
            hyd.efficiency * hyd.displacement * p_max / (2 * math.pi), rel=1e-9)


def test_the_design_block_carries_every_changed_value_in_the_vocabulary():
    base = ds.base_values(HEAD)
    values = dict(base, roller_diameter=0.42, rows=30, spikes_per_row=6, spike_height=0.016,
                  clamp_pressure=21.5e6, sharpness_angle=math.radians(25),
                  blade_thickness=0.006, rib_height=0.002, relief_pressure=30e6)
    block = ds.study_head_block(HEAD, values)
    assert block == {"set": HEAD, "design": {
        "roller_diameter": "420 mm", "rows": 30, "spikes_per_row": 6, "spike_height": "16 mm",
        "sharpness_angle": "25 deg", "blade_thickness": "6 mm", "rib_pitch": "20 mm",
        "rib_width": "6 mm", "rib_height": "2 mm", "clamp_pressure": "21.5 MPa",
        "motor_max_torque": "2500 N*m", "relief_pressure": "30 MPa"}}
    head = ds.designed_head(HEAD, values)
    r, k = head.roller_geometry(), head.knife_geometry("plain_knife")
    # the design problem's (n_b - 1)/n_b pattern
    assert (r.diameter, r.rows, r.spikes_per_row_odd, r.spikes_per_row_even) == (
        0.42, 30, 5, 6)
    assert k.clearance_angle + k.sharpness_angle + k.rake_angle == pytest.approx(math.pi / 2,
                                                                               abs=1e-12)
    assert (k.thickness, k.rib_thickness) == (0.006, pytest.approx(0.008, abs=1e-15))
    assert all(a.cylinder.pressure == 21.5e6 for a in head.rollers)
    # the motors keep the torque shown at the new relief pressure: T = V dp eta / 2 pi
    hyd = head.drive.hydraulic
    assert head.drive.max_torque_per_roller == 2500.0
    assert hyd.max_torque == pytest.approx(2500.0, rel=1e-12)
    assert hyd.relief_pressure == 30e6
    # back to a plain knife: no ribs carried, the shipped knife
    assert "rib_pitch" not in ds.design_of_controls(HEAD, dict(values, rib_height=0.0))
    plain = ds.designed_head(HEAD, dict(values, rib_height=0.0)).knife_geometry("plain_knife")
    assert (plain.rib_pitch, plain.rib_width, plain.rib_thickness) == (0.0, 0.0, 0.0)


def test_the_motors_sized_by_displacement_let_the_torque_follow_and_say_so():
    base = ds.base_values(HEAD)
    # 600 cm^3 at the relief's 30 MPa (the cut-off is 35): T = 0.9 * 600e-6 * 30e6 / 2 pi
    values = dict(base, motor_displacement=600e-6, relief_pressure=30e6)
    torque = 0.9 * 600e-6 * 30e6 / (2 * math.pi)
    changed = ds.design_of_controls(HEAD, values, "displacement")
    assert changed == {"motor_displacement": 600e-6, "relief_pressure": 30e6}
    head = ds.designed_head(HEAD, values, "displacement")
    assert head.drive.max_torque_per_roller == pytest.approx(torque, rel=1e-12)
    motor = ds.motor_sizing(HEAD, values, "displacement")
    assert motor.torque == pytest.approx(torque, rel=1e-12)
    assert f"= {torque:.0f} N·m" in motor.relation and "the relief pressure" in motor.relation
    # sized by torque the same controls keep the torque shown, the displacement follows,
    # and the displacement slider's value is not carried (it is the follower)
    changed = ds.design_of_controls(HEAD, values, "torque")
    assert changed == {"relief_pressure": 30e6, "motor_max_torque": 2500.0}
    motor = ds.motor_sizing(HEAD, values, "torque")
    assert motor.displacement == pytest.approx(2500.0 * 2 * math.pi / (0.9 * 30e6), rel=1e-9)
    assert "the displacement follows" in motor.relation
    with pytest.raises(KeyError, match="displacement"):
        ds.design_of_controls(HEAD, values, "displacment")


def test_unknown_design_values_name_the_closest():
    with pytest.raises(KeyError, match="clamp_pressure"):
        ds.design_of_controls(HEAD, {"clamp_presure": 1.0})


def test_the_nominal_clamp_is_the_simulators_and_scales_with_the_pressure():
    from headopt.sim.api import as_trunk
    from headopt.sim.core.scene import build_scene

    pop = md.population("oak", 2, 11)
    base = ds.base_values(HEAD)
    branch = {"branch_diameter": 0.04, "branch_angle": math.radians(45)}
    ref = md.laws_view(load_head(HEAD), drive="torque_limited", **branch)
    scene = build_scene(load_head(HEAD), as_trunk(pop.trees[0]), feed_speed=4.0,
                        drive="torque_limited", params=md._material(), end_margin=0.3)
    assert ref.clamp_force == pytest.approx(scene.nominal_roller_clamp, rel=1e-12)
    up = md.laws_view(ds.designed_head(HEAD, dict(base, clamp_pressure=24e6)),
                      drive="torque_limited", **branch)
    # the static clamp is linear in the cylinder pressure (16 -> 24 MPa)
    assert up.clamp_force == pytest.approx(1.5 * ref.clamp_force, rel=1e-12)
    assert up.c_adh_ref != ref.c_adh_ref
    # feed capacity: n rollers x min(traction, torque / drive radius)
    assert ref.capacity == pytest.approx(
        ref.rollers * min(ref.max_feed_force, ref.torque_limit / ref.drive_radius), rel=1e-12)
    assert md.laws_view(load_head(HEAD), drive="ideal", **branch).capacity == pytest.approx(
        ref.grip_capacity, rel=1e-12)


def test_the_design_branch_peak_is_the_maximum_of_its_curve():
    view = md.laws_view(load_head(HEAD), drive="torque_limited", branch_diameter=0.05,
                        branch_angle=math.radians(40))
    assert view.peak_force >= view.force.max()
    # a 121-point curve of a smooth unimodal F(p): within 1 % below the exact peak
    assert view.force.max() == pytest.approx(view.peak_force, rel=1e-2)
    assert view.penetration[-1] == pytest.approx(0.05 / math.sin(math.radians(40)), rel=1e-12)


def test_shares_are_the_librarys_outcome_kpis_and_their_wilson_records():
    pop = md.population("oak", 4, 20261213)
    head = load_head(HEAD)
    run = md.run_population(head, pop, feed_speed=4.0, drive="torque_limited")
    from headopt.sim import simulate

    # the runs are the simulator's with the head's own re-attack policy
    alone = simulate(head, pop.trunks[1], feed_speed=4.0, drive="torque_limited",
                     fidelity="reduced", params=md.MATERIAL, dt=1e-3)
    assert run.results[1].kpis == alone.kpis
    assert run.results[1].meta["stall_policy"]["max_attempts"] == \
        head.processing.reattack_attempts
    first, cannot = run.per_stem("first_attack"), run.per_stem("cannot_process")
    assert set(np.unique(first)) <= {0.0, 1.0} and set(np.unique(cannot)) <= {0.0, 1.0}
    assert run.n == len(first) == 4 - len(run.failed)
    for outcome, flags in (("first_attack", first), ("cannot_process", cannot)):
        k = int(flags.sum())
        assert run.share(outcome) == k / run.n
        lo, hi = run.interval(outcome)
        assert (lo, hi) == pytest.approx(
            (0.0 if k == 0 else wilson(k, run.n)[0], 1.0 if k == run.n else
             wilson(k, run.n)[1]), abs=1e-12)
        assert lo <= run.share(outcome) <= hi
    assert run.energy_per_metre == pytest.approx(
        np.mean([r.kpis["energy_per_metre_kJ_m"] for r in run.results if r.ok]), rel=1e-12)
    # the population is grown once
    assert md.population("oak", 4, 20261213) is pop
    # fed on two processes, each stem's numbers are the same
    two = md.run_population(head, pop, feed_speed=4.0, drive="torque_limited", workers=2)
    assert [r.kpis for r in two.results] == [r.kpis for r in run.results]
    assert two.kpis.equals(run.kpis)


@given(st.lists(st.tuples(st.floats(0, 1), st.floats(0, 10)), min_size=1, max_size=12))
def test_non_dominated_points_are_those_no_other_beats(points):
    front = md.non_dominated(points)
    for i, p in enumerate(points):
        beaten = any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in points)
        assert front[i] == (not beaten)
    # the front is never empty, and the best of either coordinate is on it
    assert front.any()
    assert front[min(range(len(points)), key=lambda i: (points[i][0], points[i][1]))]
