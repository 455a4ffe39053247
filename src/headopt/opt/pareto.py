"""Multi-objective: the ε-constraint Pareto front of two objectives, warm-started.

The front of ``primary`` (e.g. maximise c_adh) against ``secondary`` (e.g. minimise
the mean cutting load) is traced by solving, for a grid of ε between the secondary's
two anchor values, ``optimise primary subject to secondary <= ε`` (``>=`` for a
maximised secondary). Each solve starts from the previous point's solution and
multipliers (IPOPT warm start); the ε bound is a row bound of the compiled solver, so
nothing is rebuilt. A point that breaks monotonicity (a local optimum of this
non-convex problem) is re-solved from its better neighbour.

The reference head's objective values are placed on the same axes and classified as
dominated by the front, on it, or not dominated.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from headopt.opt.casadi_route import solve_ipopt
from headopt.opt.models import get_model
from headopt.opt.problem import DesignProblem
from headopt.opt.result import OptimisationResult, constraint_reports

__all__ = ["ParetoFront", "pareto_front", "dominates"]

#: relative tolerance for monotonicity and dominance checks on scaled objectives: the
#: solves converge to 1e-9 on scaled rows, the numpy re-evaluation adds ~1e-9.
FRONT_RTOL = 1e-6


@dataclass
class ParetoFront:
    """An ε-constraint front.

    Attributes
    ----------
    primary, secondary : str
        Objective names (primary optimised, secondary bounded by ε).
    points : list of dict
        One per ε: ``eps``, the two objective values [SI], ``status`` and the design.
    results : list of OptimisationResult
        The solves, in ε order.
    reference : dict
        The reference head's objective values, constraint status and its relation to
        the front (``"dominated"``, ``"on_front"`` or ``"not_dominated"``).
    monotone : bool
        Whether the front is monotone (a trade-off) within ``FRONT_RTOL``.
    wall_time_s : float
        Time of the sweep (anchors included).
    """

    primary: str
    secondary: str
    points: list[dict[str, Any]]
    results: list[OptimisationResult]
    reference: dict[str, Any]
    monotone: bool
    wall_time_s: float
    integers: dict[str, float] = field(default_factory=dict)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Secondary and primary values of the optimal points [SI]."""
        ok = [p for p in self.points if p["status"] == "optimal"]
        return (np.array([p[self.secondary] for p in ok]),
                np.array([p[self.primary] for p in ok]))


def dominates(a: Mapping[str, float], b: Mapping[str, float], problem: DesignProblem,
              names: tuple[str, str], rtol: float = FRONT_RTOL) -> bool:
    """True if point ``a`` is at least as good as ``b`` in both objectives (within rtol).

    Parameters
    ----------
    a, b : mapping
        Objective values by name [SI].
    problem : DesignProblem
        Gives each objective's sense and scale.
    names : tuple of str
        The two objectives.
    rtol : float
        Tolerance on scaled values [-].
    """
    for n in names:
        o = problem.objectives[n]
        if o.sign * (a[n] - b[n]) / o.scale > rtol:
            return False
    return True


def _is_monotone(points, problem, primary, secondary) -> list[int]:
    """Indices of points that break the trade-off (primary must not get worse as ε loosens)."""
    ok = [i for i, p in enumerate(points) if p["status"] == "optimal"]
    bad = []
    sp = problem.objectives[primary]
    for a, b in zip(ok[:-1], ok[1:], strict=True):
        # points are ordered from the tightest ε to the loosest
        if sp.sign * (points[b][primary] - points[a][primary]) / sp.scale > FRONT_RTOL:
            bad.append(b)
    return bad


