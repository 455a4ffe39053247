"""Units at the boundary: parse quantities such as ``"350 mm"`` into SI floats.

Inside headopt every number is SI (m, N, Pa, kg, s, rad). Study files, parameter
sets and CSV records may carry units; they are converted once, here, with pint.
"""

from __future__ import annotations

import functools
import math
import re
from typing import Any

import numpy as np
import pint

from headopt.errors import InputError, closest_name

__all__ = ["UnitError", "ureg", "to_si", "parse_quantity", "si_unit_of", "closest_name",
           "suggest_unit", "TYPICAL_VALUES"]


class UnitError(InputError):
    """A quantity has a missing, unknown or dimensionally wrong unit.

    Attributes
    ----------
    problem : str
        What is wrong, without the place (``"350 has no unit"``).
    expected : str
        The expected form (``"a length with a unit, e.g. '350 mm'"``), or ``""``.
    """

    def __init__(self, message: str, problem: str = "", expected: str = "") -> None:
        super().__init__(message)
        self.problem = problem or message
        self.expected = expected


@functools.lru_cache(maxsize=1)
def _registry() -> pint.UnitRegistry:
    reg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    reg.define("percent_mc = 0.01 = pct_mc")  # moisture content as a fraction
    return reg


def ureg() -> pint.UnitRegistry:
    """Return the shared pint registry."""
    return _registry()


_SI_OF = {
    "m": "meter",
    "m^2": "meter**2",
    "m^3": "meter**3",
    "N": "newton",
    "N/m": "newton/meter",
    "N/m^2": "newton/meter**2",
    "Pa": "pascal",
    "kg": "kilogram",
    "kg/m^3": "kilogram/meter**3",
    "s": "second",
    "rad": "radian",
    "m/s": "meter/second",
    "N*m": "newton*meter",
    "W": "watt",
    "J": "joule",
    "J/m": "joule/meter",
    "rad/s": "radian/second",
    "1": "dimensionless",
    "kg*m^2": "kilogram*meter**2",
    "m^3/s": "meter**3/second",
    "m^3/(s*Pa)": "meter**3/(second*pascal)",
    "Hz": "hertz",
}


def si_unit_of(expected: str) -> str:
    """Return the pint spelling of an SI unit name used in headopt (``"m"``, ``"Pa"``…)."""
    try:
        return _SI_OF[expected]
    except KeyError as exc:
        raise UnitError(f"unknown SI target unit {expected!r}; known: {sorted(_SI_OF)}") from exc


_NUMBER_ONLY = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")

#: what a value of each SI unit is, in words (error messages)
_QUANTITY_NAMES = {
    "m": "a length", "m^2": "an area", "m^3": "a volume", "N": "a force",
    "N/m": "a force per length", "N/m^2": "a pressure", "Pa": "a pressure or stress",
    "kg": "a mass", "kg/m^3": "a density", "s": "a time", "rad": "an angle",
    "m/s": "a speed", "N*m": "a torque", "W": "a power", "J": "an energy",
    "J/m": "an energy per length", "rad/s": "an angular speed",
    "kg*m^2": "a moment of inertia", "m^3/s": "a flow rate", "Hz": "a frequency",
}
#: units a bare number may have been meant in (name, SI factor), for the suggestion
_CANDIDATE_UNITS = {
    "m": (("mm", 1e-3), ("cm", 1e-2), ("m", 1.0)),
    "N": (("N", 1.0), ("kN", 1e3)),
    "Pa": (("Pa", 1.0), ("kPa", 1e3), ("MPa", 1e6)),
    "N/m^2": (("N/mm^2", 1e6), ("N/m^2", 1.0)),
    "N/m": (("N/mm", 1e3), ("N/m", 1.0)),
    "s": (("ms", 1e-3), ("s", 1.0)),
    "rad": (("deg", math.pi / 180), ("rad", 1.0)),
    "N*m": (("N*m", 1.0), ("kN*m", 1e3)),
    "W": (("W", 1.0), ("kW", 1e3)),
    "J": (("J", 1.0), ("kJ", 1e3)),
    "kg": (("kg", 1.0), ("t", 1e3)),
}
#: a typical value of each SI unit in a harvester head, written as a user writes it
TYPICAL_VALUES = {
    "m": "100 mm", "N": "10 kN", "Pa": "10 MPa", "N/m^2": "10 N/mm^2", "N/m": "100 N/mm",
    "s": "1 s", "rad": "30 deg", "N*m": "2500 N*m", "W": "50 kW", "J": "1 kJ",
    "kg": "100 kg", "m/s": "4 m/s",
}


