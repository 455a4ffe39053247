"""The CasADi route: IPOPT with exact derivatives on the one definition of the laws.

The NLP of :mod:`headopt.opt.nlp` is compiled once per (problem, integer values) and
cached; objective weights are a solver parameter and ε-bounds go through ``lbg/ubg``,
so repeated solves (Pareto sweeps, restarts) reuse the compiled solver.

Integer variables are enumerated (every combination of allowed values): the laws use
the row and spike counts as array sizes, so the continuous relaxation that a
branch-and-bound solver such as bonmin needs does not exist, and enumeration is exact.

After every solve the design is re-evaluated in numpy (the model with its auxiliaries
solved numerically), each constraint is checked, and the KKT residuals are computed.
An infeasible problem is diagnosed by an elastic (least-violation) NLP that names the
constraints that cannot be met and the variable bounds that hold the design back.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from headopt.opt.nlp import NLPLayout
from headopt.opt.problem import DesignProblem
from headopt.opt.result import (
    InfeasibilityReport,
    KKTResiduals,
    OptimisationResult,
    constraint_reports,
)

__all__ = ["IPOPT_OPTIONS", "CasadiSolver", "solve_ipopt", "kkt_residuals", "diagnose"]

#: IPOPT options: silent (LIBRARY-NOTES), tight tolerances on the scaled rows.
IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "print_time": False,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-10,
    "ipopt.constr_viol_tol": 1e-9,
    "ipopt.max_iter": 400,
    # the adaptive barrier update was measured to converge on the head problem from
    # starts where the monotone default cycles between the kinks of the spike areas
    "ipopt.mu_strategy": "adaptive",
}

_WARM_OPTIONS = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-9,
    "ipopt.warm_start_slack_bound_push": 1e-9,
    "ipopt.warm_start_mult_bound_push": 1e-9,
    "ipopt.mu_init": 1e-6,
}

_INFEASIBLE_STATUSES = {"Infeasible_Problem_Detected", "Restoration_Failed",
                        "Local_Infeasibility", "Converged_To_Infeasible_Point"}


class CasadiSolver:
    """A compiled IPOPT solver for one layout (cold and warm-start variants)."""

    def __init__(self, layout: NLPLayout, options: Mapping[str, Any] | None = None) -> None:
        self.layout = layout
        sym = layout.symbolic()
        self.nlp = {"x": sym["w"], "p": sym["p"], "f": sym["f"], "g": sym["g"]}
        self.options = dict(IPOPT_OPTIONS) | dict(options or {})
        t0 = time.perf_counter()
        self.cold = ca.nlpsol("headopt_cold", "ipopt", self.nlp, self.options)
        self.build_time_s = time.perf_counter() - t0
        self._warm = None

    @property
    def warm(self):
        """The warm-start solver (built on first use)."""
        if self._warm is None:
            self._warm = ca.nlpsol("headopt_warm", "ipopt", self.nlp,
                                   self.options | _WARM_OPTIONS)
        return self._warm

    def run(self, w0: np.ndarray, weights: np.ndarray, lbg: np.ndarray, ubg: np.ndarray,
            lam_g0: np.ndarray | None = None, lam_x0: np.ndarray | None = None
            ) -> dict[str, Any]:
        """One IPOPT call; returns solution, multipliers, stats and wall time."""
        warm = lam_g0 is not None
        solver = self.warm if warm else self.cold
        args = {"x0": w0, "p": weights, "lbx": 0.0, "ubx": 1.0, "lbg": lbg, "ubg": ubg}
        if warm:
            args["lam_g0"] = lam_g0
            args["lam_x0"] = lam_x0 if lam_x0 is not None else 0.0
        t0 = time.perf_counter()
        sol = solver(**args)
        wall = time.perf_counter() - t0
        stats = solver.stats()
        return {"w": np.array(sol["x"]).ravel(), "f": float(sol["f"]),
                "g": np.array(sol["g"]).ravel(), "lam_g": np.array(sol["lam_g"]).ravel(),
                "lam_x": np.array(sol["lam_x"]).ravel(), "stats": stats, "wall": wall}


_CACHE: dict[tuple, CasadiSolver] = {}


def _key(problem: DesignProblem, integers: Mapping[str, float]) -> tuple:
    vars_ = tuple((v.name, v.lower, v.upper) for v in problem.variables.values())
    cons = tuple((c.name, c.lower, c.upper) for c in problem.constraints.values())
    params = tuple(sorted(problem.parameters.items()))
    return (problem.name, problem.model, vars_, cons, params,
            tuple(sorted(integers.items())), id(problem.extra.get("scenarios")))


def get_solver(problem: DesignProblem, integers: Mapping[str, float] | None = None,
               options: Mapping[str, Any] | None = None) -> CasadiSolver:
    """The cached compiled solver of a problem for fixed integer values."""
    integers = {k: float(v) for k, v in (integers or {}).items()}
    key = _key(problem, integers) + (repr(sorted((options or {}).items())),)
    if key not in _CACHE:
        _CACHE[key] = CasadiSolver(NLPLayout(problem, integers), options)
    return _CACHE[key]


def kkt_residuals(layout: NLPLayout, w: np.ndarray, weights: np.ndarray, lam_g: np.ndarray,
                  lam_x: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> KKTResiduals:
    """First-order optimality residuals of the scaled NLP at ``w``.

    Parameters
    ----------
    layout : NLPLayout
        The NLP.
    w : ndarray
        Scaled point [-].
    weights : ndarray
        Objective weights [-].
    lam_g, lam_x : ndarray
        Multipliers of the rows and of the variable bounds (CasADi sign convention:
        ∇f + Jᵀλ_g + λ_x = 0, positive at an upper bound).
    lbg, ubg : ndarray
        Row bounds [-].

    Returns
    -------
    KKTResiduals
    """
    sym = layout.derivatives()
    grad = np.array(sym["grad_f"](w, weights)).ravel()
    jac = np.array(sym["jac_g"](w))
    g = np.array(sym["g_fun"](w)).ravel()
    stat = grad + jac.T @ lam_g + lam_x
    viol = np.maximum(np.maximum(lbg - g, g - ubg), 0.0)
    viol = np.where(np.isfinite(viol), viol, 0.0)
    slack_g = np.where(lam_g > 0, ubg - g, g - lbg)
    slack_g = np.where(np.isfinite(slack_g), slack_g, 0.0)
    slack_x = np.where(lam_x > 0, 1.0 - w, w)
    comp = np.concatenate([np.abs(lam_g * slack_g), np.abs(lam_x * slack_x)])
    return KKTResiduals(float(np.max(np.abs(stat))) if stat.size else 0.0,
                        float(np.max(viol)) if viol.size else 0.0,
                        float(np.max(comp)) if comp.size else 0.0)


def _history(stats: Mapping[str, Any]) -> list[dict[str, float]]:
    it = stats.get("iterations") or {}
    objs = list(it.get("obj", []))
    return [{"iteration": i, "objective": float(objs[i]),
             "primal_infeasibility": float(it["inf_pr"][i]),
             "dual_infeasibility": float(it["inf_du"][i])} for i in range(len(objs))]


def finish_result(layout: NLPLayout, method: str, w: np.ndarray, solver_ok: bool,
                  message: str, iterations: int, evaluations: dict[str, int], wall: float,
                  history: list[dict[str, float]], kkt: KKTResiduals | None,
                  lam_g: np.ndarray | None, raw: dict[str, Any]) -> OptimisationResult:
    """Re-evaluate a solver's point in numpy and assemble the result."""
    problem = layout.problem
    # IPOPT relaxes bounds by ~1e-8 (bound_relax_factor): clip back into the box so the
    # numpy laws see a design inside the variable bounds
    w = np.clip(np.asarray(w, dtype=float), 0.0, 1.0)
    design, _aux = layout.unscale(w)
    design = {k: float(v) for k, v in design.items()}
    ordered = {name: design[name] for name in problem.variables}
    try:
        outputs = layout.model.numeric_outputs(ordered, problem.parameters)
    except ValueError as exc:  # the laws reject the design (e.g. spikes overloaded)
        outputs = {name: float("nan") for name in layout.model.outputs}
        message = f"{message}; numpy re-evaluation rejected the design: {exc}"
    mults = None
    if lam_g is not None:
        mults = {r.name: float(lam_g[i]) for i, r in enumerate(layout.rows)
                 if r.kind == "constraint"}
    reports = constraint_reports(problem, outputs, mults)
    finite = all(np.isfinite(v) for v in outputs.values())
    feasible = finite and all(c.satisfied for c in reports)
    if solver_ok and feasible:
        status = "optimal"
    elif solver_ok and not feasible:
        status = "failed"
        bad = [c.name for c in reports if not c.satisfied]
        message = (f"{message}; numpy re-evaluation violates {bad}" if finite
                   else f"{message}; numpy re-evaluation produced non-finite outputs")
    else:
        status = "failed"
    objectives = {o.name: float(outputs[o.output]) for o in problem.objectives.values()}
    return OptimisationResult(problem.name, method, status, message, ordered, objectives,
                              outputs, reports, kkt, iterations, evaluations, wall, history,
                              raw=raw)


