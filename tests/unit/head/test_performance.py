"""The head performance model: one number per quantity across sim, UQ and the optimiser.

Tolerances:
- the peak cutting force of the simulator's ``CuttingTable``, of the UQ cutting-load
  model and of :func:`performance.peak_cutting_force` is one computation: equal to
  1e-12 relative; against a 20,001-point search it is never lower than 1e-10 relative;
- the optimiser's peak is the maximum of its NLP epigraph rows (fixed grid): at most
  1e-3 relative below the exact peak (7e-4 measured at the reference head), never above;
- the effective roller radius and the stall margin of the optimiser and of the UQ stall
  model come from the same exact clamp solve: 1e-9 relative; the simulator reads the
  spike depth from its depth curve (interpolated, < 1 µm of depth), so its radius agrees
  to 1e-6 m;
- c_adh: the optimiser calls the law; the simulator set-up and the UQ table method read
  the one :class:`performance.AdhesionTable` (the simulator's 97 x 96 grid, the UQ's one
  row of 4096 loads): 2e-3 and 1e-4 relative to the law (below).
"""

import math

import numpy as np
import pytest

from headopt.head import load_head, performance
from headopt.laws import delimbing as dl
from headopt.laws import feeding as fd
from headopt.opt.head_model import HeadDesignModel
from headopt.opt.problem import load_design_problem
from headopt.params import load_parameter_set
from headopt.sim.core.cutting import CuttingTable
from headopt.sim.core.scene import _drive_radius, _nominal_depth, _roller_contact, build_scene
from headopt.sim.trunk import TrunkProfile
from headopt.uq import models

#: The simulator's c_adh table (97 x 96, bilinear) against the law at a nominal clamp,
#: clear of the cell where the spikes bottom out: 2.4e-5 to 6.4e-5 measured at the
#: reference design on 0.2-0.45 m trunks, 7.0e-4 for the shipped head on its reference
#: trunk (4.7 % worst over the whole grid, at that kink: tests/unit/head/test_cadh_table.py).
SIM_TABLE_RTOL = 2e-3


@pytest.fixture(scope="module")
def problem():
    return load_design_problem("harvester_head")


@pytest.fixture(scope="module")
def paper():
    return load_parameter_set("paper_reference")


def _dense_peak(a_par, a_perp, knife, coeff):
    p = np.linspace(0.0, a_par, 20001)
    return float(np.max(dl.cutting_force(p, a_par, a_perp, knife, coeff)))


@pytest.mark.parametrize("diameter,angle", [(0.012, math.pi / 2), (0.022, 1.0),
                                            (0.05, 0.785), (0.11, 1.3)])
def test_peak_is_one_number_in_sim_uq_and_the_model(diameter, angle, paper):
    knife = load_head("kesla25rh_like").knife_geometry("plain_knife")
    coeff = dl.CuttingCoefficients.from_params(paper)
    a_par, a_perp = (float(v) for v in dl.branch_section_axes(diameter, angle))
    exact, p_star = performance.peak_cutting_force(a_par, a_perp, knife, coeff)
    exact = float(exact)
    dense = _dense_peak(a_par, a_perp, knife, coeff)
    assert exact >= dense * (1 - 1e-10)
    assert float(dl.cutting_force(float(p_star), a_par, a_perp, knife, coeff)) == \
        pytest.approx(exact, rel=1e-12)
    sim = CuttingTable.build(diameter, angle, knife, coeff).peak
    uq = models.cutting_load_model(knife).function(
        {"cutting_coefficient_x": np.array([coeff.k_x]),
         "cutting_coefficient_z": np.array([coeff.k_z]),
         "cutting_coefficient_edge": np.array([coeff.k_edge]),
         "branch_diameter": np.array([diameter]), "insertion_angle": np.array([angle])})
    assert sim == pytest.approx(exact, rel=1e-12)
    assert float(uq["peak_force_N"][0]) == pytest.approx(exact, rel=1e-12)


