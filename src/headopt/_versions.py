"""Run-time guard for the libraries whose private parts headopt relies on.

The compiled planar loop (:mod:`headopt.sim.planar.chipmunk`, :mod:`headopt.sim.planar.kernel`)
reaches into pymunk's private cffi module (``pymunk._chipmunk``), the C pointer behind a
body (``Body._body``) and Chipmunk's function signatures, and builds numba intrinsics on
llvmlite's IR and ``numba.core.cgutils``. None of these is a public API: a new release can
move a field or change a signature without notice, and a wrong address produces numbers,
not an error. So each of them is checked at first use against the range the test suite
passed with, and an untested version is refused with a message naming the package, the
version found and the supported range.

The ranges here and the bounds in ``pyproject.toml`` are the same figures; a test keeps
them equal.
"""

from __future__ import annotations

import importlib.metadata
import re

__all__ = ["SUPPORTED", "UnsupportedDependencyError", "check_supported", "parse_version"]

#: package -> (lowest tested version, first untested version); ``lo <= v < hi``.
SUPPORTED: dict[str, tuple[str, str]] = {
    # 7.0-7.3 run, but the compiled planar loop blows up in its first 10 ms with them
    # (measured): their Chipmunk differs where headopt reaches past pymunk's API. So the
    # range is the one tested minor release, not the major.
    "pymunk": ("7.4", "7.5"),
    "numba": ("0.60", "0.69"),
    "llvmlite": ("0.43", "0.51"),
}

_checked: set[str] = set()


class UnsupportedDependencyError(RuntimeError):
    """A library headopt relies on in private ways has a version outside the tested range."""


def parse_version(text: str) -> tuple[int, ...]:
    """The leading release numbers of a version string (``"7.4.0rc1"`` -> ``(7, 4, 0)``).

    Raises
    ------
    ValueError
        If ``text`` does not start with a number.
    """
    match = re.match(r"\d+(?:\.\d+)*", text.strip())
    if match is None:
        raise ValueError(f"cannot read a version number from {text!r}")
    return tuple(int(part) for part in match.group(0).split("."))


def _installed_version(package: str) -> str:
    """The installed distribution's version (importlib.metadata)."""
    return importlib.metadata.version(package)


def check_supported(package: str, version: str | None = None) -> str:
    """Refuse a version of ``package`` outside :data:`SUPPORTED`.

    Parameters
    ----------
    package : str
        A key of :data:`SUPPORTED`.
    version : str, optional
        The version to check; by default the installed one (checked once per process).

    Returns
    -------
    str
        The version that was checked.

    Raises
    ------
    UnsupportedDependencyError
        If the version lies outside ``[lo, hi)``.
    KeyError
        If ``package`` is not one headopt guards.
    """
    if package not in SUPPORTED:
        raise KeyError(f"headopt guards no package named {package!r}; "
                       f"guarded: {', '.join(sorted(SUPPORTED))}")
    if version is None and package in _checked:
        return _installed_version(package)
    found = _installed_version(package) if version is None else version
    lo, hi = SUPPORTED[package]
    if not parse_version(lo) <= parse_version(found) < parse_version(hi):
        raise UnsupportedDependencyError(
            f"{package} {found} is installed, but headopt supports {package} >={lo},<{hi} "
            f"only: its compiled planar model relies on {package}'s private internals, which "
            f"may differ in an untested release and would give wrong numbers silently. "
            f"Install a supported version, e.g. python -m pip install '{package}>={lo},<{hi}'.")
    if version is None:
        _checked.add(package)
    return found
