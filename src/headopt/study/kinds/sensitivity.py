"""Study kinds ``monte_carlo``, ``sobol`` and ``morris``: the UQ layer's analyses.

The sampling, evaluation (joblib / dask), results store (resume) and the analyses are
:mod:`headopt.uq`'s; this module maps the study's uncertain inputs, sampler and model onto
that layer's public calls and turns its results into report tables and figures.
"""

from __future__ import annotations

from headopt.study.errors import Problem
from headopt.study.kinds import KindResult, RunContext
from headopt.study.schema import Study
from headopt.study.yamlio import YamlDocument

__all__ = ["requires", "check", "run", "UQ_API"]

#: the public calls of headopt.uq this kind needs (see docs/ARCHITECTURE.md, "UQ")
UQ_API = ["headopt.uq:InputSpace", "headopt.uq:ResultStore", "headopt.uq:run_analysis"]


def requires(study: Study) -> list[str]:
    """Layer API this kind calls."""
    return list(UQ_API)


def check(study: Study, doc: YamlDocument) -> list[Problem]:
    """Checks that need the UQ layer: model name, input names and units, sampler."""
    from headopt.uq import check_analysis  # part of UQ_API once the layer is built

    return list(check_analysis(study, doc))


def run(study: Study, ctx: RunContext) -> KindResult:
    """Run the analysis through the UQ layer, storing each evaluation in ``ctx.store_dir``."""
    from headopt.uq import run_analysis

    return run_analysis(study, ctx)
