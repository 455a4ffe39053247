"""Parameter sets: YAML files of ``headopt/data/parameters``: values, units and citations.

A parameter set file looks like::

    name: paper_reference
    description: Mean strengths and cutting coefficients of the source paper.
    citations:
      paper: "Modelling and simulation of an harvester head mechanism, Table 2"
    parameters:
      cutting_coefficient_x: {value: 7.76 N/mm^2, unit: Pa, citation: paper}
      species:                       # groups nest; keys flatten to "species.white_oak..."
        white_oak:
          specific_gravity: {value: 0.60, unit: "1", citation: wood_handbook}

Every leaf has ``value`` (a quantity string or number), ``unit`` (the SI unit it
converts to: ``m``, ``Pa``, ``N/m``, ``kg/m^3``, ``1``...) and ``citation`` (a key of
``citations``). Values are converted to SI once, when the file is read.
Asking for an unknown name raises :class:`UnknownNameError` naming the closest one.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import importlib.resources
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml

from headopt.errors import (
    InputError,
    UnknownNameError,
    did_you_mean,
    read_text_file,
    yaml_error_message,
)
from headopt.params.units import UnitError, parse_quantity

__all__ = [
    "UnknownNameError",
    "ParameterSetError",
    "ParameterSet",
    "data_dir",
    "available_parameter_sets",
    "load_parameter_set",
    "lookup",
    "read_once_per_version",
]


class ParameterSetError(InputError):
    """A parameter set file is malformed; lists every problem found."""


def data_dir() -> Path:
    """Return the folder of headopt's shipped data (``HEADOPT_DATA`` overrides).

    The data ships inside the package (``src/headopt/data`` in the source tree,
    ``headopt/data`` of an installed wheel) and is found through
    :func:`importlib.resources.files`, so a source checkout, an editable install and a
    wheel all read the same files. The environment variable ``HEADOPT_DATA``, when set,
    names another folder of the same layout (``parameters/``, ``heads/``, ``species/``,
    ``trunks/``, ``design/``, ``experiments/``) that is read instead.
    """
    env = os.environ.get("HEADOPT_DATA")
    if env:
        path = Path(env)
        if not path.is_dir():
            raise FileNotFoundError(f"HEADOPT_DATA={env!r} is not a folder; expected a folder "
                                    "laid out like headopt's data (parameters/, heads/, ...) "
                                    "or HEADOPT_DATA unset to use the shipped data")
        return path
    return _packaged_data_dir()


@functools.lru_cache(maxsize=1)
def _packaged_data_dir() -> Path:
    root = importlib.resources.files("headopt") / "data"
    if isinstance(root, Path) and (root / "parameters").is_dir():
        return root
    raise FileNotFoundError(f"headopt's packaged data folder is missing ({root}: no "
                            "parameters/ in it); reinstall headopt or set HEADOPT_DATA to a "
                            "folder laid out like it")


def _parameters_dir() -> Path:
    return data_dir() / "parameters"


def available_parameter_sets() -> list[str]:
    """Names of the parameter sets shipped in ``headopt/data/parameters``."""
    return sorted(p.stem for p in _parameters_dir().glob("*.yaml"))


@dataclass(frozen=True)
class ParameterSet(Mapping[str, float]):
    """A flat, read-only map of parameter name to SI value, with units and citations."""

    name: str
    data: Mapping[str, float]
    units: dict[str, str]
    citation_keys: dict[str, str]
    citations: dict[str, str]
    description: str = ""
    source: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, key: str) -> float:
        try:
            return self.data[key]
        except KeyError:
            raise UnknownNameError(f"parameter in set {self.name!r}", key, self.data) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.data)

    def __len__(self) -> int:
        return len(self.data)

    def group(self, prefix: str) -> dict[str, float]:
        """Return the parameters under ``prefix.`` with the prefix removed."""
        pre = prefix.rstrip(".") + "."
        out = {k[len(pre):]: v for k, v in self.data.items() if k.startswith(pre)}
        if not out:
            groups = {k.split(".")[0] for k in self.data if "." in k}
            groups |= {".".join(k.split(".")[:2]) for k in self.data if k.count(".") >= 2}
            raise UnknownNameError(f"group in set {self.name!r}", prefix, groups)
        return out

    def citation_of(self, key: str) -> str:
        """Full citation text of a parameter."""
        self[key]
        return self.citations.get(self.citation_keys.get(key, ""), "")

    def with_overrides(self, overrides: Mapping[str, float]) -> ParameterSet:
        """Return a copy with some SI values replaced (names must exist)."""
        new = dict(self.data)
        for k, v in overrides.items():
            self[k]
            new[k] = float(v)
        return ParameterSet(self.name, new, dict(self.units), dict(self.citation_keys),
                            dict(self.citations), self.description, self.source,
                            dict(self.extra))

    def __reduce__(self):
        """Pickled with its read-only map as a plain dict (a mappingproxy has no pickle)."""
        values = [getattr(self, f.name) for f in dataclasses.fields(self)]
        proxy = isinstance(self.data, MappingProxyType)
        values[1] = dict(self.data)
        return (_unpickled_parameter_set, (values, proxy))


def _unpickled_parameter_set(values: list, proxy: bool) -> ParameterSet:
    """The :class:`ParameterSet` :meth:`ParameterSet.__reduce__` pickled."""
    if proxy:
        values = [values[0], MappingProxyType(values[1]), *values[2:]]
    return ParameterSet(*values)


def _is_leaf(node: Any) -> bool:
    return isinstance(node, Mapping) and "value" in node


def _flatten(node: Mapping, prefix: str, out: dict, problems: list[str], where: str,
             citations: Mapping[str, str]) -> None:
    for key, item in node.items():
        name = f"{prefix}{key}"
        if _is_leaf(item):
            unknown = set(item) - {"value", "unit", "citation", "description", "note"}
            if unknown:
                problems.append(f"{where}: parameters.{name}: unknown field(s) {sorted(unknown)}; "
                                "expected value, unit, citation, description, note")
            unit = item.get("unit")
            if unit is None:
                problems.append(f"{where}: parameters.{name}: missing 'unit' (the SI unit)")
                continue
            cite = item.get("citation")
            if cite is None:
                problems.append(f"{where}: parameters.{name}: missing 'citation'")
            elif cite not in citations:
                problems.append(f"{where}: parameters.{name}: citation {cite!r} is not a key of "
                                f"'citations'{did_you_mean(str(cite), citations)}")
            try:
                value = parse_quantity(item["value"], str(unit),
                                       where=f"{where}: parameters.{name}",
                                       allow_bare=False)
            except UnitError as exc:
                problems.append(str(exc))
                continue
            out[name] = (value, str(unit), str(cite))
        elif isinstance(item, Mapping):
            _flatten(item, f"{name}.", out, problems, where, citations)
        else:
            problems.append(f"{where}: parameters.{name}: expected a mapping with value/unit/"
                            f"citation, got {item!r}")


def load_parameter_set(name_or_path: str | os.PathLike) -> ParameterSet:
    """Load a parameter set by name (from ``headopt/data/parameters``) or by file path.

    Raises
    ------
    UnknownNameError
        If no set of that name exists (names the closest).
    ParameterSetError
        If the file is malformed (every problem listed at once).
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        names = available_parameter_sets()
        if str(name_or_path) not in names:
            raise UnknownNameError("parameter set", str(name_or_path), names)
        path = _parameters_dir() / f"{name_or_path}.yaml"
    cached = read_once_per_version(path, _parse_parameter_set)
    if cached.extra:  # nested data (calibrated distributions): each caller gets its own copy
        return dataclasses.replace(cached, extra=copy.deepcopy(cached.extra))
    return cached