def test_optimiser_peak_is_the_exact_peak_within_the_grid_error(problem):
    model = HeadDesignModel()
    design = problem.reference_design()
    params = problem.parameters
    grid = model._peaks(design, params)
    ap, aq, _ = model.branches(params)
    exact = performance.peak_cutting_force(ap, aq, model.knife(design, params),
                                           model.coefficients(params),
                                           cap_smoothing=params["cap_smoothing"])[0]
    assert np.all(grid <= exact * (1 + 1e-12))
    assert np.all(grid >= exact * (1 - 1e-3))


def test_radius_and_stall_margin_agree_across_layers(problem):
    model = HeadDesignModel()
    params = dict(problem.parameters)
    design = problem.reference_design()
    out = model.numeric_outputs(design, params)
    roller = model.roller(design, params)
    n_r = int(params["feed_rollers"])
    fs = out["clamp_force"]
    trunk = params["trunk_diameter"]
    s_perp, s_par = params["stress_perpendicular"], params["stress_parallel"]
    # optimiser: torque = mean load / rollers x radius
    r_opt = out["roller_torque"] * n_r / out["cut_force_mean"]
    h0 = out["reference_depth"]
    # UQ stall model on the same roller, trunk, clamp and wood
    knife = model.knife(design, params)
    coeff = model.coefficients(params)
    stall = models.stall_model(roller, knife, max_torque_per_roller=2500.0, rollers=n_r,
                               defaults={"trunk_diameter": trunk, "stress_parallel": s_par,
                                         "stress_perpendicular": s_perp,
                                         "cutting_coefficient_x": coeff.k_x,
                                         "cutting_coefficient_z": coeff.k_z,
                                         "cutting_coefficient_edge": coeff.k_edge,
                                         "insertion_angle": 1.0})
    res = stall.function({"clamp_force": np.array([fs]), "branch_diameter": np.array([0.03])})
    r_uq = float(res["drive_radius_m"][0])
    # simulator set-up's drive radius of that roller at that nominal clamp
    r_sim = _drive_radius(roller, fs, trunk, s_perp, s_par)
    h_sim = _nominal_depth(roller, fs, trunk, s_perp, s_par)
    assert r_uq == pytest.approx(r_opt, rel=1e-9)
    assert abs(h_sim - h0) < 1e-6 and abs(r_sim - r_opt) < 1e-6
    # the drive radius lies between the trunk surface and the spike tip
    tip = 0.5 * design["roller_diameter"] + design["spike_height"]
    assert tip - h0 < r_opt < tip
    # stall margin: capacity from the optimiser's feed force and the UQ peak
    margin = performance.stall_margin(float(res["peak_force_N"][0]), out["max_feed_force"],
                                      2500.0, r_opt, n_r)
    assert float(res["stall_margin_N"][0]) == pytest.approx(margin, rel=1e-9)
    assert float(res["feed_capacity_N"][0]) == pytest.approx(
        n_r * min(out["max_feed_force"], 2500.0 / r_opt), rel=1e-9)


def test_scene_drive_radius_is_the_uq_radius_for_a_shipped_head(paper):
    head = load_head("kesla25rh_like")
    trunk = TrunkProfile.straight_cylinder(8.0, 0.3)
    scene = build_scene(head, trunk, feed_speed=4.0, drive="torque_limited", params=paper,
                        end_margin=0.5)
    roller = scene.roller
    stall = models.stall_model(roller, head.knife_geometry("plain_knife"),
                               max_torque_per_roller=head.drive.max_torque_per_roller,
                               defaults={"trunk_diameter": head.reference_trunk_diameter,
                                         "stress_parallel": paper["stress_parallel"],
                                         "stress_perpendicular": paper["stress_perpendicular"],
                                         "branch_diameter": 0.02, "insertion_angle": 1.0})
    k = dl.CuttingCoefficients.from_params(paper)
    res = stall.function({"clamp_force": np.array([scene.nominal_roller_clamp]),
                          "cutting_coefficient_x": np.array([k.k_x]),
                          "cutting_coefficient_z": np.array([k.k_z]),
                          "cutting_coefficient_edge": np.array([k.k_edge])})
    assert abs(scene.drive_radius - float(res["drive_radius_m"][0])) < 1e-6
    assert scene.roller_radius < scene.drive_radius
    assert scene.motor_feed_force == pytest.approx(
        head.drive.max_torque_per_roller / scene.drive_radius, rel=1e-15)
    # c_adh at the nominal clamp on the reference trunk: the scene's table (the one
    # AdhesionTable, simulator grid) and the UQ table method against the law the
    # optimiser calls (tolerances of test_c_adh_is_one_number_in_sim_uq_and_the_model)
    d_ref, clamp = head.reference_trunk_diameter, scene.nominal_roller_clamp
    law = float(fd.adhesion_coefficient_batch(clamp, d_ref, roller, paper["stress_perpendicular"],
                                              paper["stress_parallel"]).adhesion_coefficient[0])
    uq = models.adhesion_model(roller, method="table",
                               defaults={"trunk_diameter": d_ref,
                                         "stress_parallel": paper["stress_parallel"],
                                         "stress_perpendicular": paper["stress_perpendicular"]}
                               ).function({"clamp_force": np.array([clamp])})
    assert float(uq["c_adh"][0]) == pytest.approx(law, rel=1e-4)
    assert scene.adhesion(d_ref, clamp) == pytest.approx(law, rel=SIM_TABLE_RTOL)