def _solve_one(problem: DesignProblem, integers: Mapping[str, float], objective, eps,
               start: Mapping[str, float] | None, warm: Mapping[str, Any] | None,
               options: Mapping[str, Any] | None, diagnose_infeasible: bool
               ) -> OptimisationResult:
    solver = get_solver(problem, integers, options)
    layout = solver.layout
    weights = layout.weights(objective)
    lbg, ubg = layout.bounds(eps)
    if warm is not None and "w" in warm:
        w0 = warm["w"]
        out = solver.run(w0, weights, lbg, ubg, warm.get("lam_g"), warm.get("lam_x"))
    else:
        w0 = layout.scale(dict(start or problem.reference_design()) | layout.integers)
        out = solver.run(w0, weights, lbg, ubg)
    stats = out["stats"]
    status = str(stats.get("return_status", ""))
    ok = bool(stats.get("success", False))
    kkt = kkt_residuals(layout, out["w"], weights, out["lam_g"], out["lam_x"], lbg, ubg)
    evals = {k.replace("n_call_", ""): int(v) for k, v in stats.items()
             if k.startswith("n_call_")}
    res = finish_result(layout, "ipopt", out["w"], ok, status, int(stats.get("iter_count", 0)),
                        evals, out["wall"], _history(stats), kkt, out["lam_g"],
                        {"w": out["w"], "lam_g": out["lam_g"], "lam_x": out["lam_x"],
                         "integers": dict(layout.integers), "return_status": status})
    primal_bad = kkt.primal > 1e-6
    if not ok and (status in _INFEASIBLE_STATUSES or primal_bad):
        if status in _INFEASIBLE_STATUSES:
            res.status = "infeasible"
        if diagnose_infeasible:
            report = diagnose(layout, eps=eps)
            if report.least_violation > 1e-6:  # no design meets every constraint
                res.status = "infeasible"
                res.infeasibility = report
                res.message = f"{status}: infeasible: " + "; ".join(
                    f"{b['name']} misses by {b['shortfall']:.4g} {b['unit']}"
                    for b in report.binding)
    return res