def _number_text(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(float(x))


def suggest_unit(number: float, expected: str, typical: str | None = None) -> str:
    """The unit a bare ``number`` of a field in ``expected`` most plausibly meant.

    The typical value's own unit if the number read in it lies within a factor 10 of
    the typical value; else the candidate unit bringing it closest (in ratio) to the
    typical value. A field of roller diameters (typical ``"100 mm"``) given ``350``
    suggests ``mm``, given ``0.35`` suggests ``m``.

    Parameters
    ----------
    number : float
        The bare number as written.
    expected : str
        The SI unit of the field (``"m"``).
    typical : str, optional
        A typical value of the field with its unit (default :data:`TYPICAL_VALUES`).

    Returns
    -------
    str
        A unit name (the SI unit itself when no candidates are known).
    """
    typical = typical or TYPICAL_VALUES.get(expected)
    candidates = dict(_CANDIDATE_UNITS.get(expected, ()))
    if typical is None or not candidates:
        return typical.split(maxsplit=1)[1] if typical else expected
    value_text, home = typical.split(maxsplit=1)
    factor = candidates.setdefault(home, parse_quantity(f"1 {home}", expected))
    ref = float(value_text) * factor
    x = abs(float(number))
    if x == 0 or ref <= 0 or 0.1 <= x * factor / ref <= 10:
        return home
    return min(candidates, key=lambda u: abs(math.log10(x * candidates[u] / ref)))


def _bare_number_error(number: float, shown: str, expected: str, where: str,
                       typical: str | None) -> UnitError:
    name = _QUANTITY_NAMES.get(expected, f"a quantity in {expected}")
    unit = suggest_unit(number, expected, typical)
    problem = f"{shown} has no unit"
    hint = f"{name} with a unit, e.g. '{shown} {unit}'"
    prefix = f"{where}: " if where else ""
    return UnitError(f"{prefix}{problem}; expected {hint}", problem, hint)


def parse_quantity(text: Any, expected: str, *, where: str = "value",
                   allow_bare: bool = False, typical: str | None = None) -> float:
    """Convert a quantity with unit into an SI float.

    Parameters
    ----------
    text : str or number
        ``"350 mm"``, ``"22.14 MPa"``, ``"4 m/s"``, ``"30 deg"``, or a bare number
        (accepted only if ``allow_bare`` or the expected unit is dimensionless).
    expected : str
        The SI unit the value must convert to (``"m"``, ``"Pa"``, ``"rad"``, ...).
    where : str
        Where the value came from (file, field), for the error message.
    allow_bare : bool
        Accept a bare number as already SI.
    typical : str, optional
        A typical value of the field (``"5 m"``), so that the error of a bare number
        suggests a sensible unit (:func:`suggest_unit`); default by SI unit.

    Returns
    -------
    float
        The value in SI units.

    Raises
    ------
    UnitError
        If the unit is missing, unknown or of the wrong dimension; its ``problem`` and
        ``expected`` attributes hold the message's two halves without ``where``.
    """
    reg = _registry()
    target = reg.Unit(si_unit_of(expected))
    prefix = f"{where}: " if where else ""

    def error(problem: str, hint: str = "") -> UnitError:
        return UnitError(prefix + problem + (f"; expected {hint}" if hint else ""),
                         problem, hint)

    if isinstance(text, bool):
        raise error(f"{text!r} is not a quantity", f"a quantity in {expected}")
    if isinstance(text, (int, float, np.integer, np.floating)):
        if allow_bare or target.dimensionless:
            return float(text)
        raise _bare_number_error(float(text), _number_text(float(text)), expected, where,
                                 typical)
    if not isinstance(text, str):
        raise error(f"{text!r} is not a quantity", f"a quantity in {expected}")
    if _NUMBER_ONLY.match(text):
        if allow_bare or target.dimensionless:
            return float(text)
        raise _bare_number_error(float(text), text.strip(), expected, where, typical)
    try:
        q = reg.Quantity(text.strip().replace("·", "*"))
    except Exception as exc:  # pint raises several error types
        raise error(f"cannot read {text!r} as a quantity ({exc})",
                    f"a number with a unit convertible to {expected}") from exc
    if not isinstance(q, pint.Quantity):
        return parse_quantity(float(q), expected, where=where, allow_bare=allow_bare,
                              typical=typical)
    if not q.is_compatible_with(target):
        raise error(f"{text!r} has unit {q.units:~} which is not convertible to {expected}")
    return float(q.to(target).magnitude)


def to_si(value: Any, expected: str, *, where: str = "value") -> float:
    """Shorthand for :func:`parse_quantity` that accepts bare numbers as SI."""
    return parse_quantity(value, expected, where=where, allow_bare=True)
