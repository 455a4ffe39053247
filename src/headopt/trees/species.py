"""Hardwood species presets: correlated key parameters drawn per tree.

A preset (``headopt/data/species/<name>.yaml``) holds Weber-Penn base parameters plus a
``correlated`` block from which each tree draws, in this order:

1. height ``h ~ N(mean, sd)`` truncated to ``[min, max]`` [m];
2. DBH from an allometry, ``dbh = dbh_ref * (h / h_ref) ** exponent * exp(N(0, sd_log))``
   (height–diameter correlation);
3. trunk taper ``0Taper ~ N(mean, sd)`` clipped to [0, 1];
4. crown-base ratio ``BaseSize = mean + height_slope * (h - h_ref) + N(0, sd)``
   (taller trees carry their crown higher);
5. branches per metre of crown ``~ N(mean, sd)``, hence ``1Branches``;
6. branch base diameter, either ``branch_diameter_m`` (a lognormal given by its mean
   and sd [m], truncated to ``[min_m, max_m]``, the shape measured on harvested stems by
   Nutto et al. 2013; sets ``1DiameterMedian``... of the generator, one draw per branch)
   or ``branch_diameter_ratio`` (over the stem diameter at insertion,
   ``1DiameterRatio ± 1DiameterRatioV``: branch diameter proportional to the stem
   diameter where it grows);
7. insertion angle ``1DownAngle ± 1DownAngleV`` [deg];
8. a fork (codominant stems) with probability ``fork_probability`` at a height ratio
   drawn uniformly in ``fork_height_ratio``.

A preset may carry a ``harvest:`` block (:func:`headopt.trees.harvest.harvest_rule_from_mapping`):
the default :class:`~headopt.trees.harvest.HarvestRule` of
:meth:`headopt.trees.Tree.as_harvested`.

The trunk radius (``Ratio``) is then solved so the generated trunk has the drawn DBH at
1.3 m. Green density is ``SG * 1000 * (1 + MC)`` (``headopt.laws.wood.green_density``)
with SG from ``headopt/data/parameters/wood_handbook_green.yaml`` and the preset's MC.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from headopt.errors import InputError, did_you_mean, read_text_file, yaml_error_message
from headopt.laws.wood import green_density
from headopt.params.sets import (
    UnknownNameError,
    data_dir,
    load_parameter_set,
    read_once_per_version,
)
from headopt.trees import rules
from headopt.trees.distributions import TruncatedLognormal, lognormal_from_moments
from headopt.trees.flexuosity import Flexuosity
from headopt.trees.harvest import HarvestRule, harvest_rule_from_mapping
from headopt.trees.parameters import WeberPennParameters, _replaced, parameters_from_mapping

__all__ = ["SpeciesPreset", "available_species", "load_species", "species_dir"]

_CORRELATED_KEYS = {"height_m", "dbh_allometry", "taper", "crown_base_ratio",
                    "branches_per_m", "branch_diameter_ratio", "branch_diameter_m",
                    "insertion_angle_deg", "fork_probability", "fork_height_ratio"}
_BRANCH_DIAMETER_KEYS = {"branch_diameter_ratio", "branch_diameter_m"}  # exactly one
_TOP_KEYS = {"name", "description", "citations", "wood", "weber_penn", "correlated",
             "flexuosity", "sources", "harvest"}


def species_dir() -> Path:
    """Folder of the species presets, ``headopt/data/species``."""
    return data_dir() / "species"


def available_species() -> list[str]:
    """Names of the shipped presets."""
    return sorted(p.stem for p in species_dir().glob("*.yaml"))


@dataclass(frozen=True)
class SpeciesPreset:
    """A hardwood species preset (see the module docstring).

    Attributes
    ----------
    name : str
        Species name.
    base : WeberPennParameters
        Weber-Penn parameters before the per-tree draws.
    correlated : dict
        The draw rules.
    flexuosity : Flexuosity
        The species' default flexuosity.
    density_kg_m3 : float
        Green density [kg/m³].
    density_source : str
        How the density was obtained.
    source : str
        The preset file.
    harvest : HarvestRule or None
        The preset's as-harvested rule (``harvest:`` block), if any.
    """

    name: str
    base: WeberPennParameters
    correlated: dict
    flexuosity: Flexuosity
    density_kg_m3: float
    density_source: str
    source: str
    harvest: HarvestRule | None = None

    def branch_diameter_law(self) -> TruncatedLognormal | None:
        """The law of a trunk branch's base diameter [m] (``branch_diameter_m``).

        None for a preset using ``branch_diameter_ratio``.
        """
        bd = self.correlated.get("branch_diameter_m")
        if bd is None:
            return None
        median, sigma = lognormal_from_moments(bd["mean_m"], bd["sd_m"])
        return TruncatedLognormal(median, sigma, bd["min_m"], bd["max_m"])

    def draw(self, rng: np.random.Generator) -> tuple[WeberPennParameters, dict[str, float]]:
        """Draw one tree's Weber-Penn parameters; returns them and the drawn targets."""
        c = self.correlated
        hs = c["height_m"]
        h = _clip(rng.normal(hs["mean"], hs["sd"]), hs["min"], hs["max"])
        al = c["dbh_allometry"]
        dbh = float(al["dbh_ref_m"] * (h / al["height_ref_m"]) ** al["exponent"]
                    * np.exp(rng.normal(0.0, al["sd_log"])))
        tp = c["taper"]
        taper = _clip(rng.normal(tp["mean"], tp["sd"]), 0.0, 1.0)
        cb = c["crown_base_ratio"]
        base = _clip(cb["mean"] + cb["height_slope_per_m"] * (h - al["height_ref_m"])
                     + rng.normal(0.0, cb["sd"]), 0.05, 0.9)
        bp = c["branches_per_m"]
        per_m = max(float(rng.normal(bp["mean"], bp["sd"])), 0.2)
        n_branches = max(int(round(per_m * h * (1.0 - base))), 1)
        ia = c["insertion_angle_deg"]
        fork = float(rng.uniform(*c["fork_height_ratio"])) \
            if rng.uniform() < c["fork_probability"] else 0.0
        # trunk base radius giving the drawn DBH at 1.3 m (nTaper <= 1 linear taper)
        z = min(1.3 / h, 1.0)
        r0 = 0.5 * dbh / ((1.0 - taper * z) * float(rules.flare_factor(z, self.base["Flare"])))
        ratio = r0 / (h * self.base["0Scale"])
        changes = {"Scale": h, "ScaleV": 0.0, "0Length": 1.0, "0LengthV": 0.0,
                   "0ScaleV": 0.0, "Ratio": ratio, "0Taper": taper, "BaseSize": base,
                   "1Branches": n_branches, "1DownAngle": ia["mean"],
                   "1DownAngleV": ia["spread"], "ForkHeight": fork}
        law = self.branch_diameter_law()
        if law is None:
            bd = c["branch_diameter_ratio"]
            changes.update({"1DiameterRatio": bd["mean"], "1DiameterRatioV": bd["spread"]})
        else:
            changes.update({"1DiameterMedian": law.median, "1DiameterSigma": law.sigma,
                            "1DiameterMin": law.low, "1DiameterMax": law.high})
        # validates the drawn values only (the base is valid): parameters_from_mapping's
        # checks and messages, a tenth of its cost
        params = _replaced(self.base, changes, where=self.source,
                           defaults_used=self.base.defaults_used)
        params = WeberPennParameters(self.name, params.values, self.base.defaults_used,
                                     self.source)
        drawn = {"height_m": h, "dbh_m": dbh, "taper": taper, "crown_base_ratio": base,
                 "branches_per_m": per_m, "fork_height_ratio": fork}
        return params, drawn


