"""The generic NLP shared by the CasADi (IPOPT) and scipy routes.

Decision vector ``w``: every continuous design variable and every model auxiliary,
each mapped affinely onto [0, 1] by its bounds (``x = lower + (upper - lower)·w``), so
that IPOPT, which never leaves variable bounds, keeps every square root and arcsine of
the laws inside its domain (LIBRARY-NOTES: trial points may violate general
constraints but never bounds). Integer variables are fixed per build (the laws use
counts such as the number of spike rows as array sizes, so no continuous relaxation
exists; they are enumerated).

Rows of ``g`` (all dimensionless):

1. model equalities (= 0), e.g. the clamp equilibrium F_s - σ⊥·ΣA_t(h0);
2. model inequalities (<= 0), e.g. epigraph rows of a peak force;
3. the problem's constraints, each divided by its scale;
4. every objective divided by its scale, unbounded unless an ε-constraint bounds it.

The objective is ``Σ_k weight_k · sign_k · objective_k / scale_k`` with the weights a
parameter of the compiled solver, so a Pareto sweep never rebuilds anything.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from headopt.opt.models import AuxiliaryVariable, Model, get_model
from headopt.opt.problem import DesignProblem, DesignProblemError, _unknown

__all__ = ["RowInfo", "NLPLayout"]


@dataclass(frozen=True)
class RowInfo:
    """One row of the constraint vector ``g``."""

    kind: str  # "equality" | "inequality" | "constraint" | "objective"
    name: str
    lower: float
    upper: float
    scale: float


class NLPLayout:
    """The scaled NLP of one design problem with its integer variables fixed.

    Parameters
    ----------
    problem : DesignProblem
        The problem.
    integers : dict
        Values of the integer variables for this build.
    """

    def __init__(self, problem: DesignProblem, integers: Mapping[str, float] | None = None
                 ) -> None:
        self.problem = problem
        self.model: Model = get_model(problem.model)
        self.integers = {k: float(v) for k, v in (integers or {}).items()}
        missing = [v.name for v in problem.integers if v.name not in self.integers]
        if missing:
            raise ValueError(f"integers: values needed for integer variables {missing}")
        self.continuous = problem.continuous
        ref = problem.reference_design()
        ref.update(self.integers)
        self.aux: list[AuxiliaryVariable] = self.model.auxiliaries(ref, problem.parameters)
        self.names = [v.name for v in self.continuous] + [a.name for a in self.aux]
        self.lower = np.array([v.lower for v in self.continuous] + [a.lower for a in self.aux])
        self.upper = np.array([v.upper for v in self.continuous] + [a.upper for a in self.aux])
        self.n_design = len(self.continuous)
        self.n = len(self.names)
        self.objective_names = list(problem.objectives)
        self._symbolic: dict[str, Any] | None = None
        self.rows: list[RowInfo] = []
        self._build_rows()

    # -- mapping between scaled w and SI values ---------------------------------------
    def unscale(self, w):
        """Design dict and auxiliary dict [SI] from a scaled vector (numpy or SX)."""
        x = self.lower + (self.upper - self.lower) * w if not isinstance(w, ca.SX) else None
        if x is None:
            x = [self.lower[i] + (self.upper[i] - self.lower[i]) * w[i] for i in range(self.n)]
        design = dict(self.integers)
        for i, v in enumerate(self.continuous):
            design[v.name] = x[i]
        aux = {a.name: x[self.n_design + j] for j, a in enumerate(self.aux)}
        return design, aux

    def scale(self, design: Mapping[str, float], aux: Mapping[str, float] | None = None
              ) -> np.ndarray:
        """Scaled vector from a design [SI] (auxiliaries from the model if not given)."""
        if aux is None:
            full = dict(design)
            full.update(self.integers)
            aux = self.model.initial_auxiliaries(full, self.problem.parameters)
        x = np.array([float(design[v.name]) for v in self.continuous]
                     + [float(aux[a.name]) for a in self.aux])
        span = self.upper - self.lower
        return np.clip((x - self.lower) / span, 0.0, 1.0)

    # -- rows -----------------------------------------------------------------------------
    def _rows_from(self, ev) -> list[Any]:
        p = self.problem
        vals = list(ev.equalities) + list(ev.inequalities)
        vals += [ev.outputs[c.output] / c.scale for c in p.constraints.values()]
        vals += [ev.outputs[o.output] / o.scale for o in p.objectives.values()]
        return vals

    def _build_rows(self) -> None:
        w0 = self.scale(self.problem.reference_design() | self.integers)
        design, aux = self.unscale(w0)
        ev = self.model.evaluate(design, aux, self.problem.parameters)
        rows = [RowInfo("equality", f"equality[{i}]", 0.0, 0.0, 1.0)
                for i in range(len(ev.equalities))]
        rows += [RowInfo("inequality", f"inequality[{i}]", -np.inf, 0.0, 1.0)
                 for i in range(len(ev.inequalities))]
        rows += [RowInfo("constraint", c.name, c.lower / c.scale, c.upper / c.scale, c.scale)
                 for c in self.problem.constraints.values()]
        rows += [RowInfo("objective", o.name, -np.inf, np.inf, o.scale)
                 for o in self.problem.objectives.values()]
        self.rows = rows
        self.n_model_rows = len(ev.equalities) + len(ev.inequalities)

    def row_index(self, kind: str, name: str) -> int:
        """Index in ``g`` of the row of the given kind and name."""
        for i, r in enumerate(self.rows):
            if r.kind == kind and r.name == name:
                return i
        raise KeyError(f"no {kind} row {name!r}")

    def bounds(self, eps: Mapping[str, tuple[float, float]] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)``; ``eps`` bounds objectives by name [SI] (ε-constraints)."""
        lbg = np.array([r.lower for r in self.rows], dtype=float)
        ubg = np.array([r.upper for r in self.rows], dtype=float)
        for name, (lo, hi) in (eps or {}).items():
            i = self.row_index("objective", name)
            lbg[i] = lo / self.rows[i].scale
            ubg[i] = hi / self.rows[i].scale
        return lbg, ubg

    def weights(self, objective: str | Mapping[str, float] | None) -> np.ndarray:
        """Weight vector over objectives (a name → weight 1 on it; None → the first)."""
        if objective is None:
            objective = self.objective_names[0]
        if isinstance(objective, str):
            objective = {objective: 1.0}
        w = np.zeros(len(self.objective_names))
        for name, value in objective.items():
            if name not in self.objective_names:
                raise DesignProblemError(_unknown("objective", name, self.objective_names))
            w[self.objective_names.index(name)] = value
        return w

    def signs(self) -> np.ndarray:
        """Sign of each objective (+1 minimise, -1 maximise)."""
        return np.array([o.sign for o in self.problem.objectives.values()])

    # -- numpy evaluation (the scipy route) -------------------------------------------------
    def g_numeric(self, w: np.ndarray) -> np.ndarray:
        """All rows of ``g`` in numpy, through the model evaluated on floats."""
        design, aux = self.unscale(np.asarray(w, dtype=float))
        ev = self.model.evaluate(design, aux, self.problem.parameters)
        return np.array([float(np.asarray(v)) for v in self._rows_from(ev)])

    def f_from_g(self, g: np.ndarray, weights: np.ndarray) -> float:
        """Objective value from the objective rows of ``g``."""
        k = len(self.objective_names)
        return float(np.sum(weights * self.signs() * g[-k:]))

    # -- symbolic -------------------------------------------------------------------------
    def symbolic(self) -> dict[str, Any]:
        """SX expressions and functions of the NLP (built once, cached)."""
        if self._symbolic is None:
            w = ca.SX.sym("w", self.n)
            p = ca.SX.sym("weights", len(self.objective_names))
            design, aux = self.unscale(w)
            params = self.model.symbolic_parameters(self.problem, self.integers)
            ev = self.model.evaluate(design, aux, params)
            # common subexpressions merged (the laws recompute e.g. the knife's
            # wedge terms for every branch and penetration): measured -25 % nodes and
            # time in the exact Hessian and -30 % in the Jacobian, values unchanged
            g = ca.cse(ca.vertcat(*[ca.SX(v) for v in self._rows_from(ev)]))
            k = len(self.objective_names)
            f = ca.dot(p * ca.DM(self.signs()), g[g.shape[0] - k:])
            self._symbolic = {
                "w": w, "p": p, "g": g, "f": f,
                "g_fun": ca.Function("g", [w], [g]),
                "f_fun": ca.Function("f", [w, p], [f]),
            }
        return self._symbolic

    def derivatives(self) -> dict[str, Any]:
        """Gradient of f and Jacobian of g as CasADi functions (built on first use)."""
        sym = self.symbolic()
        if "grad_f" not in sym:
            w, p, f, g = sym["w"], sym["p"], sym["f"], sym["g"]
            sym["grad_f"] = ca.Function("grad_f", [w, p], [ca.gradient(f, w)])
            sym["jac_g"] = ca.Function("jac_g", [w], [ca.jacobian(g, w)])
        return self._symbolic
