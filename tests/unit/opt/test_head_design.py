"""The headopt design problem: one law definition on both backends, IPOPT vs scipy."""

import numpy as np
import pytest

from headopt.laws.feeding import adhesion_coefficient
from headopt.opt import get_model, solve_ipopt, solve_scipy
from headopt.opt.casadi_route import get_solver
from headopt.opt.head_model import HarvesterHeadModel

REFERENCE_INTEGERS = {"rows": 36, "spikes_per_row": 5}


def random_design(problem, seed):
    rng = np.random.default_rng(seed)
    return {v.name: (v.reference if v.integer else float(rng.uniform(v.lower, v.upper)))
            for v in problem.variables.values()}


def test_numeric_outputs_match_the_feeding_law(head_problem):
    # independent route: the law's own bracketing solve of the clamp equilibrium
    d = head_problem.reference_design()
    out = get_model("harvester_head").numeric_outputs(d, head_problem.parameters)
    m = HarvesterHeadModel()
    par = head_problem.parameters
    c = adhesion_coefficient(m.clamp_force(d, par), par["trunk_diameter"], m.roller(d, par),
                             par["stress_perpendicular"], par["stress_parallel"])
    assert out["adhesion_coefficient"] == pytest.approx(c, rel=1e-12)
    # quadrature of the cutting law vs the law's closed-form cut energy (docstring: < 1e-3)
    assert out["cut_energy_mean"] == pytest.approx(out["cut_energy_mean_closed_form"],
                                                   rel=1e-3)
    # the 28-point penetration grid against a 2000-point one: within 0.1 %
    assert out["cut_force_peak"] == pytest.approx(out["cut_force_peak_dense"], rel=1e-3)
    assert out["cut_force_peak"] <= out["cut_force_peak_dense"] * (1 + 1e-12)


def test_casadi_rows_equal_numpy_rows(head_problem):
    # the NLP is the same law source on SX and on floats: rows agree to round-off
    layout = get_solver(head_problem, REFERENCE_INTEGERS).layout
    for seed in (1, 2):
        w = layout.scale(random_design(head_problem, seed))
        g_sym = np.array(layout.symbolic()["g_fun"](w)).ravel()
        g_num = layout.g_numeric(w)
        np.testing.assert_allclose(g_sym, g_num, rtol=1e-9, atol=1e-9)


def test_constraints_active_or_satisfied_and_kkt_reported(traction_optimum, head_problem):
    res = traction_optimum
    assert res.status == "optimal", res.message
    # re-evaluated in numpy by the model with the clamp depth solved by brentq
    assert all(c.satisfied for c in res.constraints)
    assert res.active_constraints  # the trade-off is constrained, not a free optimum
    # every constraint is either active or strictly inside with a zero multiplier
    for c in res.constraints:
        assert c.active or abs(c.multiplier) < 1e-6, c
    assert res.kkt.stationarity < 1e-6
    assert res.kkt.primal < 1e-8
    assert res.kkt.complementarity < 1e-6
    # the reference head violates the motor torque limit (the paper's finding)
    ref = get_model("harvester_head").numeric_outputs(head_problem.reference_design(),
                                                      head_problem.parameters)
    assert ref["roller_torque"] > 2500.0
    assert res.outputs["roller_torque"] <= 2500.0 * (1 + 1e-6)


@pytest.mark.slow
def test_ipopt_and_scipy_agree_from_several_starts(head_problem):
    # 0.1 % of the objective (issue). From each start both routes run: IPOPT with exact
    # derivatives, SLSQP with finite differences on numpy evaluations. The problem is
    # not convex (two knife optima were found: ~16.7 kN with ribs and ~20.5 kN without),
    # and both routes reach the same local optimum from the same start.
    found = []
    for seed in (11, 12, 14):
        start = random_design(head_problem, seed)
        a = solve_ipopt(head_problem, objective="cutting_load", start=start,
                        integers=REFERENCE_INTEGERS, options={"ipopt.max_iter": 1000})
        b = solve_scipy(head_problem, objective="cutting_load", start=start,
                        integers=REFERENCE_INTEGERS, tol=1e-9)
        assert a.status == "optimal", a.message
        assert b.status == "optimal", b.message
        assert b.objectives["cutting_load"] == pytest.approx(a.objectives["cutting_load"],
                                                             rel=1e-3)
        found.append(a.objectives["cutting_load"])
    # no start may end above the reference knife's load (a local optimum, not a stall)
    ref = get_model("harvester_head").numeric_outputs(head_problem.reference_design(),
                                                      head_problem.parameters)
    assert max(found) < ref["cut_force_mean"]


def test_infeasible_bounds_named(head_problem):
    # a big roller with a thick, blunt knife cannot meet the 2500 N.m torque limit
    q = head_problem.with_bounds(roller_diameter=(0.44, 0.45), blade_thickness=(0.011, 0.012),
                                 sharpness_angle=(np.radians(40), np.radians(45)),
                                 rib_width=(0.0145, 0.015), rib_pitch=(0.015, 0.016))
    res = solve_ipopt(q, objective="cutting_load", integers=REFERENCE_INTEGERS,
                      options={"ipopt.max_iter": 100})
    assert res.status == "infeasible"
    assert not res.success
    names = [b["name"] for b in res.infeasibility.binding]
    assert "motor_torque" in names
    torque = next(b for b in res.infeasibility.binding if b["name"] == "motor_torque")
    assert torque["best_value"] > 2500.0 and torque["shortfall"] > 0
    assert "motor_torque" in res.message
    limiting = {v["name"] for v in res.infeasibility.limiting_bounds}
    assert "roller_diameter" in limiting or "blade_thickness" in limiting
