"""Design optimisation: design problems as data, CasADi (IPOPT) and scipy routes.

Public API (see the "Optimisation" section of ``docs/ARCHITECTURE.md``)::

    problem = load_design_problem("harvester_head")
    result = solve(problem, method="ipopt")          # or "slsqp", "trust-constr", "de"
    front = pareto_front(problem, n=20)

The study kinds ``optimisation`` / ``robust_optimisation`` that call this layer live in
:mod:`headopt.study.kinds.optimisation` (layers import downward only).
"""

from headopt.opt.api import solve
from headopt.opt.casadi_route import diagnose, kkt_residuals, solve_ipopt
from headopt.opt.head_model import HeadDesignModel
from headopt.opt.models import Model, get_model, model_names, register_model
from headopt.opt.pareto import ParetoFront, pareto_front
from headopt.opt.problem import (
    DesignConstraint,
    DesignObjective,
    DesignProblem,
    DesignProblemError,
    DesignVariable,
    available_design_problems,
    load_design_problem,
    problem_from_dict,
)
from headopt.opt.result import (
    ConstraintReport,
    InfeasibilityReport,
    KKTResiduals,
    OptimisationResult,
)
from headopt.opt.robust import (
    RobustResult,
    Scenarios,
    check_chance_constraint,
    robust_solve,
    sample_scenarios,
    scenario_outputs,
)
from headopt.opt.scipy_route import solve_differential_evolution, solve_scipy
from headopt.opt.verify import Verification, design_head, verify

# The shipped models: the two benchmarks are registered where they are defined
# (headopt.opt.models); the head model, which builds on that module, is registered here.
register_model("harvester_head", HeadDesignModel)

__all__ = [
    "ConstraintReport",
    "DesignConstraint",
    "DesignObjective",
    "DesignProblem",
    "DesignProblemError",
    "DesignVariable",
    "HeadDesignModel",
    "InfeasibilityReport",
    "KKTResiduals",
    "Model",
    "OptimisationResult",
    "ParetoFront",
    "RobustResult",
    "Scenarios",
    "Verification",
    "check_chance_constraint",
    "design_head",
    "pareto_front",
    "robust_solve",
    "sample_scenarios",
    "scenario_outputs",
    "verify",
    "available_design_problems",
    "diagnose",
    "get_model",
    "kkt_residuals",
    "load_design_problem",
    "model_names",
    "problem_from_dict",
    "register_model",
    "solve",
    "solve_differential_evolution",
    "solve_ipopt",
    "solve_scipy",
]
