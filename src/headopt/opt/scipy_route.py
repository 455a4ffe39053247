"""The scipy route: SLSQP / trust-constr on the same NLP, differential evolution.

The NLP is the one of :mod:`headopt.opt.nlp` (same scaled variables, same rows), but
every function value comes from the model evaluated in *numpy* on floats, and the
derivatives from finite differences by default: an independent numeric route that
cross-checks IPOPT's exact-derivative solution. ``jac="exact"`` uses CasADi's
derivatives instead (fast, not independent).

Differential evolution handles the mixed-integer problem directly (scipy's
``integrality``) and objectives that are not smooth (quantiles). Its model is the
*reduced* one: the auxiliaries are solved numerically for each design
(:meth:`headopt.opt.models.Model.numeric_outputs`), so it needs no equality rows.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping

import numpy as np
from scipy import optimize

from headopt.opt.casadi_route import _pick_best, _score, finish_result
from headopt.opt.models import get_model
from headopt.opt.nlp import NLPLayout
from headopt.opt.problem import DesignProblem
from headopt.opt.result import KKTResiduals, OptimisationResult

__all__ = ["solve_scipy", "solve_differential_evolution"]


def _kkt_least_squares(layout: NLPLayout, w: np.ndarray, weights: np.ndarray,
                       lbg: np.ndarray, ubg: np.ndarray, tol: float = 1e-6
                       ) -> tuple[KKTResiduals, np.ndarray]:
    """KKT residuals at a point from least-squares multipliers of the active set."""
    sym = layout.derivatives()
    grad = np.array(sym["grad_f"](w, weights)).ravel()
    jac = np.array(sym["jac_g"](w))
    g = np.array(sym["g_fun"](w)).ravel()
    cols, signs = [], []
    for i in range(len(g)):
        if np.isfinite(ubg[i]) and g[i] >= ubg[i] - tol:
            cols.append(jac[i])
            signs.append(1.0)
        elif np.isfinite(lbg[i]) and g[i] <= lbg[i] + tol:
            cols.append(-jac[i])
            signs.append(-1.0)
        else:
            cols.append(None)
            signs.append(0.0)
    active = [i for i, c in enumerate(cols) if c is not None]
    eq = {i for i in active if lbg[i] == ubg[i]}
    bound_cols = []
    for k in range(layout.n):
        if w[k] >= 1 - tol:
            bound_cols.append((k, 1.0))
        elif w[k] <= tol:
            bound_cols.append((k, -1.0))
    mat = [cols[i] for i in active] + [s * np.eye(layout.n)[k] for k, s in bound_cols]
    lam_g = np.zeros(len(g))
    lam_x = np.zeros(layout.n)
    if mat:
        a = np.array(mat).T
        # ∇f + Σ μ_i a_i = 0 with μ >= 0 (inequalities), free sign for equalities
        lo = [(-np.inf if i in eq else 0.0) for i in active] + [0.0] * len(bound_cols)
        res = optimize.lsq_linear(a, -grad, bounds=(lo, np.inf))
        mu = res.x
        for j, i in enumerate(active):
            lam_g[i] = mu[j] * signs[i]
        for j, (k, s) in enumerate(bound_cols):
            lam_x[k] = mu[len(active) + j] * s
    stat = grad + jac.T @ lam_g + lam_x
    viol = np.maximum(np.maximum(lbg - g, g - ubg), 0.0)
    viol = np.where(np.isfinite(viol), viol, 0.0)
    slack = np.where(lam_g > 0, ubg - g, g - lbg)
    slack = np.where(np.isfinite(slack), slack, 0.0)
    comp = np.abs(lam_g * slack)
    return (KKTResiduals(float(np.max(np.abs(stat))), float(np.max(viol, initial=0.0)),
                         float(np.max(comp, initial=0.0))), lam_g)


def _solve_scipy_one(problem: DesignProblem, integers: Mapping[str, float], method: str,
                     objective, eps, start, jac: str, tol: float, maxiter: int
                     ) -> OptimisationResult:
    layout = NLPLayout(problem, integers)
    weights = layout.weights(objective)
    lbg, ubg = layout.bounds(eps)
    counter = {"g": 0}
    cache: dict[bytes, np.ndarray] = {}

    def gvec(w):
        key = np.asarray(w, dtype=float).tobytes()
        if key not in cache:
            counter["g"] += 1
            if len(cache) > 64:
                cache.clear()
            cache[key] = layout.g_numeric(w)
        return cache[key]

    def fun(w):
        return layout.f_from_g(gvec(w), weights)

    eq_idx = [i for i in range(len(lbg)) if lbg[i] == ubg[i]]
    lo_idx = [i for i in range(len(lbg)) if np.isfinite(lbg[i]) and lbg[i] != ubg[i]]
    hi_idx = [i for i in range(len(lbg)) if np.isfinite(ubg[i]) and lbg[i] != ubg[i]]

    def ineq(w):
        g = gvec(w)
        return np.concatenate([g[lo_idx] - lbg[lo_idx], ubg[hi_idx] - g[hi_idx]])

    def eq(w):
        g = gvec(w)
        return g[eq_idx] - lbg[eq_idx]

    jac_f: Callable | str | None = None
    jac_ineq = jac_eq = None
    if jac == "exact":
        sym = layout.derivatives()

        def jac_f(w):
            return np.array(sym["grad_f"](w, weights)).ravel()

        def _jg(w):
            return np.array(sym["jac_g"](w))

        def jac_ineq(w):
            j = _jg(w)
            return np.vstack([j[lo_idx], -j[hi_idx]])

        def jac_eq(w):
            return _jg(w)[eq_idx]

    w0 = layout.scale(dict(start or problem.reference_design()) | layout.integers)
    history: list[dict[str, float]] = []

    def callback(*args):
        wk = args[0]
        history.append({"iteration": len(history), "objective": fun(wk),
                        "primal_infeasibility": float(np.max(
                            np.concatenate([-np.minimum(ineq(wk), 0.0), np.abs(eq(wk)),
                                            [0.0]])))})

    bounds = optimize.Bounds(np.zeros(layout.n), np.ones(layout.n))
    t0 = time.perf_counter()
    if method == "slsqp":
        cons = []
        if lo_idx or hi_idx:
            cons.append({"type": "ineq", "fun": ineq, **({"jac": jac_ineq} if jac_ineq else {})})
        if eq_idx:
            cons.append({"type": "eq", "fun": eq, **({"jac": jac_eq} if jac_eq else {})})
        res = optimize.minimize(fun, w0, method="SLSQP", jac=jac_f, bounds=bounds,
                                constraints=cons, tol=tol, callback=callback,
                                options={"maxiter": maxiter})
    elif method == "trust-constr":
        cons = []
        n_ineq = len(lo_idx) + len(hi_idx)
        if n_ineq:
            cons.append(optimize.NonlinearConstraint(ineq, 0.0, np.inf,
                                                     jac=jac_ineq or "2-point"))
        if eq_idx:
            cons.append(optimize.NonlinearConstraint(eq, 0.0, 0.0, jac=jac_eq or "2-point"))
        with warnings.catch_warnings():
            # BFGS updates on linear rows and rank-deficient active sets are expected
            # here (bounds as rows, degenerate vertices); scipy says so by a UserWarning
            warnings.filterwarnings("ignore", message="delta_grad == 0.0")
            warnings.filterwarnings("ignore", message="Singular Jacobian matrix")
            res = optimize.minimize(fun, w0, method="trust-constr", jac=jac_f or "2-point",
                                    hess=optimize.BFGS(), bounds=bounds, constraints=cons,
                                    options={"maxiter": maxiter, "gtol": tol,
                                             "xtol": tol * 1e-2},
                                    callback=lambda xk, state: callback(xk))
    else:
        raise ValueError(f"method: unknown scipy method {method!r}; expected 'slsqp' or "
                         "'trust-constr'")
    wall = time.perf_counter() - t0
    w = np.clip(res.x, 0.0, 1.0)
    kkt, lam_g = _kkt_least_squares(layout, w, weights, lbg, ubg)
    g = gvec(w)
    primal = float(np.max(np.maximum(np.maximum(lbg - g, g - ubg), 0.0), initial=0.0))
    ok = bool(res.success) and primal < 1e-6
    message = str(res.message)
    result = finish_result(layout, method, w, ok, message, int(getattr(res, "nit", 0)),
                           {"nlp_g": counter["g"], "nfev": int(getattr(res, "nfev", 0))},
                           wall, history, kkt, lam_g,
                           {"w": w, "integers": dict(layout.integers)})
    if not res.success and primal > 1e-6 and "infeasible" in message.lower():
        result.status = "infeasible"
    return result


def solve_scipy(problem: DesignProblem, *, method: str = "slsqp",
                objective: str | Mapping[str, float] | None = None,
                eps: Mapping[str, tuple[float, float]] | None = None,
                start: Mapping[str, float] | None = None,
                integers: Mapping[str, float] | None = None, jac: str = "2-point",
                tol: float = 1e-10, maxiter: int = 500) -> OptimisationResult:
    """Solve a design problem with scipy (SLSQP or trust-constr), enumerating integers.

    Parameters
    ----------
    problem : DesignProblem
        The problem.
    method : {"slsqp", "trust-constr"}
        scipy method.
    objective, eps, start, integers
        As in :func:`headopt.opt.casadi_route.solve_ipopt`.
    jac : {"2-point", "exact"}
        Finite differences on numpy evaluations (independent route) or CasADi's exact
        derivatives.
    tol : float
        Solver tolerance on the scaled problem [-].
    maxiter : int
        Iteration limit.

    Returns
    -------
    OptimisationResult
    """
    if jac not in ("2-point", "exact"):
        raise ValueError(f"jac: expected '2-point' or 'exact', got {jac!r}")
    combos = [dict(integers)] if integers is not None else problem.integer_combinations()
    results = [_solve_scipy_one(problem, c, method, objective, eps, start, jac, tol, maxiter)
               for c in combos]
    best = _pick_best(problem, results, objective)
    if len(combos) > 1:
        best.enumeration = [{**r.raw["integers"], "status": r.status,
                             "objective": _score(problem, r, objective)} for r in results]
    return best


def solve_differential_evolution(problem: DesignProblem, *,
                                 objective: str | Mapping[str, float] | None = None,
                                 seed: int = 20261213, maxiter: int = 200, popsize: int = 20,
                                 tol: float = 1e-8, polish: bool = True,
                                 statistic: Callable[[Mapping[str, float]], float] | None = None
                                 ) -> OptimisationResult:
    """Mixed-integer solve by scipy differential evolution on the reduced model.

    Integer variables are handled by scipy's ``integrality`` over the index of their
    allowed values; constraints by ``NonlinearConstraint`` on numpy re-evaluations.
    A model with a ``batch_outputs(designs, params)`` method (the harvester head) is
    evaluated a whole generation at a time (scipy's ``vectorized=True`` with deferred
    updating): 40 generations of the head problem took 1.3 s against 165 s one design
    at a time.

    Parameters
    ----------
    problem : DesignProblem
        The problem.
    objective : str or dict, optional
        Objective name or weights (default: the first objective).
    seed : int
        Root seed of the evolution (recorded in the result's ``raw``).
    maxiter, popsize, tol : int, int, float
        Differential-evolution settings.
    polish : bool
        Polish the best member with a local solver: SLSQP on the NLP with the chosen
        integers fixed (batch models; kept if it improves on the best member), else
        scipy's own trust-constr polish.
    statistic : callable, optional
        A replacement objective ``statistic(design) -> float`` (minimised), for
        objectives that are not smooth such as a quantile over scenarios.

    Returns
    -------
    OptimisationResult
    """
    model = get_model(problem.model)
    names = list(problem.variables)
    vars_ = list(problem.variables.values())
    lower = np.array([0.0 if v.integer else v.lower for v in vars_])
    upper = np.array([len(v.choices()) - 1.0 if v.integer else v.upper for v in vars_])
    integrality = np.array([v.integer for v in vars_])
    layout0 = NLPLayout(problem, {v.name: v.reference for v in problem.integers})
    ev = _Evaluations(problem, model, layout0.weights(objective), statistic)
    cons = ev.cons
    constraints = []
    if cons:
        constraints.append(optimize.NonlinearConstraint(
            ev.cvec, np.array([c.lower / c.scale for c in cons]),
            np.array([c.upper / c.scale for c in cons])))
    t0 = time.perf_counter()
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    vector = {"vectorized": True, "updating": "deferred"} if ev.batch is not None else {}
    # with a batch model, polish by SLSQP on the NLP with the integers DE chose (numpy
    # evaluations and finite differences, like solve_scipy): scipy's trust-constr
    # polish on the 13-variable head problem ran out of its 1000 iterations (~270 s)
    slsqp_polish = polish and ev.batch is not None
    res = optimize.differential_evolution(ev.fun, list(zip(lower, upper, strict=True)),
                                          constraints=constraints, integrality=integrality,
                                          seed=rng, maxiter=maxiter, popsize=popsize, tol=tol,
                                          polish=polish and not slsqp_polish, **vector)
    wall = time.perf_counter() - t0
    design = ev.design_of(res.x)
    ints = {v.name: design[v.name] for v in problem.integers}
    layout = NLPLayout(problem, ints)
    w = layout.scale({k: design[k] for k in names})
    out = finish_result(layout, "differential_evolution", w, bool(res.success),
                        str(res.message), int(res.nit), {"model": ev.count}, wall, [],
                        None, None, {"seed": seed, "integers": ints})
    if slsqp_polish:
        out = _polished(problem, objective, out, res, design, ints, seed, ev.count)
        out.wall_time_s = time.perf_counter() - t0
    return out


class _Evaluations:
    """The objective and constraint functions differential evolution calls.

    One design at a time through ``model.numeric_outputs`` (a small cache of recent
    designs), or a whole generation at a time through ``model.batch_outputs`` when the
    model has it and no ``statistic`` replaces the objective. ``count`` is the number of
    designs the model evaluated.
    """

    def __init__(self, problem: DesignProblem, model, weights,
                 statistic: Callable[[Mapping[str, float]], float] | None) -> None:
        self.problem, self.model, self.weights, self.statistic = problem, model, weights, \
            statistic
        self.vars_ = list(problem.variables.values())
        self.objs = list(problem.objectives.values())
        self.cons = list(problem.constraints.values())
        self.count = 0
        self.cache: dict[bytes, dict[str, float]] = {}
        self.batch = getattr(model, "batch_outputs", None) if statistic is None else None
        self.choices = [np.asarray(v.choices(), dtype=float) if v.integer else None
                        for v in self.vars_]
        self.last: dict[str, object] = {"key": None, "out": None}

    def design_of(self, z) -> dict[str, float]:
        """The design of one member ``z`` (integers by the index of their value)."""
        d = {}
        for i, v in enumerate(self.vars_):
            d[v.name] = v.choices()[int(round(z[i]))] if v.integer else float(z[i])
        return d

    def outputs_of(self, z) -> dict[str, float]:
        """The model outputs of one member (NaN where the laws reject the design)."""
        key = np.asarray(z, dtype=float).tobytes()
        if key not in self.cache:
            self.count += 1
            if len(self.cache) > 256:
                self.cache.clear()
            try:
                self.cache[key] = self.model.numeric_outputs(self.design_of(z),
                                                             self.problem.parameters)
            except ValueError:  # the laws reject this design: it counts as infeasible
                self.cache[key] = {name: float("nan") for name in self.model.outputs}
        return self.cache[key]

    def batch_of(self, z):
        """Outputs of the columns of z (N, S) in one vectorised model call."""
        key = (z.shape, z.tobytes())
        if self.last["key"] != key:
            self.count += z.shape[1]
            designs = {}
            for i, v in enumerate(self.vars_):
                if v.integer:
                    idx = np.clip(np.rint(z[i]).astype(int), 0, len(self.choices[i]) - 1)
                    designs[v.name] = self.choices[i][idx]
                else:
                    designs[v.name] = z[i]
            try:
                out = self.batch(designs, self.problem.parameters)
            except ValueError:  # a design the laws reject (e.g. polish steps out of
                # bounds): evaluate one by one, the rejected ones count as infeasible
                cols = []
                for j in range(z.shape[1]):
                    try:
                        cols.append(self.batch({k: v[j:j + 1] for k, v in designs.items()},
                                               self.problem.parameters))
                    except ValueError:
                        cols.append({name: np.full(1, np.nan)
                                     for name in self.model.outputs})
                out = {name: np.concatenate([c[name] for c in cols])
                       for name in self.model.outputs}
            self.last["key"], self.last["out"] = key, out
        return self.last["out"]

    def fun(self, z):
        """The weighted objective (1e30 where the model gives no finite value)."""
        weights, objs = self.weights, self.objs
        if self.statistic is not None:
            return float(self.statistic(self.design_of(z)))
        if self.batch is not None:
            z2 = np.asarray(z, dtype=float).reshape(len(self.vars_), -1)
            if z2.shape[1] == 0:  # scipy evaluates only the feasible members
                return np.zeros(0)
            out = self.batch_of(z2)
            val = sum(weights[k] * o.sign * out[o.output] / o.scale for k, o in enumerate(objs))
            val = np.where(np.isfinite(val), val, 1e30)
            return float(val[0]) if np.ndim(z) == 1 else val
        out = self.outputs_of(z)
        val = sum(weights[k] * o.sign * out[o.output] / o.scale for k, o in enumerate(objs))
        return float(val) if np.isfinite(val) else 1e30

    def cvec(self, z):
        """The scaled constraint outputs (1e30 where the model gives no finite value)."""
        cons = self.cons
        if self.batch is not None:
            z2 = np.asarray(z, dtype=float).reshape(len(self.vars_), -1)
            if z2.shape[1] == 0:
                return np.zeros((len(cons), 0))
            out = self.batch_of(z2)
            vals = np.array([out[c.output] / c.scale for c in cons])
            vals = np.where(np.isfinite(vals), vals, 1e30)
            return vals[:, 0] if np.ndim(z) == 1 else vals
        out = self.outputs_of(z)
        vals = np.array([out[c.output] / c.scale for c in cons])
        # a rejected design violates every constraint by far
        return np.where(np.isfinite(vals), vals, 1e30)


def _polished(problem: DesignProblem, objective, out: OptimisationResult, res, design,
              ints, seed: int, count: int) -> OptimisationResult:
    """Differential evolution's best member polished by SLSQP with its integers fixed.

    The polished result is kept if SLSQP certified it, or if it is feasible and better
    than the best member (then it keeps SLSQP's status and message); else ``out``.
    """
    names = list(problem.variables)
    # tol 1e-9: below it SLSQP's finite-difference line search tends to stop with
    # "positive directional derivative" at an already converged point
    local = solve_scipy(problem, method="slsqp", objective=objective,
                        start={k: design[k] for k in names}, integers=ints, tol=1e-9,
                        maxiter=200)
    feasible = all(np.isfinite(v) for v in local.outputs.values()) and all(
        c.satisfied for c in local.constraints)
    if feasible and (
            out.status != "optimal"
            or _score(problem, local, objective) <= _score(problem, out, objective)):
        local.method = "differential_evolution"
        local.message = f"differential evolution ({res.message}) polished by SLSQP: " \
                        f"{local.message}"
        local.evaluations = {"model": count,
                             **{f"polish_{k}": v for k, v in local.evaluations.items()}}
        local.raw = dict(local.raw) | {"seed": seed, "unpolished_design": design,
                                       "unpolished_objectives": dict(out.objectives)}
        local.iterations = int(res.nit)
        return local
    return out