def solve_ipopt(problem: DesignProblem, *, objective: str | Mapping[str, float] | None = None,
                eps: Mapping[str, tuple[float, float]] | None = None,
                start: Mapping[str, float] | None = None,
                integers: Mapping[str, float] | None = None,
                warm: Mapping[str, Any] | None = None,
                options: Mapping[str, Any] | None = None,
                diagnose_infeasible: bool = True, starts: int = 0,
                seed: int = 20261213) -> OptimisationResult:
    """Solve a design problem with IPOPT (exact derivatives), enumerating integers.

    Parameters
    ----------
    problem : DesignProblem
        The problem.
    objective : str or dict, optional
        Objective name, or weights by objective name (default: the first objective).
    eps : dict, optional
        ε-constraints: objective name → (lower, upper) [SI].
    start : dict, optional
        Start design [SI] (default: the reference design).
    integers : dict, optional
        Fix the integer variables to these values instead of enumerating them.
    warm : dict, optional
        A previous result's ``raw`` (scaled point and multipliers) to warm-start from.
    options : dict, optional
        Extra IPOPT/CasADi options.
    diagnose_infeasible : bool
        Run the least-violation diagnosis when IPOPT reports infeasibility.
    starts : int
        Extra start points drawn uniformly within the bounds (the problem is not
        convex: the spike areas have kinks where spikes enter the wood or their chord
        changes face); the best optimum over all starts is kept.
    seed : int
        Root seed of the extra starts (``SeedSequence(seed)``).

    Returns
    -------
    OptimisationResult
        The best design over the enumerated integer combinations (``enumeration`` lists
        each combination's status and objective).
    """
    combos = [dict(integers)] if integers is not None else problem.integer_combinations()
    t0 = time.perf_counter()
    results = []
    extra = random_starts(problem, starts, seed)
    for combo in combos:
        w = warm if (warm is not None and warm.get("integers") == combo) else None
        tries = [_solve_one(problem, combo, objective, eps, start, w, options,
                            diagnose_infeasible and len(combos) == 1 and not extra)]
        for s in extra:
            tries.append(_solve_one(problem, combo, objective, eps, s, None, options, False))
        results.append(_pick_best(problem, tries, objective))
    best = _pick_best(problem, results, objective)
    if best.status == "infeasible" and best.infeasibility is None and diagnose_infeasible:
        best.infeasibility = diagnose(get_solver(problem, best.raw["integers"], options).layout,
                                      eps=eps)
    if len(combos) > 1:
        best.enumeration = [{**r.raw["integers"], "status": r.status,
                             "objective": _score(problem, r, objective)} for r in results]
        best.wall_time_s = time.perf_counter() - t0
    return best


def random_starts(problem: DesignProblem, n: int, seed: int) -> list[dict[str, float]]:
    """``n`` designs drawn uniformly within the continuous bounds (integers at reference).

    Parameters
    ----------
    problem : DesignProblem
        The problem.
    n : int
        Number of starts.
    seed : int
        Root seed; start ``i`` uses ``SeedSequence(seed).spawn(n)[i]``.

    Returns
    -------
    list of dict
        Start designs [SI].
    """
    out = []
    for child in np.random.SeedSequence(seed).spawn(int(n)):
        rng = np.random.default_rng(child)
        out.append({v.name: (v.reference if v.integer else float(rng.uniform(v.lower, v.upper)))
                    for v in problem.variables.values()})
    return out


