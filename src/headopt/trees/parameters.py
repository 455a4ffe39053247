"""Weber & Penn (1995) tree parameters: names, defaults, ranges, XML and YAML input.

The parameter names are those of the paper and of the open implementations that read
the Arbaro XML format::

    <arbaro><species name="ca_black_oak">
        <param name="Shape" value="2"/> ...
    </species></arbaro>

General names (``Shape``, ``BaseSize``, ``Scale`` ...) apply to the whole tree; per-level
names carry the level as a leading digit (``0Length``, ``1DownAngle`` ...), levels 0-3.
Angles are in degrees in the files, as in the paper; the generator converts them.

A name a file leaves out takes its documented default (the defaults of the Arbaro
parameter table); the returned :class:`WeberPennParameters` records which defaults
were used. Unknown names and out-of-range values are collected and raised together in
one :class:`TreeParameterError`, each by name, a misspelt name with the closest valid one.

Leaves and pruning are not generated (the harvester processes the stem and branches):
their names are accepted and validated but have no effect; ``ignored_names`` lists them.

Arbaro 1.9.9 extensions to Weber & Penn (1995), read and honoured as Arbaro does (W. Diestel,
Arbaro 1.9.9, ``src/net/sourceforge/arbaro/params/Params.java`` registers the names, their
ranges and defaults; the cited classes use them):

- ``nBranchDist`` (levels 0-3, range [0, 1]; default 0 for level 0, 1 above):
  for levels >= 1, how the stems of a parent segment are spread over that segment
  (``StemImpl.makeSubstems``: spacing ``(1 - offs) / n * nBranchDist`` from the segment's
  base; 1 = evenly, as in the paper; 0 = all at the segment base, "like conifers"). The
  ±spacing/4 random shift Arbaro adds is not drawn (stated simplification: it would change
  the seeded stream of every tree). For level 0 it is the spread of the trunk bases [m]
  when ``0Branches`` > 1 (``TreeImpl.make``).
- ``0Branches`` (default 1): the number of trunks (``TreeImpl.make``: one stem per
  count, each turned by ``0Rotate``/``0RotateV`` and tilted by ``0DownAngle``/
  ``0DownAngleV`` as in ``TreeImpl.trunkDirection``). The first trunk is the main trunk;
  the others are recorded as separate level-0 stems (``parent == -1``).
- ``LeafShape`` is a name (``LeafShapeParam.java``: ``disc``, ``disc1``... ``disc9``,
  ``square``, ``sphere``; ``palm`` is declared in Arbaro's ``pov/arbaro.inc``; ``discN``
  for any N as ``mesh/LeafMesh.java`` reads it) or a numeric id 0-9 as before. A name
  neither knows is refused with the closest known one. Leaves are not generated.
- Ranges as Arbaro's where they are wider than the paper's: ``nRotateV`` in
  [-360, 360] (a negative spread draws the same uniform), ``AttractionUp`` unbounded.

headopt extensions (per level, default 0 = the plain Weber-Penn rule) for the species
presets: ``nDiameterRatio``/``nDiameterRatioV`` set a child's base diameter as a fraction
of the parent's diameter at the insertion point; ``nDiameterMedian`` [m] (with
``nDiameterSigma``, ``nDiameterMin``, ``nDiameterMax``), when > 0, draws a child's base
diameter from a lognormal of that median and log-sd truncated to [min, max] [m] (capped at
the parent's diameter there), taking precedence over ``nDiameterRatio``; ``ForkHeight``
(a fraction of the trunk length, 0 = none) forces one codominant split of the trunk there.
"""

from __future__ import annotations

import functools
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from headopt.errors import (
    InputError,
    UnknownNameError,
    did_you_mean,
    read_text_file,
    yaml_error_message,
)

__all__ = [
    "GENERAL_DEFAULTS",
    "LEAF_SHAPE_NAMES",
    "LEVEL_DEFAULTS",
    "MAX_LEVELS",
    "TreeParameterError",
    "WeberPennParameters",
    "load_weber_penn",
    "parameters_from_mapping",
    "valid_names",
]

MAX_LEVELS = 4  # stem levels 0..3 have their own parameters

