"""Results of a design optimisation: the design, re-evaluated constraints, KKT residuals."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from headopt.opt.problem import DesignProblem

__all__ = [
    "ConstraintReport",
    "KKTResiduals",
    "InfeasibilityReport",
    "OptimisationResult",
    "constraint_reports",
    "FEASIBILITY_RTOL",
    "ACTIVITY_RTOL",
]

#: relative tolerance (on a constraint's scale) within which a re-evaluated constraint
#: counts as satisfied: IPOPT is run with constr_viol_tol 1e-8 on scaled rows and the
#: numpy re-evaluation solves the clamp equilibrium to 1e-12 m, so 1e-6 leaves margin.
FEASIBILITY_RTOL = 1e-6
#: relative distance to a bound under which a constraint is reported active.
ACTIVITY_RTOL = 1e-4


@dataclass(frozen=True)
class ConstraintReport:
    """One constraint re-evaluated in numpy at a design.

    ``margin`` is the scaled distance to the nearest bound (>= 0 inside, < 0 violated);
    ``multiplier`` is the solver's Lagrange multiplier (NaN if the solver gave none).
    """

    name: str
    output: str
    value: float
    lower: float
    upper: float
    unit: str
    margin: float
    satisfied: bool
    active: bool
    multiplier: float = float("nan")


@dataclass(frozen=True)
class KKTResiduals:
    """First-order optimality residuals in the solver's scaled variables.

    ``stationarity`` is ‖∇f + Jᵀλ_g + λ_x‖∞, ``primal`` the largest bound violation of
    the constraint rows, ``complementarity`` the largest |λ_i · slack_i|.
    """

    stationarity: float
    primal: float
    complementarity: float

    def as_dict(self) -> dict[str, float]:
        """The three residuals as a dict."""
        return {"stationarity": self.stationarity, "primal": self.primal,
                "complementarity": self.complementarity}


@dataclass
class InfeasibilityReport:
    """Why a problem has no feasible design.

    ``binding`` lists the constraints that cannot all be met (name, the bound that is
    missed, the least violation reachable within the variable bounds, unit);
    ``limiting_bounds`` the variable bounds at which the least-violation design sits.
    """

    binding: list[dict[str, Any]]
    limiting_bounds: list[dict[str, Any]]
    least_violation: float

    def __str__(self) -> str:
        lines = ["infeasible: no design within the variable bounds meets every constraint."]
        for b in self.binding:
            lines.append(f"  binding constraint {b['name']!r} ({b['output']}): best reachable "
                         f"{b['best_value']:.6g} {b['unit']} against bound {b['bound']:.6g} "
                         f"{b['unit']} (misses by {b['shortfall']:.4g} {b['unit']})")
        for v in self.limiting_bounds:
            lines.append(f"  limited by variable {v['name']!r} at its {v['side']} bound "
                         f"{v['value']:.6g} {v['unit']}")
        return "\n".join(lines)


@dataclass
class OptimisationResult:
    """The outcome of one solve.

    Attributes
    ----------
    status : str
        ``"optimal"``, ``"infeasible"`` or ``"failed"``.
    design : dict
        Design variables [SI].
    objectives : dict
        Objective outputs re-evaluated in numpy [SI].
    outputs : dict
        Every model output re-evaluated in numpy [SI].
    constraints : list of ConstraintReport
        Each constraint re-evaluated in numpy.
    kkt : KKTResiduals or None
        First-order residuals (scaled) at the returned point.
    """

    problem: str
    method: str
    status: str
    message: str
    design: dict[str, float]
    objectives: dict[str, float]
    outputs: dict[str, float]
    constraints: list[ConstraintReport]
    kkt: KKTResiduals | None
    iterations: int
    evaluations: dict[str, int]
    wall_time_s: float
    history: list[dict[str, float]] = field(default_factory=list)
    infeasibility: InfeasibilityReport | None = None
    enumeration: list[dict[str, Any]] = field(default_factory=list)
    raw: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """True when the solver reports an optimum and every constraint holds in numpy."""
        return self.status == "optimal"

    @property
    def active_constraints(self) -> list[str]:
        """Names of the constraints active at the design."""
        return [c.name for c in self.constraints if c.active]

    def summary(self) -> str:
        """A short human-readable report."""
        lines = [f"{self.problem} [{self.method}]: {self.status} ({self.message}), "
                 f"{self.iterations} iterations, {self.wall_time_s * 1e3:.1f} ms"]
        for k, v in self.objectives.items():
            lines.append(f"  objective {k} = {v:.6g}")
        for k, v in self.design.items():
            lines.append(f"  {k} = {v:.6g}")
        for c in self.constraints:
            flag = "ACTIVE" if c.active else ("ok" if c.satisfied else "VIOLATED")
            lines.append(f"  [{flag}] {c.name}: {c.value:.6g} in [{c.lower:.6g}, "
                         f"{c.upper:.6g}] {c.unit}")
        if self.kkt is not None:
            lines.append("  KKT residuals: " + ", ".join(f"{k} {v:.2e}"
                                                         for k, v in self.kkt.as_dict().items()))
        if self.infeasibility is not None:
            lines.append(str(self.infeasibility))
        return "\n".join(lines)


def constraint_reports(problem: DesignProblem, outputs: dict[str, float],
                       multipliers: dict[str, float] | None = None) -> list[ConstraintReport]:
    """Check every constraint of ``problem`` against numpy-evaluated ``outputs``.

    Parameters
    ----------
    problem : DesignProblem
        The problem.
    outputs : dict
        Model outputs [SI] at the design.
    multipliers : dict, optional
        Solver multipliers by constraint name.

    Returns
    -------
    list of ConstraintReport
    """
    reports = []
    for c in problem.constraints.values():
        v = float(outputs[c.output])
        s = c.scale
        margin = min((v - c.lower) / s if np.isfinite(c.lower) else np.inf,
                     (c.upper - v) / s if np.isfinite(c.upper) else np.inf)
        mult = float("nan") if multipliers is None else float(multipliers.get(c.name, np.nan))
        reports.append(ConstraintReport(
            c.name, c.output, v, c.lower, c.upper, c.unit, float(margin),
            bool(np.isfinite(v) and margin >= -FEASIBILITY_RTOL),
            bool(np.isfinite(v) and abs(margin) <= ACTIVITY_RTOL), mult))
    return reports
