"""Validation problems of a study file, all reported together."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Problem", "StudyValidationError", "StudyRunError", "format_path"]


def format_path(path: tuple) -> str:
    """Dotted field path with list indices in brackets: ``cases.ideal.drive``, ``x[0].y``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


@dataclass(frozen=True)
class Problem:
    """One problem of a study file.

    Attributes
    ----------
    path : tuple
        Field path, e.g. ``("trees", "dbh", "min")``.
    message : str
        What is wrong.
    expected : str
        The expected form.
    line : int or None
        1-based line in the study file, where known.
    """

    path: tuple
    message: str
    expected: str = ""
    line: int | None = None

    def __str__(self) -> str:
        where = f"line {self.line}: " if self.line else ""
        text = f"{where}{format_path(self.path)}: {self.message}"
        if self.expected:
            text += f" (expected {self.expected})"
        return text


class StudyValidationError(ValueError):
    """A study file has one or more problems; the message lists every one of them."""

    def __init__(self, source: str, problems: list[Problem]) -> None:
        self.source = source
        self.problems = sorted(problems, key=lambda p: (p.line or 0, format_path(p.path)))
        n = len(self.problems)
        head = f"{source}: {n} problem{'s' if n != 1 else ''} in the study file:"
        body = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"{head}\n{body}")


class StudyRunError(RuntimeError):
    """A valid study failed while running (the reason is in the message)."""
