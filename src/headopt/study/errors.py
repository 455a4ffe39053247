"""Validation problems of a study file, all reported together."""

from __future__ import annotations

from dataclasses import dataclass

from headopt.errors import InputError, UnknownNameError

__all__ = ["Problem", "StudyValidationError", "StudyRunError", "format_path",
           "unknown_name_problem"]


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
        Field path, e.g. ``("trees", "dbh", "min")``; ``()`` for the file as a whole.
    message : str
        What is wrong.
    expected : str
        The expected form.
    line : int or None
        1-based line in the study file, where known.
    column : int or None
        1-based column in that line, where known (syntax errors).
    option : str or None
        The ``--set`` key whose value caused the problem (then it is not the file's).
    """

    path: tuple
    message: str
    expected: str = ""
    line: int | None = None
    column: int | None = None
    option: str | None = None

    def __str__(self) -> str:
        places = []
        if self.line:
            places.append(f"line {self.line}" + (f", column {self.column}" if self.column
                                                 else ""))
        if self.option:
            places.append(f"--set {self.option}")
        text = "; ".join(places) + ": " if places else ""
        field = format_path(self.path)
        if self.path and field != self.option:
            text += f"{field}: "
        elif not self.path and not places:
            text += f"{field}: "
        text += self.message
        if self.expected:
            text += f" (expected {self.expected})"
        return text


def unknown_name_problem(path: tuple, exc: UnknownNameError, line: int | None,
                         expected: str | None = None) -> Problem:
    """The problem of an unknown name: closest name in the message, the valid ones once.

    Parameters
    ----------
    path : tuple
        Field path.
    exc : UnknownNameError
        The look-up's error (``UnknownNameError("drive", name, DRIVES)``).
    line : int or None
        Line in the study file.
    expected : str, optional
        The expected form; default ``"one of: <the valid names>"``.
    """
    if expected is None:
        expected = "one of: " + ", ".join(exc.valid)
    return Problem(path, exc.brief, expected, line)


class StudyValidationError(InputError):
    """A study file has one or more problems; the message lists every one of them, once."""

    def __init__(self, source: str, problems: list[Problem]) -> None:
        self.source = source
        unique = list(dict.fromkeys(problems))  # a shared field checked twice: shown once
        self.problems = sorted(unique, key=lambda p: (p.option is None, p.line or 0,
                                                       format_path(p.path)))
        n = len(self.problems)
        where = ("the study file" if all(p.option is None for p in self.problems)
                 else "the study file and its --set options")
        head = f"{source}: {n} problem{'s' if n != 1 else ''} in {where}:"
        body = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"{head}\n{body}")


class StudyRunError(RuntimeError):
    """A valid study failed while running (the reason is in the message)."""
