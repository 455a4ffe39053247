"""Problems with a closed-form optimum: IPOPT and scipy both find it within 1e-6."""

import numpy as np
import pytest

from headopt.opt import load_design_problem, solve, solve_ipopt, solve_scipy

# tolerance of the issue: 1e-6 on the design and the objective. IPOPT runs with
# tol 1e-10 and SLSQP with ftol 1e-10 on the scaled problem; SLSQP's finite-difference
# gradients (step ~1.5e-8) limit it to ~1e-7, still inside 1e-6.
TOL = 1e-6


@pytest.mark.parametrize("method", ["ipopt", "slsqp"])
def test_constrained_quadratic(method):
    res = solve("constrained_quadratic", method)
    assert res.status == "optimal"
    assert res.design["x1"] == pytest.approx(1.4, abs=TOL)
    assert res.design["x2"] == pytest.approx(1.7, abs=TOL)
    assert res.objectives["objective"] == pytest.approx(0.8, abs=TOL)
    assert "g1" in res.active_constraints  # the constraint the projection lands on
    assert res.kkt.stationarity < 1e-5 and res.kkt.primal < 1e-8


@pytest.mark.parametrize("method", ["ipopt", "slsqp"])
def test_cylinder_can_equality(method):
    problem = load_design_problem("cylinder_can")
    volume = problem.parameters["volume"]
    r_opt = (volume / (2 * np.pi)) ** (1 / 3)
    res = solve(problem, method)
    assert res.status == "optimal"
    assert res.design["radius"] == pytest.approx(r_opt, abs=TOL)
    assert res.design["height"] == pytest.approx(2 * r_opt, abs=TOL)
    assert res.objectives["surface"] == pytest.approx(6 * np.pi * r_opt**2, abs=TOL)
    assert res.outputs["volume"] == pytest.approx(volume, rel=1e-9)


def test_ipopt_reports_kkt_and_history():
    res = solve_ipopt(load_design_problem("cylinder_can"))
    assert res.kkt.stationarity < 1e-8
    assert res.kkt.complementarity < 1e-8
    assert len(res.history) == res.iterations + 1
    assert res.evaluations["nlp_f"] > 0


def test_scipy_exact_jacobian_matches_finite_differences():
    p = load_design_problem("constrained_quadratic")
    a = solve_scipy(p, jac="exact")
    b = solve_scipy(p, jac="2-point")
    assert a.objectives["objective"] == pytest.approx(b.objectives["objective"], abs=TOL)
    assert a.evaluations["nlp_g"] < b.evaluations["nlp_g"]


def test_differential_evolution_on_inequalities():
    # DE is stochastic (seeded) and polished by a local solver: 1e-5 is what the polish
    # reaches on this problem; the point is the route works end to end, by its seed
    res = solve("constrained_quadratic", "de", seed=3)
    assert res.design["x1"] == pytest.approx(1.4, abs=1e-5)
    assert res.design["x2"] == pytest.approx(1.7, abs=1e-5)
