"""Uncertain inputs from the calibrated parameter set (calibration → UQ contract).

:func:`load_calibrated_inputs` reads the ``extra`` block of
``headopt/data/parameters/calibrated_oak.yaml`` (format in ``docs/ARCHITECTURE.md``, "Calibrated
parameter set"): the fitted family of σ⊥, σ// (and any other quantity) as ``scipy.stats``
names and arguments, the joint normal of the cutting coefficients, and the distribution
of the moisture ratio. Every problem of the file is reported at once, each with the file
and the field.

Each quantity carries two different uncertainties, and the caller picks one:

* ``uncertainty="population_spread"`` (default): the test-to-test / branch-to-branch
  distribution (the fitted family of each stress and of the moisture ratio; the
  ``population_spread`` covariance of the k's). This is what a Monte Carlo over trees
  and branches samples.
* ``uncertainty="mean_uncertainty"``: the uncertainty of the estimated means only
  (normal with the standard error of each mean; the ``mean_uncertainty`` covariance of
  the k's), for studies of what the calibration's finite campaign leaves unknown.

:func:`reference_inputs` is the fallback used until calibration has run: the paper's
means (``paper_reference``) with the Wood Handbook coefficients of variation
(``wood_handbook_green``, Table 5-6). It is labelled as such in the space's metadata.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from headopt.params import (
    ParameterSet,
    ParameterSetError,
    UnknownNameError,
    closest_name,
    data_dir,
    load_parameter_set,
)
from headopt.uq.inputs import Fixed, InputSpace, JointNormal, Marginal, UncertainInput

__all__ = ["CalibratedSetError", "load_calibrated_inputs", "reference_inputs",
           "CUTTING_COEFFICIENT_NAMES", "CALIBRATED_SET", "UNCERTAINTIES"]

CALIBRATED_SET = "calibrated_oak"
CUTTING_COEFFICIENT_NAMES = ("cutting_coefficient_x", "cutting_coefficient_z",
                             "cutting_coefficient_edge")
_EXPECTED_UNITS = {"stress_perpendicular": "Pa", "stress_parallel": "Pa", "moisture_ratio": "1"}
#: the two uncertainties a calibrated set carries (see the module docstring)
UNCERTAINTIES = ("population_spread", "mean_uncertainty")
Uncertainty = Literal["population_spread", "mean_uncertainty"]


class CalibratedSetError(ParameterSetError):
    """The calibrated parameter set is malformed; lists every problem found."""


def _resolve(name_or_path: str | os.PathLike) -> Path:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        return path
    return data_dir() / "parameters" / f"{name_or_path}.yaml"


def _number(value: Any) -> float | None:
    try:  # PyYAML reads 2.2e7 (no exponent sign) as a string: accept numeric text
        return float(value) if not isinstance(value, bool) else None
    except (TypeError, ValueError):
        return None


def _mean_marginal(name: str, node: Mapping, where: str,
                   problems: list[str]) -> Marginal | None:
    """Normal of the estimated mean (``mean`` and ``mean_uncertainty.se`` of the entry)."""
    mu = node.get("mean_uncertainty")
    if not isinstance(mu, Mapping):
        problems.append(f"{where}.mean_uncertainty: missing (a mapping with se, the standard "
                        "error of the mean; re-run `headopt calibrate`), needed for "
                        "uncertainty='mean_uncertainty'")
        return None
    mean, se = _number(node.get("mean")), _number(mu.get("se"))
    if mean is None:
        problems.append(f"{where}.mean: expected a number (SI), got {node.get('mean')!r}")
    if se is None or not se > 0:
        problems.append(f"{where}.mean_uncertainty.se: expected a positive number (SI), got "
                        f"{mu.get('se')!r}")
    if mean is None or se is None or not se > 0:
        return None
    return Marginal(name, "norm", {"loc": mean, "scale": se}, str(node.get("unit") or "1"))


def _marginal(name: str, node: Any, where: str, problems: list[str],
              uncertainty: str = "population_spread") -> Marginal | None:
    if not isinstance(node, Mapping):
        problems.append(f"{where}: expected a mapping with family, parameters, unit")
        return None
    for key in ("family", "parameters"):
        if key not in node:
            best = closest_name(key, [str(k) for k in node])
            problems.append(f"{where}: missing field {key!r}"
                            + (f" (found {best!r}: misspelt?)" if best else ""))
    family, params, unit = node.get("family"), node.get("parameters"), node.get("unit")
    bad = False
    if not isinstance(family, str):
        problems.append(f"{where}.family: expected a scipy.stats family name, got {family!r}")
        bad = True
    if isinstance(params, Mapping):
        numbers = {}
        for key, v in params.items():
            numbers[str(key)] = _number(v)
        if any(v is None for v in numbers.values()):
            problems.append(f"{where}.parameters: expected numbers (SI), got {dict(params)!r}")
            bad = True
        params = numbers
    else:
        problems.append(f"{where}.parameters: expected a mapping of numbers (SI), got {params!r}")
        bad = True
    if unit is None:
        problems.append(f"{where}.unit: missing (the SI unit of the quantity)")
    elif name in _EXPECTED_UNITS and str(unit) != _EXPECTED_UNITS[name]:
        problems.append(f"{where}.unit: {unit!r}, expected {_EXPECTED_UNITS[name]!r}")
    if uncertainty == "mean_uncertainty":
        return _mean_marginal(name, node, where, problems)
    if bad:
        return None
    try:
        return Marginal(name, family, dict(params), str(unit or "1"))
    except (ValueError, KeyError) as exc:
        problems.append(f"{where}: {exc}")
        return None


def _joint(node: Any, where: str, problems: list[str],
           uncertainty: str = "population_spread") -> JointNormal | None:
    if not isinstance(node, Mapping):
        problems.append(f"{where}: expected a mapping with names, mean, {uncertainty}")
        return None
    names, mean = node.get("names"), node.get("mean")
    block = node.get(uncertainty)
    n_before = len(problems)
    cov, where_cov = None, f"{where}.{uncertainty}.covariance"
    if not isinstance(block, Mapping):
        old = (" (this file has only the former single 'covariance', whose meaning is "
               "ambiguous; re-run `headopt calibrate`)"
               if "covariance" in node and not any(u in node for u in UNCERTAINTIES) else "")
        problems.append(f"{where}.{uncertainty}: missing (a mapping with the 3 × 3 "
                        f"covariance of the k's){old}")
    else:
        cov = block.get("covariance")
    if not isinstance(names, Sequence) or isinstance(names, str) or not names:
        problems.append(f"{where}.names: expected a list of names, got {names!r}")
    elif list(names) != list(CUTTING_COEFFICIENT_NAMES):
        problems.append(f"{where}.names: {list(names)}, expected "
                        f"{list(CUTTING_COEFFICIENT_NAMES)} (the names of the paper_reference "
                        "set)")
    try:
        mean_arr = np.asarray(mean, dtype=float)
        if mean_arr.shape != (3,):
            problems.append(f"{where}.mean: expected 3 numbers, got {mean!r}")
    except (TypeError, ValueError):
        problems.append(f"{where}.mean: expected 3 numbers, got {mean!r}")
    if isinstance(block, Mapping):
        try:
            cov_arr = np.asarray(cov, dtype=float)
            if cov_arr.shape != (3, 3):
                problems.append(f"{where_cov}: expected a 3 × 3 matrix, got shape "
                                f"{cov_arr.shape}")
        except (TypeError, ValueError):
            problems.append(f"{where_cov}: expected a 3 × 3 matrix of numbers, got {cov!r}")
    if len(problems) > n_before:
        return None
    try:
        return JointNormal(tuple(names), mean_arr, cov_arr, units=("Pa", "Pa", "N/m"),
                           group="cutting_coefficients")
    except ValueError as exc:
        problems.append(f"{where}.{uncertainty}: {exc}")
        return None


def load_calibrated_inputs(name_or_path: str | os.PathLike = CALIBRATED_SET, *,
                           include: Sequence[str] | None = None,
                           fallback: bool = False,
                           uncertainty: Uncertainty = "population_spread") -> InputSpace:
    """Uncertain inputs from a calibrated parameter set.

    Parameters
    ----------
    name_or_path : str or path-like
        Set name under ``headopt/data/parameters`` or a YAML path (default ``calibrated_oak``).
    include : sequence of str, optional
        Inputs to keep (``stress_perpendicular``, ``stress_parallel``,
        ``cutting_coefficients`` for the joint k group, ``moisture_ratio``, or any other
        fitted quantity); default: all the file provides.
    fallback : bool
        If the file does not exist, return :func:`reference_inputs` (paper means, Wood
        Handbook CoVs) instead of raising.
    uncertainty : {"population_spread", "mean_uncertainty"}
        What to sample: the test-to-test / branch-to-branch spread (default, what a
        Monte Carlo over trees samples), or only the uncertainty of the estimated means
        (normal with the standard error of each mean, the k's with the
        ``mean_uncertainty`` covariance). The fallback has only a spread.

    Returns
    -------
    InputSpace
        Marginals, the joint k group, moisture; ``metadata`` records the file, its
        ``generated`` block and the k moisture model.

    Raises
    ------
    FileNotFoundError
        If the file is absent and ``fallback`` is False.
    CalibratedSetError
        If the file is malformed (every problem listed, with file and field).
    """
    if uncertainty not in UNCERTAINTIES:
        raise UnknownNameError("calibrated uncertainty", str(uncertainty), UNCERTAINTIES)
    path = _resolve(name_or_path)
    if not path.exists():
        if fallback:
            space = reference_inputs()
            return space.select(_expand(include, space)) if include else space
        raise FileNotFoundError(f"calibrated parameter set {path} does not exist (run "
                                "`headopt calibrate`, or pass fallback=True for the paper "
                                "means with Wood Handbook coefficients of variation)")
    try:
        pset = load_parameter_set(path)
    except ParameterSetError as exc:
        raise CalibratedSetError(str(exc)) from exc
    where = str(path)
    extra = pset.extra
    problems: list[str] = []
    inputs: list[UncertainInput] = []
    dists = extra.get("distributions")
    if not isinstance(dists, Mapping) or not dists:
        problems.append(f"{where}: extra.distributions: missing or empty (expected the fitted "
                        "family of stress_perpendicular, stress_parallel ...)")
        dists = {}
    for name, node in dists.items():
        m = _marginal(str(name), node, f"{where}: extra.distributions.{name}", problems,
                      uncertainty)
        if m is not None:
            inputs.append(m)
    moisture_model = None
    if "cutting_coefficients" in extra:
        j = _joint(extra["cutting_coefficients"], f"{where}: extra.cutting_coefficients",
                   problems, uncertainty)
        if j is not None:
            inputs.append(j)
        if isinstance(extra["cutting_coefficients"], Mapping):
            moisture_model = extra["cutting_coefficients"].get("moisture_model")
    if "moisture_ratio" in extra:
        m = _marginal("moisture_ratio", extra["moisture_ratio"],
                      f"{where}: extra.moisture_ratio", problems, uncertainty)
        if m is not None:
            inputs.append(m)
    known = {"distributions", "cutting_coefficients", "moisture_ratio"}
    if problems:
        raise CalibratedSetError("\n".join(problems))
    meta = {"source": where, "kind": "calibrated", "uncertainty": uncertainty,
            "description": pset.description,
            "moisture_model": moisture_model,
            "other_extra_keys": sorted(set(extra) - known)}
    space = InputSpace(inputs, meta)
    return space.select(_expand(include, space)) if include else space


def _expand(include: Sequence[str], space: InputSpace) -> list[str]:
    out = []
    for name in include:
        if name == "cutting_coefficients":
            out.extend(CUTTING_COEFFICIENT_NAMES)
        else:
            if name not in space.names:
                raise UnknownNameError("calibrated input", name,
                                       list(space.names) + ["cutting_coefficients"])
            out.append(name)
    return out


def _lognormal(name: str, mean: float, cov: float, unit: str) -> Marginal:
    s = float(np.sqrt(np.log1p(cov * cov)))
    return Marginal(name, "lognorm", {"s": s, "loc": 0.0, "scale": mean / np.sqrt(1 + cov * cov)},
                    unit)


def reference_inputs(*, reference: str | ParameterSet = "paper_reference",
                     variation: str | ParameterSet = "wood_handbook_green",
                     family: str = "lognorm",
                     cutting_coefficient_cov_property: str = "compression_parallel"
                     ) -> InputSpace:
    """Fallback inputs: the paper's means with Wood Handbook coefficients of variation.

    σ⊥ takes the CoV of compression perpendicular to grain (28 %), σ// that of
    compression parallel (18 %), Wood Handbook Table 5-6. The paper gives no spread of
    k_Sx, k_Sz, k_L: each takes the CoV of ``cutting_coefficient_cov_property``
    (compression parallel, 18 %, by default — an assumption: cutting across a branch
    fails the wood along its fibres), independently (diagonal covariance). The moisture
    ratio is fixed at the paper set's reference moisture.

    Parameters
    ----------
    reference : str or ParameterSet
        Set holding the means (``paper_reference``).
    variation : str or ParameterSet
        Set holding ``coefficient_of_variation.*`` (``wood_handbook_green``).
    family : {"lognorm", "norm"}
        Family of σ⊥ and σ// (lognormal by default: positive, same mean and CoV).
    cutting_coefficient_cov_property : str
        Which Wood Handbook CoV the k's take.

    Returns
    -------
    InputSpace
        ``stress_perpendicular``, ``stress_parallel``, the joint k group,
        ``moisture_ratio`` (fixed); metadata says it is the fallback and cites the sources.
    """
    ref = reference if isinstance(reference, ParameterSet) else load_parameter_set(reference)
    var = variation if isinstance(variation, ParameterSet) else load_parameter_set(variation)
    cv = var.group("coefficient_of_variation")
    cov_perp = cv["compression_perpendicular"]
    cov_par = cv["compression_parallel"]
    if cutting_coefficient_cov_property not in cv:
        raise UnknownNameError("coefficient of variation", cutting_coefficient_cov_property, cv)
    cov_k = cv[cutting_coefficient_cov_property]
    stresses = []
    for name, cov in (("stress_perpendicular", cov_perp), ("stress_parallel", cov_par)):
        mean = ref[name]
        if family == "lognorm":
            stresses.append(_lognormal(name, mean, cov, "Pa"))
        elif family == "norm":
            stresses.append(Marginal(name, "norm", {"loc": mean, "scale": cov * mean}, "Pa"))
        else:
            raise ValueError(f"family must be 'lognorm' or 'norm', got {family!r}")
    mean_k = np.array([ref[n] for n in CUTTING_COEFFICIENT_NAMES])
    joint = JointNormal(CUTTING_COEFFICIENT_NAMES, mean_k, np.diag((cov_k * mean_k) ** 2),
                        units=("Pa", "Pa", "N/m"), group="cutting_coefficients")
    moisture = Fixed("moisture_ratio", ref["reference_moisture_ratio"])
    meta = {"kind": "reference_fallback",
            "source": f"{ref.source} (means) + {var.source} (coefficients of variation)",
            "note": "paper means with Wood Handbook Table 5-6 CoVs; k's independent with the "
                    f"CoV of {cutting_coefficient_cov_property} (assumption)",
            "citations": {"means": ref.citation_of("stress_perpendicular"),
                          "variation": var.citation_of(
                              "coefficient_of_variation.compression_perpendicular")}}
    return InputSpace([*stresses, joint, moisture], meta)