# name: (default, low, high, integer?)  — ranges are inclusive; None = unbounded.
# Defaults follow the Arbaro parameter table (Diestel, Arbaro 1.9 documentation).
GENERAL_DEFAULTS: dict[str, tuple[float, float | None, float | None, bool]] = {
    "Shape": (0, 0, 8, True),
    "BaseSize": (0.25, 0.0, 1.0, False),
    "Scale": (10.0, 1e-6, None, False),
    "ScaleV": (0.0, 0.0, None, False),
    "ZScale": (1.0, 1e-6, None, False),
    "ZScaleV": (0.0, 0.0, None, False),
    "Levels": (3, 1, MAX_LEVELS, True),
    "Ratio": (0.05, 1e-6, 1.0, False),
    "RatioPower": (1.0, None, None, False),
    "Lobes": (0, 0, None, True),
    "LobeDepth": (0.0, 0.0, 1.0, False),
    "Flare": (0.5, -1.0, None, False),
    "AttractionUp": (0.0, None, None, False),
    "0Scale": (1.0, 1e-6, None, False),
    "0ScaleV": (0.0, 0.0, None, False),
    "0BaseSplits": (0, 0, None, True),
    # accepted, validated, not generated
    "Leaves": (0, None, None, True),
    "LeafShape": (0, 0, 9, True),
    "LeafScale": (0.2, 1e-6, None, False),
    "LeafScaleX": (0.5, 1e-6, None, False),
    "LeafBend": (0.3, 0.0, 1.0, False),
    "LeafStemLen": (0.5, None, None, False),
    "LeafDistrib": (4, 0, 8, True),
    "LeafQuality": (1.0, 1e-6, 1.0, False),
    "PruneRatio": (0.0, 0.0, 1.0, False),
    "PruneWidth": (0.5, 1e-6, 1.0, False),
    "PruneWidthPeak": (0.5, 0.0, 1.0, False),
    "PrunePowerLow": (0.5, 0.0, None, False),
    "PrunePowerHigh": (0.5, 0.0, None, False),
    "Smooth": (0.5, 0.0, 1.0, False),
    # headopt extension
    "ForkHeight": (0.0, 0.0, 1.0, False),
}

LEVEL_DEFAULTS: dict[str, tuple[float, float | None, float | None, bool]] = {
    "Length": (0.5, 0.0, None, False),
    "LengthV": (0.0, 0.0, None, False),
    "Taper": (1.0, 0.0, 3.0, False),
    "SegSplits": (0.0, 0.0, None, False),
    "SplitAngle": (0.0, 0.0, 180.0, False),
    "SplitAngleV": (0.0, 0.0, 180.0, False),
    "CurveRes": (3, 1, None, True),
    "Curve": (0.0, None, None, False),
    "CurveBack": (0.0, None, None, False),
    "CurveV": (0.0, -90.0, None, False),
    "DownAngle": (30.0, -179.9, 179.9, False),
    "DownAngleV": (0.0, None, None, False),
    "Rotate": (120.0, -360.0, 360.0, False),
    "RotateV": (0.0, -360.0, 360.0, False),
    "Branches": (10, 0, None, True),
    # Arbaro extension (Params.java, nBranchDist)
    "BranchDist": (1.0, 0.0, 1.0, False),
    # headopt extensions
    "DiameterRatio": (0.0, 0.0, 1.0, False),
    "DiameterRatioV": (0.0, 0.0, 1.0, False),
    "DiameterMedian": (0.0, 0.0, None, False),
    "DiameterSigma": (0.0, 0.0, 5.0, False),
    "DiameterMin": (0.0, 0.0, None, False),
    "DiameterMax": (0.0, 0.0, None, False),
}
# level 0: the trunk length defaults to the whole tree scale; one upright trunk
# (Arbaro's level-0 defaults of nBranches, nBranchDist, nDownAngle, nRotate, Params.java)
LEVEL0_OVERRIDES = {"Length": 1.0, "Branches": 1, "BranchDist": 0.0, "DownAngle": 0.0,
                    "Rotate": 0.0}

#: Leaf shape names (Arbaro 1.9.9 LeafShapeParam.java, pov/arbaro.inc's palm); "discN"
#: for any whole N is read as Arbaro's LeafMesh.java reads it.
LEAF_SHAPE_NAMES = ("disc", "disc1", "disc2", "disc3", "disc4", "disc5", "disc6", "disc7",
                    "disc8", "disc9", "square", "sphere", "palm")
# names that exist only for level 0 in the standard format are in GENERAL_DEFAULTS.

IGNORED_GENERAL = ("Leaves", "LeafShape", "LeafScale", "LeafScaleX", "LeafBend",
                   "LeafStemLen", "LeafDistrib", "LeafQuality", "PruneRatio", "PruneWidth",
                   "PruneWidthPeak", "PrunePowerLow", "PrunePowerHigh", "Smooth", "ZScale",
                   "ZScaleV")


