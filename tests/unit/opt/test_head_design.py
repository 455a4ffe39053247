"""The headopt design problem: one law definition on both backends, IPOPT vs scipy."""

import numpy as np
import pytest
from scipy import integrate

from headopt.laws.delimbing import cutting_force
from headopt.laws.feeding import adhesion_coefficient
from headopt.opt import get_model, solve_ipopt, solve_scipy
from headopt.opt.casadi_route import get_solver
from headopt.opt.head_model import HeadDesignModel
from headopt.opt.scipy_route import solve_differential_evolution

REFERENCE_INTEGERS = {"rows": 36, "spikes_per_row": 5}


def random_design(problem, seed):
    rng = np.random.default_rng(seed)
    return {v.name: (v.reference if v.integer else float(rng.uniform(v.lower, v.upper)))
            for v in problem.variables.values()}


def test_numeric_outputs_match_the_feeding_law(head_problem):
    # independent route: the law's own bracketing solve of the clamp equilibrium
    d = head_problem.reference_design()
    out = get_model("harvester_head").numeric_outputs(d, head_problem.parameters)
    m = HeadDesignModel()
    par = head_problem.parameters
    c = adhesion_coefficient(m.clamp_force(d, par), par["trunk_diameter"], m.roller(d, par),
                             par["stress_perpendicular"], par["stress_parallel"])
    assert out["adhesion_coefficient"] == pytest.approx(c, rel=1e-12)
    # the 28-point penetration grid against a 2000-point one: within 0.1 %
    assert out["cut_force_peak"] == pytest.approx(out["cut_force_peak_dense"], rel=1e-3)
    assert out["cut_force_peak"] <= out["cut_force_peak_dense"] * (1 + 1e-12)


@pytest.mark.parametrize("knife", [{}, {"rib_height": 0.003, "sharpness_angle": 0.4,
                                            "blade_thickness": 0.005}])
def test_closed_form_cut_energy_matches_integral_of_cutting_force(head_problem, knife):
    # the model's cut_energy_mean is the law's closed form; an independent route is the
    # adaptive quadrature of the cutting law itself, with p = (Φ///2)(1 - cos t) to take
    # the square roots of L_eq out of both ends (quad's own error estimate is ~1e-11
    # relative; 1e-8 leaves room for it). The plain reference knife and a ribbed one.
    d = head_problem.reference_design() | knife
    par = head_problem.parameters
    m = HeadDesignModel()
    ap, aq, w = m.branches(par)
    kn, co = m.knife(d, par), m.coefficients(par)
    energies = []
    for j in range(len(w)):
        def integrand(t, j=j):
            p = 0.5 * ap[j] * (1.0 - np.cos(t))
            f = cutting_force(p, ap[j], aq[j], kn, co, cap_smoothing=par["cap_smoothing"])
            return f * 0.5 * ap[j] * np.sin(t)

        value, err = integrate.quad(integrand, 0.0, np.pi, epsabs=0.0, epsrel=1e-11,
                                    limit=400)
        assert err < 1e-9 * value
        energies.append(value)
    out = get_model("harvester_head").numeric_outputs(d, par)
    assert out["cut_energy_mean"] == pytest.approx(float(np.dot(w, energies)), rel=1e-8)
    # the symbolic NLP row of the same objective (closed form on SX) agrees to round-off
    layout = get_solver(head_problem, REFERENCE_INTEGERS).layout
    i = layout.row_index("objective", "cut_energy")
    g = np.array(layout.symbolic()["g_fun"](layout.scale(d))).ravel()
    assert g[i] * layout.rows[i].scale == pytest.approx(out["cut_energy_mean"], rel=1e-10)