def _clip(value: float, low: float, high: float) -> float:
    """``float(numpy.clip(value, low, high))`` of one number (NaN stays NaN)."""
    return float(min(max(float(value), low), high))


def _need(problems: list, where: str, node: Mapping, key: str, kind=float):
    if key not in node:
        problems.append(f"{where}.{key}: missing")
        return None
    try:
        return kind(node[key])
    except (TypeError, ValueError):
        problems.append(f"{where}.{key}: expected a number, got {node[key]!r}")
        return None


def load_species(name_or_path: str | os.PathLike) -> SpeciesPreset:
    """Load a species preset by name (``headopt/data/species/<name>.yaml``) or path.

    Parameters
    ----------
    name_or_path : str or PathLike
        ``"oak"``, ``"beech"``, ``"chestnut"``, ``"ash"``... or a YAML file.

    Returns
    -------
    SpeciesPreset

    Raises
    ------
    UnknownNameError
        An unknown species name (the closest is named).
    ValueError
        A malformed preset (every problem listed).
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        name = str(name_or_path)
        path = species_dir() / f"{name}.yaml"
        # a shipped name is a file of the folder (one stat, not a listing per tree)
        if not name or "/" in name or os.sep in name or not path.is_file():
            raise UnknownNameError("species", name, available_species())
    # read once per file version: populations ask for the same preset for every tree
    return read_once_per_version(path, _parse_species)


def _parse_species(path: Path) -> SpeciesPreset:
    where = str(path)
    try:
        doc = yaml.safe_load(read_text_file(path))
    except yaml.YAMLError as exc:
        raise InputError(f"{where}: {yaml_error_message(exc)}") from None
    problems: list[str] = []
    if not isinstance(doc, Mapping):
        raise InputError(f"{where}: expected a mapping")
    for key in set(doc) - _TOP_KEYS:
        problems.append(f"{where}: unknown key {key!r}" + did_you_mean(str(key), _TOP_KEYS))
    corr = doc.get("correlated") or {}
    for key in set(corr) - _CORRELATED_KEYS:
        problems.append(f"{where}: correlated.{key}: unknown"
                        + did_you_mean(str(key), _CORRELATED_KEYS))
    for key in _CORRELATED_KEYS - _BRANCH_DIAMETER_KEYS - set(corr):
        problems.append(f"{where}: correlated.{key}: missing")
    if len(_BRANCH_DIAMETER_KEYS & set(corr)) != 1:
        problems.append(f"{where}: correlated: give exactly one of branch_diameter_m, "
                        f"branch_diameter_ratio")
    numeric: dict[str, Any] = {}
    shapes = {"height_m": ("mean", "sd", "min", "max"),
              "dbh_allometry": ("dbh_ref_m", "height_ref_m", "exponent", "sd_log"),
              "taper": ("mean", "sd"), "crown_base_ratio": ("mean", "sd", "height_slope_per_m"),
              "branches_per_m": ("mean", "sd"), "branch_diameter_ratio": ("mean", "spread"),
              "branch_diameter_m": ("mean_m", "sd_m", "min_m", "max_m"),
              "insertion_angle_deg": ("mean", "spread")}
    for key, fields in shapes.items():
        node = corr.get(key)
        if not isinstance(node, Mapping):
            continue
        numeric[key] = {f: _need(problems, f"{where}: correlated.{key}", node, f)
                        for f in fields}
        numeric[key]["citation"] = str(node.get("citation", "assumption"))
    bdm = numeric.get("branch_diameter_m")
    if bdm is not None and None not in bdm.values():
        if not (0 < bdm["sd_m"] and 0 <= bdm["min_m"] < bdm["mean_m"] < bdm["max_m"]):
            problems.append(f"{where}: correlated.branch_diameter_m: expected sd_m > 0 and "
                            f"0 <= min_m < mean_m < max_m, got {bdm}")
    harvest = None
    if "harvest" in doc:
        try:
            harvest = harvest_rule_from_mapping(doc["harvest"], where=where)
        except ValueError as exc:
            problems.append(str(exc))
    if "fork_probability" in corr:
        p = _need(problems, f"{where}: correlated", corr, "fork_probability")
        if p is not None and not 0 <= p <= 1:
            problems.append(f"{where}: correlated.fork_probability: expected 0-1, got {p}")
        numeric["fork_probability"] = p
    if "fork_height_ratio" in corr:
        fr = corr["fork_height_ratio"]
        if not (isinstance(fr, list) and len(fr) == 2 and 0 < fr[0] < fr[1] < 1):
            problems.append(f"{where}: correlated.fork_height_ratio: expected [low, high] in "
                            f"(0, 1), got {fr!r}")
        else:
            numeric["fork_height_ratio"] = (float(fr[0]), float(fr[1]))
    wood = doc.get("wood") or {}
    density = None
    density_source = ""
    try:
        wh = load_parameter_set(str(wood.get("parameter_set", "wood_handbook_green")))
        sg_key = f"species.{wood.get('specific_gravity_of')}.specific_gravity"
        sg = wh[sg_key]
        mc = float(wood["moisture_content"])
        density = float(green_density(sg, mc))
        density_source = (f"green_density(SG={sg:g} from {wh.name}:{sg_key}, "
                          f"MC={mc:g} {wood.get('moisture_citation', 'assumption')})")
    except (KeyError, TypeError, ValueError) as exc:
        problems.append(f"{where}: wood: {exc}")
    base = None
    try:
        base = parameters_from_mapping(doc.get("weber_penn") or {}, name=str(doc.get("name",
                                                                             path.stem)),
                                       where=f"{where}: weber_penn")
    except ValueError as exc:
        problems.append(str(exc))
    flex = None
    try:
        flex = Flexuosity(**(doc.get("flexuosity") or {}))
    except (TypeError, ValueError) as exc:
        problems.append(f"{where}: flexuosity: {exc}")
    if problems:
        raise InputError(f"{where}: {len(problems)} problem(s) in species preset:\n"
                         + "\n".join(f"  - {p}" for p in problems))
    return SpeciesPreset(str(doc.get("name", path.stem)), base, numeric, flex, density,
                         density_source, where, harvest)