def pareto_front(problem: DesignProblem, n: int = 20, *, primary: str | None = None,
                 secondary: str | None = None, integers: Mapping[str, float] | None = None,
                 starts: int = 4, seed: int = 20261213,
                 options: Mapping[str, Any] | None = None,
                 primary_starts: int = 0) -> ParetoFront:
    """ε-constraint Pareto front of two objectives, warm-started.

    Parameters
    ----------
    problem : DesignProblem
        The problem.
    n : int
        Number of ε values (anchors included).
    primary, secondary : str, optional
        Objective names; default the problem's first two objectives.
    integers : dict, optional
        Fixed values of the integer variables (default: the reference head's).
    starts : int
        Extra random starts for the secondary's anchor (the problem is not convex: the
        head problem has two knife optima); also used for the primary's anchor if its
        warm start fails.
    seed : int
        Root seed of those starts.
    options : dict, optional
        Extra IPOPT options.
    primary_starts : int
        Extra random starts for the primary's anchor as well (default 0: the anchor is
        warm-started from the secondary's, which reached the multi-start optimum on
        every problem measured; the better of the two is kept when > 0).

    Returns
    -------
    ParetoFront
    """
    names = list(problem.objectives)
    primary = primary or names[0]
    secondary = secondary or names[1]
    if integers is None:
        integers = {v.name: v.reference for v in problem.integers}
    t0 = time.perf_counter()
    so = problem.objectives[secondary]
    a_sec = solve_ipopt(problem, objective=secondary, integers=integers, starts=starts,
                        seed=seed + 1, options=options)
    if not a_sec.success:
        raise RuntimeError(f"pareto_front: the {secondary!r} anchor solve failed "
                           f"({a_sec.status}: {a_sec.message})")
    # the primary's anchor (no ε) is the last point of the sweep: warm-started from the
    # secondary's anchor, its neighbour along the front. Multi-starts are kept only when
    # asked for with primary_starts (measured on the head problem: the warm start reaches
    # the multi-start optimum, see tests/unit/opt)
    a_prim = solve_ipopt(problem, objective=primary, integers=integers, warm=a_sec.raw,
                         options=options, diagnose_infeasible=False)
    if primary_starts:
        multi = solve_ipopt(problem, objective=primary, integers=integers,
                            starts=primary_starts, seed=seed, options=options)
        if multi.success and (not a_prim.success or _better(problem, primary, multi, a_prim)):
            a_prim = multi
    if not a_prim.success:
        a_prim = solve_ipopt(problem, objective=primary, integers=integers, starts=starts,
                             seed=seed, options=options)
    if not a_prim.success:
        raise RuntimeError(f"pareto_front: the {primary!r} anchor solve failed "
                           f"({a_prim.status}: {a_prim.message})")
    best_sec = a_sec.objectives[secondary]
    worst_sec = a_prim.objectives[secondary]
    eps_values = np.linspace(best_sec, worst_sec, n)
    results: list[OptimisationResult] = []
    warm = a_sec.raw
    for k, eps in enumerate(eps_values):
        if k == n - 1:  # the primary's own anchor: no ε needed, already solved
            results.append(a_prim)
            break
        bound = (-np.inf, eps) if so.sense == "minimize" else (eps, np.inf)
        res = solve_ipopt(problem, objective=primary, eps={secondary: bound},
                          integers=integers, warm=warm, options=options,
                          diagnose_infeasible=False)
        if not res.success:  # warm start failed: fall back to a cold start
            res = solve_ipopt(problem, objective=primary, eps={secondary: bound},
                              integers=integers, start=a_prim.design, options=options,
                              diagnose_infeasible=False)
        results.append(res)
        if res.success:
            warm = res.raw
    points = [_point(eps, r, primary, secondary) for eps, r in zip(eps_values, results,
                                                                     strict=True)]
    # repair points that are local optima: re-solve from the better neighbour
    for _ in range(2):
        bad = _is_monotone(points, problem, primary, secondary)
        if not bad:
            break
        for i in bad:
            j = i - 1
            eps = eps_values[i]
            bound = (-np.inf, eps) if so.sense == "minimize" else (eps, np.inf)
            for start in (results[j].design, a_prim.design):
                res = solve_ipopt(problem, objective=primary, eps={secondary: bound},
                                  integers=integers, start=start, options=options,
                                  diagnose_infeasible=False)
                if res.success and _better(problem, primary, res, results[i]):
                    results[i] = res
                    points[i] = _point(eps, res, primary, secondary)
    monotone = not _is_monotone(points, problem, primary, secondary)
    reference = _reference(problem, points, primary, secondary)
    return ParetoFront(primary, secondary, points, results, reference, monotone,
                       time.perf_counter() - t0, dict(integers))


def _better(problem, name, new, old) -> bool:
    if old.status != "optimal":
        return True
    o = problem.objectives[name]
    return o.sign * (new.objectives[name] - old.objectives[name]) < 0


def _point(eps, res: OptimisationResult, primary, secondary) -> dict[str, Any]:
    return {"eps": float(eps), primary: res.objectives[primary],
            secondary: res.objectives[secondary], "status": res.status,
            "iterations": res.iterations, "wall_time_s": res.wall_time_s,
            **{f"design.{k}": v for k, v in res.design.items()}}


def _reference(problem: DesignProblem, points, primary, secondary) -> dict[str, Any]:
    model = get_model(problem.model)
    ref = problem.reference_design()
    outputs = model.numeric_outputs(ref, problem.parameters)
    objs = {o.name: outputs[o.output] for o in problem.objectives.values()}
    reports = constraint_reports(problem, outputs)
    violated = [c.name for c in reports if not c.satisfied]
    names = (primary, secondary)
    ok = [p for p in points if p["status"] == "optimal"]
    dominated = any(dominates(p, objs, problem, names) for p in ok)
    strictly = any(dominates(p, objs, problem, names) and not dominates(objs, p, problem, names)
                   for p in ok)
    relation = "dominated" if strictly else ("on_front" if dominated else "not_dominated")
    return {"objectives": objs, "violated_constraints": violated, "relation": relation,
            "design": ref}
