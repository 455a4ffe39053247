"""Study files: schema, validation and the runner that writes ``reports/<study>/``.

>>> from headopt.study import validate_study, run_study
>>> outcome = run_study("studies/quickstart.yaml")          # doctest: +SKIP
>>> outcome.summary                                          # doctest: +SKIP
"""

from headopt.study.errors import Problem, StudyRunError, StudyValidationError
from headopt.study.runner import RunOutcome, run_study
from headopt.study.schema import KINDS, Study
from headopt.study.validate import ValidatedStudy, apply_overrides, validate_study, validate_text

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
