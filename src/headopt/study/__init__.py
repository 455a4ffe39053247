"""Study files: schema, validation and the runner that writes ``reports/<study>/``.

>>> from headopt.study import validate_study, run_study
>>> outcome = run_study("studies/quickstart.yaml")          # doctest: +SKIP
>>> outcome.summary                                          # doctest: +SKIP
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from headopt._lazy import lazy_exports

if TYPE_CHECKING:  # the names below load on first use (headopt._lazy)
    from headopt.study.errors import Problem, StudyRunError, StudyValidationError
    from headopt.study.runner import RunOutcome, run_study
    from headopt.study.schema import KINDS, Study
    from headopt.study.validate import (
        ValidatedStudy,
        apply_overrides,
        validate_study,
        validate_text,
    )

__all__ = [
    "KINDS",
    "Problem",
    "RunOutcome",
    "Study",
    "StudyRunError",
    "StudyValidationError",
    "ValidatedStudy",
    "apply_overrides",
    "run_study",
    "validate_study",
    "validate_text",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "Problem": "headopt.study.errors",
    "StudyRunError": "headopt.study.errors",
    "StudyValidationError": "headopt.study.errors",
    "RunOutcome": "headopt.study.runner",
    "run_study": "headopt.study.runner",
    "KINDS": "headopt.study.schema",
    "Study": "headopt.study.schema",
    "ValidatedStudy": "headopt.study.validate",
    "apply_overrides": "headopt.study.validate",
    "validate_study": "headopt.study.validate",
    "validate_text": "headopt.study.validate",
})