class TreeParameterError(InputError):
    """Problems in a Weber-Penn parameter file or mapping, all listed together."""

    def __init__(self, where: str, problems: list[str]) -> None:
        self.where = where
        self.problems = list(problems)
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{where}: {len(problems)} problem(s) in Weber-Penn parameters:\n"
                         f"{lines}")


def _spec(name: str) -> tuple[float, float | None, float | None, bool] | None:
    if name in GENERAL_DEFAULTS:
        return GENERAL_DEFAULTS[name]
    if len(name) > 1 and name[0].isdigit() and name[1:] in LEVEL_DEFAULTS:
        level = int(name[0])
        if level >= MAX_LEVELS:
            return None
        default, lo, hi, integer = LEVEL_DEFAULTS[name[1:]]
        if level == 0 and name[1:] in LEVEL0_OVERRIDES:
            default = LEVEL0_OVERRIDES[name[1:]]
        return default, lo, hi, integer
    return None


def valid_names() -> list[str]:
    """Every parameter name this reader accepts."""
    names = list(GENERAL_DEFAULTS)
    for level in range(MAX_LEVELS):
        names += [f"{level}{n}" for n in LEVEL_DEFAULTS]
    return names


@dataclass(frozen=True)
class WeberPennParameters:
    """A complete, validated set of Weber-Penn parameters.

    Attributes
    ----------
    name : str
        Species name (from the file).
    values : dict[str, float]
        Every parameter (given or default), in the file's units (angles in degrees);
        ``LeafShape`` may be a name (str), see the module docstring.
    defaults_used : tuple[str, ...]
        Names that were missing from the input and took their default.
    source : str
        The file or mapping the parameters came from.
    """

    name: str
    values: dict[str, float]
    defaults_used: tuple[str, ...] = ()
    source: str = ""
    ignored_names: tuple[str, ...] = field(default=IGNORED_GENERAL)

    def __getitem__(self, key: str) -> float:
        try:
            return self.values[key]
        except KeyError:
            raise UnknownNameError("Weber-Penn parameter", key, self.values) from None

    def level(self, level: int, key: str) -> float:
        """Per-level parameter ``{level}{key}`` (levels above 3 use level 3)."""
        return self.values[f"{min(level, MAX_LEVELS - 1)}{key}"]

    def with_values(self, **changes: float) -> WeberPennParameters:
        """Copy with some values replaced (names are checked, ranges are checked)."""
        return _replaced(self, changes, where=self.source or "override")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record of the values and the defaults used."""
        return {"name": self.name, "source": self.source, "values": dict(self.values),
                "defaults_used": list(self.defaults_used),
                "not_generated": ["leaves", "pruning"],
                "ignored_names": list(self.ignored_names)}


def _to_number(raw: Any) -> float | None:
    if isinstance(raw, bool):
        return None
    if isinstance(raw, (int, float)):
        return float(raw)
    try:
        return float(str(raw).strip())
    except ValueError:
        return None


def parameters_from_mapping(mapping: Mapping[str, Any], *, name: str = "tree",
                            where: str = "parameters") -> WeberPennParameters:
    """Validate a mapping of Weber-Penn names to values and fill in the defaults.

    Parameters
    ----------
    mapping : Mapping[str, Any]
        Parameter names to numbers [file units: angles in degrees, lengths in m].
    name : str
        Species name recorded in the result.
    where : str
        Where the mapping came from, for the error message.

    Returns
    -------
    WeberPennParameters

    Raises
    ------
    TreeParameterError
        Listing every unknown name (with the closest valid one), non-numeric value and
        out-of-range value together.
    """
    values, problems = _checked(mapping.items())
    if problems:
        raise TreeParameterError(where, problems)
    used = []
    for key in _valid_names():
        if key not in values:
            values[key] = float(_spec(key)[0])
            used.append(key)
    return WeberPennParameters(name=name, values=values, defaults_used=tuple(used),
                               source=where)


@functools.cache
def _valid_names() -> tuple[str, ...]:
    return tuple(valid_names())


@functools.cache
def _cached_spec(key: str) -> tuple[float, float | None, float | None, bool] | None:
    return _spec(key)


def _checked(items) -> tuple[dict[str, float], list[str]]:
    """Validate ``(name, value)`` pairs: the values as floats, and every problem found."""
    problems: list[str] = []
    values: dict[str, float] = {}
    for key, raw in items:
        key = str(key)
        spec = _cached_spec(key)
        if spec is None:
            problems.append(f"{key}: unknown parameter name{did_you_mean(key, _valid_names())}")
            continue
        _, lo, hi, integer = spec
        if key == "LeafShape" and _to_number(raw) is None:
            name = _leaf_shape_name(raw)
            if name is None:
                hint = did_you_mean(str(raw).strip().lower(), LEAF_SHAPE_NAMES)
                problems.append(f"{key}: unknown leaf shape {raw!r} (a number 0-9 or one of "
                                f"{', '.join(LEAF_SHAPE_NAMES)}){hint}")
            else:
                values[key] = name
            continue
        value = _to_number(raw)
        if value is None or not math.isfinite(value):
            problems.append(f"{key}: expected a finite number, got {raw!r}")
            continue
        if integer and value != round(value):
            problems.append(f"{key}: expected an integer, got {raw!r}")
            continue
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            rng = f"[{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]"
            problems.append(f"{key}: value {value:g} out of range {rng}")
            continue
        values[key] = value
    return values, problems


def _leaf_shape_name(raw: Any) -> str | None:
    """A leaf shape name as Arbaro reads it (lower case), or None if unknown."""
    if not isinstance(raw, str):
        return None
    name = raw.strip().lower()
    if name in LEAF_SHAPE_NAMES or re.fullmatch(r"disc\d+", name):
        return name
    return None


def _replaced(params: WeberPennParameters, changes: Mapping[str, Any], *, where: str,
              defaults_used: tuple[str, ...] | None = None) -> WeberPennParameters:
    """Copy of validated parameters with some values replaced, checking only those.

    The same result, and the same errors in the same order, as
    :func:`parameters_from_mapping` of the merged values (the others are valid already,
    and every valid name is among them), for per-tree draws that change a dozen names.
    """
    index = {k: i for i, k in enumerate(params.values)}
    items = sorted(((str(k), v) for k, v in changes.items()),
                   key=lambda kv: index.get(kv[0], len(index)))
    new, problems = _checked(items)
    if problems:
        raise TreeParameterError(where, problems)
    values = dict(params.values)
    values.update(new)
    if defaults_used is None:
        defaults_used = tuple(k for k in params.defaults_used if k not in new)
    return WeberPennParameters(params.name, values, defaults_used, where)


def _read_xml(path: Path) -> tuple[str, dict[str, str]]:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise TreeParameterError(str(path), [f"not well-formed XML: {exc}"]) from exc
    species = root if root.tag == "species" else root.find("species")
    if species is None:
        raise TreeParameterError(str(path), ["expected <arbaro><species name=...> holding "
                                             "<param name=... value=.../> elements"])
    out: dict[str, str] = {}
    problems = []
    for i, param in enumerate(species.iter("param")):
        pname, value = param.get("name"), param.get("value")
        if pname is None or value is None:
            problems.append(f"<param> number {i + 1}: needs both name= and value=")
            continue
        if pname in out:
            problems.append(f"{pname}: given twice")
        out[pname] = value
    if problems:
        raise TreeParameterError(str(path), problems)
    return species.get("name", path.stem), out


def _read_yaml(path: Path) -> tuple[str, dict[str, Any]]:
    try:
        doc = yaml.safe_load(read_text_file(path))
    except yaml.YAMLError as exc:
        raise TreeParameterError(str(path), [yaml_error_message(exc)]) from None
    if not isinstance(doc, Mapping):
        raise TreeParameterError(str(path), ["expected a mapping of Weber-Penn names to values"
                                             " (optionally under 'weber_penn:')"])
    name = str(doc.get("name", path.stem))
    body = doc.get("weber_penn", None)
    if body is None:
        body = {k: v for k, v in doc.items() if k not in ("name", "description", "citations")}
    if not isinstance(body, Mapping):
        raise TreeParameterError(str(path), ["'weber_penn' must map names to values"])
    return name, dict(body)


def load_weber_penn(path: str | os.PathLike) -> WeberPennParameters:
    """Read a Weber-Penn parameter file: Arbaro XML (``.xml``) or YAML (``.yaml``/``.yml``).

    Parameters
    ----------
    path : str or PathLike
        The parameter file.

    Returns
    -------
    WeberPennParameters
        Validated values with defaults filled in and recorded.

    Raises
    ------
    TreeParameterError
        Every problem of the file at once.
    FileNotFoundError
        If the file does not exist.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"Weber-Penn parameter file not found: {path}")
    if path.suffix.lower() == ".xml":
        name, raw = _read_xml(path)
    elif path.suffix.lower() in (".yaml", ".yml"):
        name, raw = _read_yaml(path)
    else:
        raise TreeParameterError(str(path), [f"unknown file type {path.suffix!r}; expected "
                                             ".xml (Arbaro format) or .yaml"])
    return parameters_from_mapping(raw, name=name, where=str(path))
