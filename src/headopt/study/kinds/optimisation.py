"""Study kinds ``optimisation`` and ``robust_optimisation``: the optimisation layer.

The design problem, the CasADi/scipy solvers, the Pareto front and the robust variants
are :mod:`headopt.opt`'s; this module hands the study's block to that layer.
"""

from __future__ import annotations

from headopt.study.errors import Problem
from headopt.study.kinds import KindResult, RunContext
from headopt.study.schema import Study
from headopt.study.yamlio import YamlDocument

__all__ = ["requires", "check", "run", "OPT_API"]

#: the public calls of headopt.opt this kind needs
OPT_API = ["headopt.opt:load_design_problem", "headopt.opt:run_design_study"]


def requires(study: Study) -> list[str]:
    """Layer API this kind calls."""
    return list(OPT_API)


def check(study: Study, doc: YamlDocument) -> list[Problem]:
    """The design problem exists."""
    from headopt.opt import available_design_problems

    spec = study.optimisation
    assert spec is not None
    names = available_design_problems()
    if spec.problem not in names:
        from headopt.params import UnknownNameError

        where = ("optimisation", "problem")
        return [Problem(where, str(UnknownNameError("design problem", spec.problem, names)),
                        "a design problem of headopt.opt", doc.line_of(where))]
    return []


def run(study: Study, ctx: RunContext) -> KindResult:
    """Solve the design problem (and its Pareto front / robust variant) with headopt.opt."""
    from headopt.opt import run_design_study

    return run_design_study(study, ctx)
