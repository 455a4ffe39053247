"""One entry point over the solver routes."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from headopt.opt.casadi_route import solve_ipopt
from headopt.opt.problem import DesignProblem, DesignProblemError, _unknown, load_design_problem
from headopt.opt.result import OptimisationResult
from headopt.opt.scipy_route import solve_differential_evolution, solve_scipy

__all__ = ["solve", "METHODS"]

METHODS = ("ipopt", "slsqp", "trust-constr", "de")


def solve(problem: DesignProblem | str, method: str = "ipopt", **options: Any
          ) -> OptimisationResult:
    """Solve a design problem.

    Parameters
    ----------
    problem : DesignProblem or str
        The problem, or a name/path for :func:`load_design_problem`.
    method : {"ipopt", "slsqp", "trust-constr", "de"}
        IPOPT with exact CasADi derivatives; scipy SLSQP or trust-constr (finite
        differences on numpy evaluations by default); scipy differential evolution on
        the reduced mixed-integer model.
    **options
        Passed to the route (``objective``, ``eps``, ``start``, ``integers``, ...).

    Returns
    -------
    OptimisationResult
    """
    if isinstance(problem, str):
        problem = load_design_problem(problem)
    if method == "ipopt":
        return solve_ipopt(problem, **options)
    if method in ("slsqp", "trust-constr"):
        return solve_scipy(problem, method=method, **options)
    if method == "de":
        return solve_differential_evolution(problem, **_only(options, (
            "objective", "seed", "maxiter", "popsize", "tol", "polish", "statistic")))
    raise DesignProblemError("method: " + _unknown("method", method, METHODS))


def _only(options: Mapping[str, Any], allowed: tuple[str, ...]) -> dict[str, Any]:
    bad = [k for k in options if k not in allowed]
    if bad:
        raise ValueError(f"options {bad} are not accepted by method 'de'; allowed: {allowed}")
    return dict(options)


def run_design_study(study: Any, ctx: Any) -> Any:
    """Run an ``optimisation`` or ``robust_optimisation`` study (called by the runner).

    Parameters
    ----------
    study : headopt.study.schema.Study
        The validated study; its ``optimisation`` block names the design problem, the
        method, the number of Pareto points and the robust settings.
    ctx : headopt.study.kinds.RunContext
        Run context (``progress`` callback).

    Returns
    -------
    headopt.study.kinds.KindResult
        Tables (design comparison, constraints, Pareto front), figures (Pareto front,
        convergence, sweeps) and headline numbers. The study layer's result type is
        imported here, at call time, so that this layer does not depend on it.
    """
    import pandas as pd

    from headopt.opt.figures import convergence_figure, design_table, pareto_figure, sweep_figure
    from headopt.opt.pareto import pareto_front
    from headopt.opt.robust import check_chance_constraint, robust_solve
    from headopt.study.kinds import KindResult

    spec = study.optimisation
    problem = load_design_problem(spec.problem)
    ints = {v.name: v.reference for v in problem.integers}
    ctx.progress(f"solving {problem.name} with {spec.method}")
    opts: dict[str, Any] = {"integers": ints}
    if spec.method == "ipopt":
        opts["starts"] = 2
        opts["seed"] = study.seed
    result = solve(problem, spec.method, **opts) if spec.method != "de" else solve(
        problem, "de", seed=study.seed)
    out = KindResult()
    designs = {"reference": problem.reference_design(), "optimised": result.design}
    out.tables["designs"] = design_table(problem, designs).reset_index(names="quantity")
    out.tables["constraints"] = pd.DataFrame([c.__dict__ for c in result.constraints])
    out.figures["convergence"] = convergence_figure({"optimum": result})
    out.figures["sweeps"] = sweep_figure(problem, designs)
    out.summary = {"status": result.status, "message": result.message,
                   "objectives": result.objectives, "design": result.design,
                   "kkt": result.kkt.as_dict() if result.kkt else None,
                   "active_constraints": result.active_constraints}
    if result.status != "optimal":
        out.warnings.append(f"optimisation ended {result.status}: {result.message}")
    if spec.pareto_points:
        ctx.progress(f"Pareto front, {spec.pareto_points} points")
        front = pareto_front(problem, n=spec.pareto_points, integers=ints, seed=study.seed)
        out.tables["pareto_front"] = pd.DataFrame(front.points)
        out.figures["pareto_front"] = pareto_figure(front, problem)
        out.summary["pareto"] = {"monotone": front.monotone,
                                 "reference": front.reference["relation"]}
    if study.kind == "robust_optimisation":
        if spec.robust_measure == "quantile":
            out.warnings.append("robust_measure 'quantile' is reported, not optimised: "
                                "mean_minus_k_sd is used for the objective")
        statistic = "mean" if spec.robust_measure == "mean" else "mean_minus_ksd"
        ctx.progress(f"robust design over {spec.robust_samples} scenarios")
        rob = robust_solve(problem, n=spec.robust_samples, seed=study.seed, k_sd=spec.robust_k,
                           statistic=statistic, start=result.design, integers=ints)
        check = check_chance_constraint(problem, rob.design, alpha=rob.alpha,
                                        seed=study.seed + 1)
        out.summary["robust"] = {"status": rob.status, "statistics": rob.statistics,
                                 "fresh_sample_check": check, "scenario_source": rob.source}
    out.references.append("Modelling and simulation of an harvester head mechanism "
                          "(ECOMEF project): Eq. 1-4, Table 2, Figs. 10-11.")
    out.references.extend(sorted(set(problem.citations.values())))
    return out