def _score(problem: DesignProblem, res: OptimisationResult, objective) -> float:
    if isinstance(objective, Mapping):
        weights = dict(objective)
    else:
        weights = {objective or next(iter(problem.objectives)): 1.0}
    objs = problem.objectives
    return float(sum(w * objs[k].sign * res.objectives[k] / objs[k].scale
                     for k, w in weights.items()))


def _pick_best(problem, results, objective) -> OptimisationResult:
    good = [r for r in results if r.status == "optimal"]
    if good:
        return min(good, key=lambda r: _score(problem, r, objective))
    infeasible = [r for r in results if r.status == "infeasible"]
    if len(infeasible) == len(results):
        return infeasible[0]
    return results[0]


def diagnose(layout: NLPLayout, eps: Mapping[str, tuple[float, float]] | None = None
             ) -> InfeasibilityReport:
    """Least-violation (elastic) NLP naming the constraints that cannot all be met.

    Every problem constraint (and ε-bound) gets a non-negative elastic slack on each
    side; IPOPT minimises the sum of slacks while the model's own equalities stay hard.
    Constraints left with a slack above 1e-6 (scaled) are binding; continuous variables
    sitting at a bound at that point are reported as limiting.

    Parameters
    ----------
    layout : NLPLayout
        The NLP of the infeasible problem.
    eps : dict, optional
        ε-bounds in force.

    Returns
    -------
    InfeasibilityReport
    """
    sym = layout.symbolic()
    w, g = sym["w"], sym["g"]
    lbg, ubg = layout.bounds(eps)
    soft = [i for i, r in enumerate(layout.rows)
            if r.kind in ("constraint", "objective")
            and (np.isfinite(lbg[i]) or np.isfinite(ubg[i]))]
    m = len(soft)
    s_lo = ca.SX.sym("s_lo", m)
    s_hi = ca.SX.sym("s_hi", m)
    rows, lo, hi = [], [], []
    hard = [i for i in range(len(layout.rows)) if layout.rows[i].kind in ("equality",
                                                                           "inequality")]
    for i in hard:
        rows.append(g[i])
        lo.append(lbg[i])
        hi.append(ubg[i])
    for j, i in enumerate(soft):
        rows.append(g[i] + s_lo[j] - s_hi[j])
        lo.append(lbg[i])
        hi.append(ubg[i])
    x = ca.vertcat(w, s_lo, s_hi)
    nlp = {"x": x, "f": ca.sum1(s_lo) + ca.sum1(s_hi), "g": ca.vertcat(*rows)}
    solver = ca.nlpsol("headopt_elastic", "ipopt", nlp, IPOPT_OPTIONS)
    w0 = layout.scale(layout.problem.reference_design() | layout.integers)
    x0 = np.concatenate([w0, np.zeros(2 * m)])
    lbx = np.concatenate([np.zeros(layout.n), np.zeros(2 * m)])
    ubx = np.concatenate([np.ones(layout.n), np.full(2 * m, np.inf)])
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=np.array(lo), ubg=np.array(hi))
    xs = np.array(sol["x"]).ravel()
    wopt, slo, shi = np.clip(xs[:layout.n], 0, 1), xs[layout.n:layout.n + m], xs[layout.n + m:]
    gval = np.array(sym["g_fun"](wopt)).ravel()
    binding = []
    for j, i in enumerate(soft):
        miss = max(slo[j], shi[j])
        if miss > 1e-6:
            r = layout.rows[i]
            if r.kind == "constraint":
                c = layout.problem.constraints[r.name]
                output, unit = c.output, c.unit
            else:
                o = layout.problem.objectives[r.name]
                output, unit = o.output, o.unit
            bound = (ubg[i] if shi[j] > slo[j] else lbg[i]) * r.scale
            binding.append({"name": r.name, "output": output, "unit": unit,
                            "best_value": float(gval[i] * r.scale), "bound": float(bound),
                            "shortfall": float(miss * r.scale),
                            "side": "upper" if shi[j] > slo[j] else "lower"})
    limiting = []
    design, _ = layout.unscale(wopt)
    for k, v in enumerate(layout.continuous):
        side = "lower" if wopt[k] < 1e-6 else ("upper" if wopt[k] > 1 - 1e-6 else None)
        if side:
            limiting.append({"name": v.name, "side": side, "value": float(design[v.name]),
                             "unit": v.unit})
    return InfeasibilityReport(binding, limiting, float(np.sum(slo) + np.sum(shi)))