def test_dual_backend_radius_and_margin():
    ca = pytest.importorskip("casadi")
    h = ca.SX.sym("h")
    roller = {"diameter": 0.35, "spike_diameter": 0.022, "spike_height": 0.014,
              "front_cut_angle": 0.5235987755982988, "back_cut_angle": 1.0471975511965976}
    r_sym = performance.effective_roller_radius(h, roller)
    m_sym = performance.stall_margin(30e3, 16e3, 2500.0, r_sym, 2)
    f = ca.Function("f", [h], [r_sym, m_sym])
    for depth in (0.003, 0.007, 0.0125):
        r_num = float(performance.effective_roller_radius(depth, roller))
        rs, ms = (float(v) for v in f(depth))
        assert rs == pytest.approx(r_num, rel=1e-14)
        assert ms == pytest.approx(2 * min(16e3, 2500.0 / r_num) - 30e3, rel=1e-12)


@pytest.mark.parametrize("trunk", [0.2, 0.3, 0.45])
def test_c_adh_is_one_number_in_sim_uq_and_the_model(problem, trunk):
    """c_adh of the reference design's roller at its clamp force on one trunk: the
    optimiser's law route (numeric and batch outputs), the UQ table method and the
    simulator set-up's table (both :class:`performance.AdhesionTable`).

    Tolerances: the optimiser's two routes solve the same equilibrium (1e-9); the UQ
    table (4096 loads to the capacity) its stated 1e-4 (2e-8 to 5e-8 measured here); the
    simulator's table (97 x 96, bilinear) :data:`SIM_TABLE_RTOL`."""
    model = HeadDesignModel()
    params = dict(problem.parameters) | {"trunk_diameter": trunk}
    design = problem.reference_design()
    out = model.numeric_outputs(design, params)
    batch = model.batch_outputs({k: np.array([v]) for k, v in design.items()}, params)
    roller = model.roller(design, params)
    fs = out["clamp_force"]
    s_perp, s_par = params["stress_perpendicular"], params["stress_parallel"]
    c_opt = out["adhesion_coefficient"]
    assert float(batch["adhesion_coefficient"][0]) == pytest.approx(c_opt, rel=1e-9)
    uq = models.adhesion_model(roller, method="table",
                               defaults={"trunk_diameter": trunk, "stress_perpendicular": s_perp,
                                         "stress_parallel": s_par}).function(
        {"clamp_force": np.array([fs])})
    assert float(uq["c_adh"][0]) == pytest.approx(c_opt, rel=1e-4)
    assert float(uq["max_feed_force_N"][0]) == pytest.approx(out["max_feed_force"], rel=1e-4)
    _, table = _roller_contact(roller, fs, trunk, s_perp, s_par)
    assert isinstance(table, performance.AdhesionTable)
    assert table(trunk, fs) == pytest.approx(c_opt, rel=SIM_TABLE_RTOL)