def test_cut_energy_objective_solves(head_problem):
    # the closed form's exact Hessian is finite (IPOPT used to stop on a NaN there)
    res = solve_ipopt(head_problem, objective="cut_energy", integers=REFERENCE_INTEGERS)
    assert res.status == "optimal", res.message
    ref = get_model("harvester_head").numeric_outputs(head_problem.reference_design(),
                                                      head_problem.parameters)
    assert res.objectives["cut_energy"] < ref["cut_energy_mean"]
    assert res.kkt.stationarity < 1e-6 and res.kkt.primal < 1e-8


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
    # not convex (knife optima with ribs, ~16.7 kN on the oak preset's population, and
    # without, ~20.7-24.3 kN). Where both routes end on the same knife family (ribs at
    # the same height) they must agree; with the preset's population, from seed 12 SLSQP
    # ends on the rib-less optimum and from seed 13 IPOPT does, so agreement is asserted
    # per family, on most starts, and for the best point each route finds.
    found, best_a, best_b, same = [], [], [], 0
    for seed in (11, 12, 13, 14):
        start = random_design(head_problem, seed)
        a = solve_ipopt(head_problem, objective="cutting_load", start=start,
                        integers=REFERENCE_INTEGERS, options={"ipopt.max_iter": 1000})
        b = solve_scipy(head_problem, objective="cutting_load", start=start,
                        integers=REFERENCE_INTEGERS, tol=1e-9)
        assert a.status == "optimal", a.message
        assert b.status == "optimal", b.message
        if abs(a.design["rib_height"] - b.design["rib_height"]) < 1e-6:
            same += 1
            assert b.objectives["cutting_load"] == pytest.approx(
                a.objectives["cutting_load"], rel=1e-3)
        found.append(a.objectives["cutting_load"])
        best_a.append(a.objectives["cutting_load"])
        best_b.append(b.objectives["cutting_load"])
    assert same >= 2
    assert min(best_b) == pytest.approx(min(best_a), rel=1e-3)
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


def test_batch_outputs_match_numeric_outputs(head_problem):
    # the vectorised model (differential evolution's objective) against the one-design
    # numpy route, mixed integers included; the batch clamp equilibrium stops at 1e-12
    # relative against brentq's round-off, hence 1e-9. Overloaded designs (the drum
    # would touch the trunk) are rejected by both: NaN in the batch, ValueError one by one
    rng = np.random.default_rng(3)
    designs = [{v.name: (float(rng.choice(v.choices())) if v.integer
                         else float(rng.uniform(v.lower, v.upper)))
                for v in head_problem.variables.values()} for _ in range(24)]
    model = get_model("harvester_head")
    batch = model.batch_outputs({k: np.array([d[k] for d in designs]) for k in designs[0]},
                                head_problem.parameters)
    rejected = 0
    for i, d in enumerate(designs):
        try:
            one = model.numeric_outputs(d, head_problem.parameters)
        except ValueError:
            rejected += 1
            assert all(np.isnan(batch[k][i]) for k in model.outputs)
            continue
        for k in model.outputs:
            assert batch[k][i] == pytest.approx(one[k], rel=1e-9, abs=1e-15), k
    assert 0 < rejected < len(designs)  # both kinds occur in this sample


def test_differential_evolution_mixed_integer_cross_check(head_problem):
    # DE on the full mixed-integer head problem (rows and spikes per row free), vectorised
    # over each generation and polished by SLSQP with its integers fixed. Cross-check:
    # IPOPT with the same integers from DE's design reaches the same optimum (0.1 %, the
    # issue's agreement), every constraint holds in numpy, and the polish only improves
    res = solve_differential_evolution(head_problem, objective="traction_margin",
                                       maxiter=300, popsize=15, seed=5)
    assert res.status == "optimal", res.message
    assert all(c.satisfied for c in res.constraints)
    ints = res.raw["integers"]
    assert ints["rows"] in (24, 30, 36, 42, 48) and ints["spikes_per_row"] in (5, 6)
    assert res.objectives["traction_margin"] >= \
        res.raw["unpolished_objectives"]["traction_margin"]
    a = solve_ipopt(head_problem, objective="traction_margin", integers=ints,
                    start=res.design)
    assert a.status == "optimal", a.message
    assert res.objectives["traction_margin"] == pytest.approx(
        a.objectives["traction_margin"], rel=1e-3)
    # and the design improves on the reference head's traction margin
    ref = get_model("harvester_head").numeric_outputs(head_problem.reference_design(),
                                                      head_problem.parameters)
    assert res.objectives["traction_margin"] > ref["traction_margin"]
