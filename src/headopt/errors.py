"""Input errors shared by every layer: the closest valid name, and readable text files.

This module sits below every layer (it imports nothing of headopt), so the laws, the
trees, the heads, the parameter sets and the study files all spell an unknown name the
same way and raise the same exception type:

>>> closest_name("cadh_mapp", ["cadh_map", "simulation"])
'cadh_map'
>>> did_you_mean("sobool", ["sobol", "morris"])
"; did you mean 'sobol'?"

Every error a user's input causes (a file, a row, a field, a command-line option)
derives from :class:`InputError`; the command line exits with status 2 on one.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path

__all__ = ["InputError", "UnknownNameError", "closest_name", "did_you_mean",
           "read_text_file", "utf8_error_message", "utf8_error_place", "yaml_error_message"]


class InputError(ValueError):
    """Bad input: a file, row, field or option the user gave (the CLI exits 2)."""


def closest_name(name: str, valid: Iterable) -> str | None:
    """Return the valid name closest to ``name`` (difflib ratio >= 0.5), or None."""
    matches = difflib.get_close_matches(str(name), [str(v) for v in valid], n=1, cutoff=0.5)
    return matches[0] if matches else None


def did_you_mean(name: str, valid: Iterable) -> str:
    """``"; did you mean 'x'?"`` naming the closest valid name, or ``""`` if none is close."""
    best = closest_name(name, valid)
    return f"; did you mean {best!r}?" if best else ""


class UnknownNameError(InputError, KeyError):
    """An unknown or misspelt name; the message names the closest valid one.

    It is both a :class:`KeyError` (a failed look-up) and a :class:`ValueError` (bad
    input), so callers catching either keep working.

    Parameters
    ----------
    kind : str
        What the name names (``"head"``, ``"drive"``, ``"knife field"``).
    name : str or sequence of str
        The unknown name, or several unknown names of the same kind.
    valid : iterable
        The valid names.
    note : str
        Text added after the names (e.g. missing fields found at the same time).

    Attributes
    ----------
    names : list of str
        The unknown names.
    valid : list of str
        The valid names, sorted.
    closest : str or None
        The valid name closest to the (first) unknown name.
    brief : str
        The message without the list of valid names (for a report that lists them
        separately, as its expected form).
    """

    def __init__(self, kind: str, name, valid, *, note: str = "") -> None:
        names = [str(name)] if isinstance(name, str) else [str(n) for n in name]
        self.kind = kind
        self.names = names
        self.valid = sorted(str(v) for v in valid)
        self.closest = closest_name(names[0], self.valid) if names else None
        if len(names) == 1:
            self.brief = f"unknown {kind} {names[0]!r}{did_you_mean(names[0], self.valid)}"
        else:
            shown_names = []
            for n in names:
                best = closest_name(n, self.valid)
                shown_names.append(f"{n!r}" + (f" (did you mean {best!r}?)" if best else ""))
            self.brief = f"unknown {kind}s {', '.join(shown_names)}"
        self.brief += note
        shown = ", ".join(self.valid[:30]) + (" ..." if len(self.valid) > 30 else "")
        self.message = f"{self.brief} (valid: {shown})"
        super().__init__(self.message)

    def __str__(self) -> str:  # KeyError would repr() the message
        return self.message


def utf8_error_place(data: bytes, exc: UnicodeDecodeError) -> tuple[int, int, str]:
    """Line, column (1-based) and description of the first byte of ``data`` not UTF-8."""
    start = exc.start
    line = data.count(b"\n", 0, start) + 1
    column = start - (data.rfind(b"\n", 0, start) + 1) + 1
    detail = (f"byte 0x{data[start]:02x} is not UTF-8 text (a binary file, or text saved "
              "in another encoding?); expected a text file saved as UTF-8")
    return line, column, detail


def utf8_error_message(data: bytes, exc: UnicodeDecodeError) -> str:
    """``"line 3, column 7: byte 0xf0 is not UTF-8 text ..."`` (see :func:`utf8_error_place`)."""
    line, column, detail = utf8_error_place(data, exc)
    return f"line {line}, column {column}: {detail}"


def read_text_file(path: str | Path, error: type[Exception] = InputError) -> str:
    """The text of a UTF-8 file; an undecodable byte raises an error naming its place.

    Parameters
    ----------
    path : str or Path
        The file.
    error : exception class
        What to raise on bytes that are not UTF-8 (the reader's own error type, taking
        the message as its one argument).

    Returns
    -------
    str

    Raises
    ------
    InputError
        (or ``error``) ``"<path>: line L, column C: byte 0x.. is not UTF-8 text ..."``.
    FileNotFoundError
        If the file does not exist.
    """
    data = Path(path).read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: {utf8_error_message(data, exc)}") from None


def yaml_error_message(exc: Exception) -> str:
    """``"line L, column C: not valid YAML: <problem>"`` of a PyYAML error."""
    mark = getattr(exc, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    problem = getattr(exc, "problem", None) or str(exc)
    return f"{where}not valid YAML: {problem}"