_FILE_CACHE: dict[tuple[str, int, Any], Any] = {}


def read_once_per_version(path: Path, parse):
    """``parse(path)``, cached per file and modification time.

    Monte Carlo runs and tree populations ask for the same parameter sets, presets and
    heads thousands of times, and parsing YAML costs milliseconds; an edited file is
    read again. The parsed object is shared: treat it as read-only.
    """
    st = os.stat(path)  # one system call; the file's identity and version
    key = (st.st_dev, st.st_ino, st.st_mtime_ns, st.st_size, parse)
    hit = _FILE_CACHE.get(key)
    if hit is None:
        hit = parse(Path(path))
        _FILE_CACHE[key] = hit
    return hit


def _parse_parameter_set(path: Path) -> ParameterSet:
    where = str(path)
    try:
        doc = yaml.safe_load(read_text_file(path, ParameterSetError))
    except yaml.YAMLError as exc:
        raise ParameterSetError(f"{where}: {yaml_error_message(exc)}") from None
    problems: list[str] = []
    if not isinstance(doc, Mapping):
        raise ParameterSetError(f"{where}: expected a mapping at top level")
    allowed = {"name", "description", "citations", "parameters", "extra", "generated"}
    for key in set(doc) - allowed:
        problems.append(f"{where}: unknown top-level key {key!r}"
                        + did_you_mean(str(key), allowed))
    citations = doc.get("citations") or {}
    if not isinstance(citations, Mapping):
        problems.append(f"{where}: 'citations' must map keys to citation texts")
        citations = {}
    params = doc.get("parameters")
    flat: dict[str, tuple[float, str, str]] = {}
    if not isinstance(params, Mapping):
        problems.append(f"{where}: 'parameters' must be a mapping")
    else:
        _flatten(params, "", flat, problems, where, citations)
    if problems:
        raise ParameterSetError("\n".join(problems))
    return ParameterSet(
        name=str(doc.get("name", path.stem)),
        data=MappingProxyType({k: v[0] for k, v in flat.items()}),
        units={k: v[1] for k, v in flat.items()},
        citation_keys={k: v[2] for k, v in flat.items()},
        citations={str(k): str(v) for k, v in citations.items()},
        description=str(doc.get("description", "")),
        source=where,
        extra=dict(doc.get("extra") or {}),
    )


def lookup(mapping: Mapping[str, Any], key: str, kind: str = "name") -> Any:
    """``mapping[key]``, raising :class:`UnknownNameError` with the closest key."""
    try:
        return mapping[key]
    except KeyError:
        raise UnknownNameError(kind, key, mapping) from None
