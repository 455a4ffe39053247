"""Study kinds ``monte_carlo``, ``sobol`` and ``morris``: the UQ layer's analyses.

The sampling, evaluation (joblib / dask), results store (resume) and the analyses are
:mod:`headopt.uq`'s (:func:`~headopt.uq.run_monte_carlo`, :func:`~headopt.uq.run_sobol`,
:func:`~headopt.uq.run_morris`), and so are the models: the UQ adapters of the force laws
(:func:`headopt.uq.models.adhesion_model`, :func:`~headopt.uq.models.cutting_load_model`,
:func:`~headopt.uq.models.stall_model`). This module maps the study onto those calls and
their results onto report tables. Inputs given as ``distribution: calibrated`` come from
:func:`headopt.uq.load_calibrated_inputs` (the fitted families of the calibrated set,
and its jointly sampled cutting coefficients as one group ``cutting_coefficients``).
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any

import numpy as np
import pandas as pd

from headopt.errors import InputError
from headopt.laws.delimbing import KnifeGeometry
from headopt.laws.feeding import RollerGeometry
from headopt.params import (
    UnitError,
    UnknownNameError,
    load_parameter_set,
    parse_quantity,
)
from headopt.progress import as_reporter
from headopt.report.numbers import counted, share_of
from headopt.sim.names import OUTCOME_KPI, UNFED_LENGTH
from headopt.study.errors import Problem, unknown_name_problem
from headopt.study.kinds import KindResult, RunContext
from headopt.study.kinds.common import (
    PAPER_REFERENCE,
    check_parameter_ref,
    material_parameters,
    store_file,
)
from headopt.study.kinds.heads import design_problems, with_design
from headopt.study.kinds.plugin_model import (
    build_plugin_model,
    is_plugin,
    plugin_inputs,
    plugin_problems,
)
from headopt.study.kinds.simulation import (
    HEAD_OVERRIDES,
    build_head,
    harvest_rule,
)
from headopt.study.kinds.tree_inputs import (
    HARVEST_INPUT_UNITS,
    TREE_INPUTS,
    drive_problems,
    morris_pool_warnings,
    seed_input,
    simulator_problems,
    tree_input,
    tree_input_problems,
)
from headopt.study.schema import SensitivitySpec, Study, UncertainInputSpec
from headopt.study.yamlio import YamlDocument
from headopt.trees import branch_population
from headopt.uq import (
    InputSpace,
    Marginal,
    load_calibrated_inputs,
    run_monte_carlo,
    run_morris,
    run_sobol,
    summarize,
)
from headopt.uq.analysis import exceedance_probability
from headopt.uq.branches import branch_inputs
from headopt.uq.calibrated import CALIBRATED_SET
from headopt.uq.execution import ExecutionOptions
from headopt.uq.models import (
    HYDRAULIC_SIMULATOR_OUTPUTS,
    SIMULATOR_OUTPUTS,
    adhesion_model,
    cutting_load_model,
    simulator_model,
    simulator_outputs,
    stall_model,
)
from headopt.uq.power import independent_resolution, is_binary, mean_half_width, share_half_width

__all__ = ["check", "run", "used_fields", "MODEL_INPUTS", "MODEL_OUTPUTS", "build_model",
           "build_inputs", "CALIBRATED_GROUP", "model_inputs"]

_ADHESION_INPUTS = {"stress_perpendicular": "Pa", "stress_parallel": "Pa", "clamp_force": "N",
                    "trunk_diameter": "m"}
_CUTTING_INPUTS = {"cutting_coefficient_x": "Pa", "cutting_coefficient_z": "Pa",
                   "cutting_coefficient_edge": "N/m", "branch_diameter": "m",
                   "insertion_angle": "rad", "moisture_ratio": "1"}
#: inputs of each model and their SI units
_SIMULATOR_INPUTS = {"stress_perpendicular": "Pa", "stress_parallel": "Pa",
                     "cutting_coefficient_x": "Pa", "cutting_coefficient_z": "Pa",
                     "cutting_coefficient_edge": "N/m", "feed_speed": "m/s",
                     "clamp_pressure.roller": "Pa", "clamp_pressure.knife": "Pa",
                     **dict.fromkeys(TREE_INPUTS, "1"), **HARVEST_INPUT_UNITS}
MODEL_INPUTS = {"adhesion": _ADHESION_INPUTS, "cutting_load": _CUTTING_INPUTS,
                "stall": _ADHESION_INPUTS | _CUTTING_INPUTS, "simulator": _SIMULATOR_INPUTS}
#: outputs of each model (those of the UQ adapters)
MODEL_OUTPUTS = {
    "adhesion": ("c_adh", "max_feed_force_N", "reference_depth_m", "body_contact"),
    "cutting_load": ("peak_force_N", "peak_penetration_m", "mean_force_N", "cut_energy_J"),
    "stall": ("c_adh", "peak_force_N", "feed_capacity_N", "stall_margin_N", "stall"),
    "simulator": SIMULATOR_OUTPUTS,  # and the hydraulic KPIs with that drive: model_outputs
}
#: the name under ``uncertain`` of the jointly sampled k's of a calibrated set
CALIBRATED_GROUP = "cutting_coefficients"
_K_NAMES = ("cutting_coefficient_x", "cutting_coefficient_z", "cutting_coefficient_edge")
_MOISTURE_KEYS = ("reference_moisture_ratio", "dry_to_green_ratio", "fibre_saturation_moisture")
_FIXED = {"adhesion": ("clamp_force", "trunk_diameter"),
          "cutting_load": ("branch_diameter", "insertion_angle"),
          "stall": ("clamp_force", "trunk_diameter", "branch_diameter", "insertion_angle"),
          "simulator": ("feed_speed",)}


#: inputs a ``distribution: species`` entry may give, and the argument of
#: :func:`headopt.uq.branches.branch_inputs` each one is
_POPULATION_INPUTS = {"branch_diameter": "diameter", "insertion_angle": "angle"}


def _marginal_parameters(spec: UncertainInputSpec, unit: str) -> tuple[str, dict[str, float]]:
    def q(field: str) -> float:
        return parse_quantity(getattr(spec, field), unit, where=field)

    family = spec.distribution
    if family == "norm":
        return "norm", {"loc": q("mean"), "scale": q("sd")}
    if family == "uniform":
        lo, hi = q("low"), q("high")
        return "uniform", {"loc": lo, "scale": hi - lo}
    if family == "lognorm":
        mean, sd = q("mean"), q("sd")
        s2 = math.log1p((sd / mean) ** 2)
        return "lognorm", {"s": math.sqrt(s2), "scale": mean / math.sqrt(1 + (sd / mean) ** 2)}
    lo, mode, hi = q("low"), q("mode"), q("high")
    return "triang", {"c": (mode - lo) / (hi - lo), "loc": lo, "scale": hi - lo}


def _calibrated_names(study: Study) -> dict[str, list[str]]:
    """Calibrated set -> the names to take from it (``cutting_coefficients`` for the k's)."""
    out: dict[str, list[str]] = defaultdict(list)
    for name, dist in study.uncertain.items():
        if dist.distribution == "calibrated":
            out[dist.parameter_set or CALIBRATED_SET].append(name)
    return dict(out)


def _sampled_names(study: Study) -> set[str]:
    names = set(study.uncertain)
    if CALIBRATED_GROUP in names:
        names = (names - {CALIBRATED_GROUP}) | set(_K_NAMES)
    return names


def model_inputs(study: Study) -> dict[str, str]:
    """Input name -> SI unit of the study's model (:data:`MODEL_INPUTS`, or the plug-in's)."""
    if is_plugin(study):
        return plugin_inputs(study)
    return MODEL_INPUTS[study.sensitivity.model]  # type: ignore[union-attr]


def _input_problems(study: Study, doc: YamlDocument) -> list[Problem]:
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    units = model_inputs(study)
    problems = []
    cutting = any(k in units for k in _K_NAMES)
    for name, dist in study.uncertain.items():
        where = ("uncertain", name)
        if name == CALIBRATED_GROUP and cutting:
            if dist.distribution != "calibrated":
                problems.append(Problem((*where, "distribution"), "the cutting coefficients "
                                        "are sampled jointly from a calibrated set",
                                        "distribution: calibrated",
                                        doc.line_of((*where, "distribution"))))
            continue
        if name not in units:
            valid = list(units) + ([CALIBRATED_GROUP] if cutting else [])
            problems.append(unknown_name_problem(where, UnknownNameError(
                f"input of model {spec.model!r}", name, valid), doc.line_of(where)))
            continue
        population = tree_input_problems(study, name, dist, doc)
        if population or name in TREE_INPUTS or dist.distribution in ("stems", "categorical"):
            problems += population
            continue
        if dist.distribution == "species":
            if name not in _POPULATION_INPUTS:
                problems.append(Problem((*where, "distribution"), "only the branch inputs "
                                        "come from a species preset",
                                        f"distribution species for {list(_POPULATION_INPUTS)}",
                                        doc.line_of((*where, "distribution"))))
                continue
            try:
                branch_population(str(dist.species))
            except (KeyError, ValueError, FileNotFoundError) as exc:
                problems.append(Problem((*where, "species"), str(exc), "a preset of "
                                        "headopt/data/species with a branch-diameter law and a "
                                        "harvest rule", doc.line_of((*where, "species"))))
            continue
        if dist.distribution == "calibrated":
            if name in _K_NAMES:
                problems.append(Problem((*where, "distribution"), "the calibrated cutting "
                                        "coefficients are sampled jointly (their covariance): "
                                        f"list '{CALIBRATED_GROUP}: {{distribution: "
                                        "calibrated}' instead of each k",
                                        f"{CALIBRATED_GROUP}: {{distribution: calibrated}}",
                                        doc.line_of((*where, "distribution"))))
            continue
        values = {}
        for field in ("mean", "sd", "low", "high", "mode"):
            value = getattr(dist, field)
            if value is None:
                continue
            try:
                values[field] = parse_quantity(value, units[name], where="")
            except UnitError as exc:
                hint = (" (a plug-in model gives an input's unit by its 'input_units' "
                        "attribute)" if is_plugin(study) and units[name] == "1" else "")
                problems.append(Problem((*where, field), str(exc).lstrip(": ") + hint,
                                        f"a quantity in {units[name]}",
                                        doc.line_of((*where, field))))
        if "sd" in values and not values["sd"] > 0:
            problems.append(Problem((*where, "sd"), "must be positive", "sd > 0",
                                    doc.line_of((*where, "sd"))))
        if "low" in values and "high" in values and not values["low"] < values["high"]:
            problems.append(Problem((*where, "high"), "must be above low", "low < high",
                                    doc.line_of((*where, "high"))))
        if dist.distribution == "lognorm" and "mean" in values and not values["mean"] > 0:
            problems.append(Problem((*where, "mean"), "must be positive for a lognormal",
                                    "mean > 0", doc.line_of((*where, "mean"))))
    for set_name, names in _calibrated_names(study).items():
        try:
            _calibrated_space(set_name, names)
        except (ValueError, FileNotFoundError) as exc:
            where = ("uncertain", names[0], "parameter_set")
            problems.append(Problem(where, str(exc), "a calibrated parameter set with those "
                                    "quantities (headopt calibrate)", doc.line_of(where)))
    if not study.uncertain:
        problems.append(Problem(("uncertain",), "no uncertain inputs given",
                                "one or more of: " + ", ".join(units), doc.line_of(())))
    return problems


def _calibrated_space(set_name: str, names: list[str]):
    return load_calibrated_inputs(set_name, include=names)


def _moisture(study: Study) -> dict[str, float] | None:
    """Moisture parameters of the k's when ``moisture_ratio`` is sampled, else None."""
    if "moisture_ratio" not in study.uncertain:
        return None
    dist = study.uncertain["moisture_ratio"]
    source = (load_parameter_set(dist.parameter_set or "calibrated_oak")
              if dist.distribution == "calibrated" else material_parameters(study))
    return {k: float(source[k]) for k in _MOISTURE_KEYS if k in source.data}


def _roller(study: Study):
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    if spec.roller is not None:
        r, spike = spec.roller, spec.spike
        assert spike is not None and spec.roller_diameter is not None
        return RollerGeometry(diameter=spec.roller_diameter, width=r.width, rows=r.rows,
                              spikes_per_row_odd=r.spikes_per_row_odd,
                              spikes_per_row_even=r.spikes_per_row_even, phase=r.phase,
                              spike_diameter=spike.diameter, spike_height=spike.height,
                              front_cut_angle=r.front_cut_angle,
                              back_cut_angle=r.back_cut_angle)
    return _study_head(study).roller_geometry()


def _study_head(study: Study):
    assert study.head is not None
    return with_design(build_head(study.head.set, {}), study.head)


def _knife(study: Study):
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    return KnifeGeometry.from_params(load_parameter_set("knives").group(spec.knife))


def model_outputs(spec: SensitivitySpec) -> tuple[str, ...]:
    """The outputs the study's model has.

    :data:`MODEL_OUTPUTS`, and for the simulator those of its drive
    (:func:`headopt.uq.models.simulator_outputs`: the hydraulic KPIs with
    ``drive: hydraulic`` only).
    """
    if spec.model == "simulator":
        return simulator_outputs(spec.drive)
    return MODEL_OUTPUTS[spec.model]


def used_fields(study: Study) -> dict[str, str]:
    """The top-level fields a ``monte_carlo``, ``sobol`` or ``morris`` study reads."""
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    used = {"sensitivity": "the model and its fixed point", "uncertain": "the inputs",
            "sampler": "the design of experiments", "outputs": "the outputs analysed",
            "parameters": "the material parameter set",
            "fidelity": "'analytic' for the closed forms, the simulator's model otherwise"}
    if spec is not None and is_plugin(study):
        del used["parameters"]
    if spec is not None and spec.model in ("adhesion", "stall", "simulator"):
        used["head"] = "the roller and motors of the head"
    if spec is not None and spec.model == "simulator":
        used["trees"] = "the species, sweep class, levels and harvest of each sample's tree"
        used["stall_outcome"] = ("which stall outcome is the study's P(stall): "
                                 "cannot_process or first_attack")
    return used


def _sampler_problems(study: Study, doc: YamlDocument) -> list[Problem]:
    wanted = {"monte_carlo": ("mc", "lhs", "sobol"), "sobol": ("saltelli",),
              "morris": ("morris",)}[study.kind]
    if study.sampler is None:
        return [Problem(("sampler",), f"a {study.kind} study needs a sampler",
                        f"method: {' or '.join(wanted)} and n", doc.line_of(()))]
    if study.sampler.method not in wanted:
        return [Problem(("sampler", "method"), f"{study.sampler.method!r} does not fit a "
                        f"{study.kind} study", " or ".join(wanted),
                        doc.line_of(("sampler", "method")))]
    return []


def _sample_size_problems(study: Study, doc: YamlDocument) -> list[Problem]:
    """``sensitivity.sample_size``: a monte_carlo study's, its KPIs among the outputs."""
    size = study.sensitivity.sample_size  # type: ignore[union-attr]
    if size is None:
        return []
    where = ("sensitivity", "sample_size")
    if study.kind != "monte_carlo":
        return [Problem(where, f"a {study.kind} design has a fixed size (its indices need "
                        "the whole design)", "no sample_size, or kind: monte_carlo",
                        doc.line_of(where))]
    problems = []
    if size.target_half_width is not None and study.sampler is not None \
            and study.sampler.method != "mc":
        problems.append(Problem((*where, "target_half_width"), f"sampler "
                                f"{study.sampler.method!r} draws another design for every "
                                "size, so batches could not keep the samples already run",
                                "sampler method: mc", doc.line_of(("sampler", "method"))))
    valid = list(study.outputs) or ([] if is_plugin(study)
                                    else list(model_outputs(study.sensitivity)))
    named = [((*where, "kpi"), size.kpi)] if size.kpi is not None else []
    named += [((*where, "differences", k), k) for k in size.differences]
    for path, out in named:
        if valid and out not in valid:
            problems.append(unknown_name_problem(path, UnknownNameError(
                "output", out, valid), doc.line_of(path)))
    return problems


def _plugin_check(study: Study, doc: YamlDocument) -> list[Problem]:
    """A plug-in model: its own problems, the inputs' (once it imports), the sampler's."""
    problems = _sampler_problems(study, doc) + _sample_size_problems(study, doc)
    try:
        plugin_inputs(study)
    except InputError:  # not importable, or malformed names: no input can be checked
        return problems + plugin_problems(study, doc, _sampled_names(study), None)
    inputs = _input_problems(study, doc)
    return (problems + inputs
            + plugin_problems(study, doc, _sampled_names(study),
                              None if inputs else build_inputs))


def check(study: Study, doc: YamlDocument) -> list[Problem]:
    """Model inputs, units and outputs; sampler of the right kind; fixed values given."""
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    if is_plugin(study):
        return _plugin_check(study, doc)
    problems = check_parameter_ref(study.parameters, ("parameters",), doc)
    problems += _input_problems(study, doc)
    valid_out = model_outputs(spec)
    for i, out in enumerate(study.outputs):
        if out not in valid_out:
            problems.append(unknown_name_problem(("outputs", i), UnknownNameError(
                f"{spec.model}-model output", out, valid_out,
                note=(" (it exists for drive 'hydraulic' only)"
                      if spec.model == "simulator" and out in HYDRAULIC_SIMULATOR_OUTPUTS
                      else "")),
                doc.line_of(("outputs", i))))
    problems += _sampler_problems(study, doc) + _sample_size_problems(study, doc)
    design_bad = study.head is not None and bool(design_problems(study.head, ("head",), doc))
    if study.head is not None:
        problems += design_problems(study.head, ("head",), doc)
    if spec.model in ("adhesion", "stall"):
        if spec.roller is None and study.head is None:
            problems.append(Problem(("sensitivity", "roller"), f"model {spec.model!r} needs "
                                    "a roller", "sensitivity.roller (+ roller_diameter, "
                                    "spike) or a top-level head", doc.line_of(("sensitivity",))))
        if spec.roller is not None:
            for field in ("roller_diameter", "spike"):
                if getattr(spec, field) is None:
                    problems.append(Problem(("sensitivity", field), f"a roller pattern needs "
                                            f"{field!r}", "a value",
                                            doc.line_of(("sensitivity",))))
        if study.head is not None and spec.roller is None and not design_bad:
            try:
                _study_head(study).roller_geometry()
            except (KeyError, ValueError, FileNotFoundError) as exc:
                msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
                problems.append(Problem(("head", "set"), str(msg), "a head in headopt/data/heads",
                                        doc.line_of(("head", "set"))))
    if spec.model == "stall" and spec.max_torque_per_roller is None and study.head is None:
        problems.append(Problem(("sensitivity", "max_torque_per_roller"), "model 'stall' "
                                "needs the motor torque limit", "a torque (2500 N*m) or a "
                                "top-level head", doc.line_of(("sensitivity",))))
    sampled = _sampled_names(study)
    for field in _FIXED[spec.model]:
        if field not in sampled and getattr(spec, field) is None:
            problems.append(Problem(("sensitivity", field), f"model {spec.model!r} needs "
                                    f"{field!r} (fixed, or listed under 'uncertain')",
                                    "a value", doc.line_of(("sensitivity",))))
    if spec.model == "simulator":
        problems += simulator_problems(study, doc)
    elif study.fidelity != "analytic":
        problems.append(Problem(("fidelity",), f"model {spec.model!r} is a closed form: "
                                f"fidelity {study.fidelity!r} would be ignored",
                                "fidelity: analytic, or sensitivity.model: simulator",
                                doc.line_of(("fidelity",))))
    if spec.model != "simulator" and spec.drive != "torque_limited":
        # only the simulator reads the drive; a named one must still exist (checked only
        # here, since the drive list costs the simulator's ~0.5 s import)
        problems += drive_problems(spec, doc)
    if spec.model in ("cutting_load", "stall"):
        try:
            _knife(study)
        except KeyError as exc:
            problems.append(Problem(("sensitivity", "knife"), str(exc.args[0]),
                                    "a knife of headopt/data/parameters/knives.yaml",
                                    doc.line_of(("sensitivity", "knife"))))
        if "moisture_ratio" in study.uncertain and not problems:
            got = _moisture(study) or {}
            missing = [k for k in _MOISTURE_KEYS if k not in got]
            if missing:
                problems.append(Problem(("uncertain", "moisture_ratio"), "a sampled moisture "
                                        f"ratio needs the moisture law's {missing} in the "
                                        "parameter set", "a parameter set with "
                                        + ", ".join(_MOISTURE_KEYS),
                                        doc.line_of(("uncertain", "moisture_ratio"))))
    return problems


def build_inputs(study: Study):
    """The UQ layer's input space (:class:`headopt.uq.InputSpace`) of a study.

    Explicit families become :class:`headopt.uq.Marginal` inputs; ``calibrated`` ones come from
    :func:`headopt.uq.load_calibrated_inputs` (the k's as their joint normal group).
    """
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    units = model_inputs(study)
    calibrated = {name: set_name for set_name, names in _calibrated_names(study).items()
                  for name in names}
    spaces = {set_name: _calibrated_space(set_name, names)
              for set_name, names in _calibrated_names(study).items()}
    out: list[Any] = []
    meta: dict[str, Any] = {}
    for name, dist in study.uncertain.items():
        if name in calibrated:
            space = spaces[calibrated[name]]
            meta[name] = dict(space.metadata)
            if name == CALIBRATED_GROUP:
                item = space[_K_NAMES[0]]
            else:
                item = space[name]
            if item not in out:
                out.append(item)
            continue
        if dist.distribution in ("stems", "categorical"):
            out.append(tree_input(name, dist))
            continue
        if dist.distribution == "species":
            out += branch_inputs(str(dist.species),
                                 **{k: (name if k == _POPULATION_INPUTS[name] else None)
                                    for k in ("diameter", "angle")})
            continue
        family, params = _marginal_parameters(dist, units[name])
        out.append(Marginal(name, family, params, unit=units[name]))
    if spec.model == "simulator":
        out += seed_input(study)
    return InputSpace(out, {"calibrated": meta} if meta else None)


def _defaults(study: Study) -> dict[str, float]:
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    mat = material_parameters(study)
    fixed: dict[str, float] = {}
    names = MODEL_INPUTS[spec.model]
    for key in ("stress_perpendicular", "stress_parallel", *_K_NAMES):
        if key in names:
            fixed[key] = float(mat[key])
    for key in _FIXED[spec.model]:
        if getattr(spec, key) is not None:
            fixed[key] = float(getattr(spec, key))
    sampled = _sampled_names(study)
    return {k: v for k, v in fixed.items() if k not in sampled}


def build_model(study: Study):
    """The UQ model of a sensitivity study.

    One of the adapters of :mod:`headopt.uq.models`, or the study's plug-in
    (:func:`headopt.uq.plugin.plugin_model`).
    """
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    if is_plugin(study):
        return build_plugin_model(study, build_inputs(study))
    if spec.model == "simulator":
        return _simulator(study, simulator_model)
    defaults = _defaults(study)
    if spec.model == "adhesion":
        return adhesion_model(_roller(study), defaults=defaults, method=spec.method)
    if spec.model == "cutting_load":
        return cutting_load_model(_knife(study), defaults=defaults, moisture=_moisture(study))
    torque = spec.max_torque_per_roller
    if torque is None:
        torque = _study_head(study).drive.max_torque_per_roller
    return stall_model(_roller(study), _knife(study), max_torque_per_roller=torque,
                       rollers=spec.rollers, defaults=defaults, moisture=_moisture(study),
                       method=spec.method)


def _simulator(study: Study, simulator_model):
    """The simulator adapter: the study's head, fidelity, drive, trees and material set."""
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    assert study.head is not None and study.trees is not None
    overrides = {k: parse_quantity(v, HEAD_OVERRIDES[k], where=k,
                                   allow_bare=HEAD_OVERRIDES[k] == "1")
                 for k, v in study.head.overrides.items()}
    head = with_design(build_head(study.head.set, overrides), study.head)
    defaults: dict[str, Any] = {"species": study.trees.species}
    if study.trees.sweep_class is not None:
        defaults["sweep_class"] = study.trees.sweep_class
    if "feed_speed" not in study.uncertain:
        defaults["feed_speed"] = float(spec.feed_speed)  # type: ignore[arg-type]
    tree_options: dict[str, Any] = {"levels": study.trees.levels}
    # as harvested when trees.harvest says so (the simulation kind's rule, from the preset
    # with the study's stated changes); whole trees otherwise
    rule = harvest_rule(study)
    if rule is not None:
        tree_options["harvest"] = rule
    return simulator_model(head, fidelity=study.fidelity, drive=spec.drive, defaults=defaults,
                           params={k: float(v) for k, v in material_parameters(study).items()},
                           tree_options=tree_options)


def _undefined_warnings(sens: Any, method: str, key: str, summary: dict[str, Any],
                        warnings: list[str]) -> None:
    """Say which outputs have no indices since some samples leave them undefined."""
    n = len(sens.results.frame)
    for out, count in sens.undefined.items():
        warnings.append(f"{out} is undefined in {count} of {n} samples (stems the head fed "
                        f"less than {UNFED_LENGTH * 1e3:.0f} mm of), so it has no {method} "
                        "indices; its statistics are over the samples that define it")
        summary[f"{key}_{out}"] = {"undefined_in": count}


def _half_width(values: np.ndarray) -> float:
    """95 % half-width of the mean of ``values`` (the Wilson one for a 0/1 outcome)."""
    x = values[np.isfinite(values)]
    if x.size < 2:
        return float("inf")
    if is_binary(x):
        return share_half_width(int(x.sum()), int(x.size))
    return mean_half_width(float(np.std(x, ddof=1)), int(x.size))


def _monte_carlo(study: Study, model, inputs, outputs: list[str], common: dict,
                 ctx: RunContext, summary: dict, notes: list, warnings: list):
    """The Monte Carlo runs, in batches to a target half-width; what their size resolves.

    With ``sensitivity.sample_size.target_half_width`` the plain Monte Carlo design
    (whose first n samples are the same for any larger n, and are reused from the
    store) grows by ``batch`` samples until the 95 % half-width of the mean of ``kpi``
    reaches the target or ``max`` samples. Every output gets the statement of
    :func:`headopt.uq.power.independent_resolution`.
    """
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    sampler = study.sampler
    assert sampler is not None
    size = spec.sample_size
    n = sampler.n
    batches: list[dict[str, Any]] = []
    while True:
        res = run_monte_carlo(model, inputs, n, study.seed, sampler=sampler.method, **common)
        if size is None or size.target_half_width is None:
            break
        kpi = size.kpi or outputs[0]
        half = _half_width(res.ok[kpi].to_numpy(dtype=float))
        batches.append({"samples": n, "half_width": half if np.isfinite(half) else None})
        if half <= size.target_half_width or n >= size.max:
            break
        n = min(n + size.batch, size.max)
        ctx.progress(f"half-width of the mean of {kpi} {half:.3g} > "
                     f"{size.target_half_width:g}: {counted(n, 'sample')}")
    if batches:
        reached = batches[-1]["half_width"] is not None and \
            batches[-1]["half_width"] <= size.target_half_width  # type: ignore[union-attr]
        summary["sample_size"] = {"kpi": size.kpi or outputs[0],  # type: ignore[union-attr]
                                  "target_half_width": size.target_half_width,  # type: ignore
                                  "batch": size.batch, "max": size.max,  # type: ignore
                                  "reached": reached, "batches": batches, "seed": study.seed}
        if not reached:
            warnings.append(f"the target half-width was not reached with {n} samples "
                            "(sample_size.max); raise it")
    asked = dict(size.differences) if size is not None else {}
    resolutions = {out: independent_resolution(res.ok[out].to_numpy(dtype=float),
                                               asked.get(out)) for out in outputs}
    summary["resolution"] = {out: r.as_dict() for out, r in resolutions.items()}
    notes.append("Sample size: " + "; ".join(
        r.sentence(out, "samples", "this study") for out, r in resolutions.items()) + ".")
    return res


def run(study: Study, ctx: RunContext) -> KindResult:
    """Run the study through the UQ layer; the evaluations go to its store in ``ctx``."""
    # the figures load when the study runs, not when it is validated
    from headopt._figures import subplots
    from headopt.uq.figures import morris_figure, sobol_figure

    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    sampler = study.sampler
    assert sampler is not None
    model = build_model(study)
    inputs = build_inputs(study)
    outputs = list(study.outputs) or list(model.outputs if is_plugin(study)
                                          else model_outputs(spec))
    if spec.model == "simulator" and OUTCOME_KPI[study.stall_outcome] not in outputs:
        outputs.append(OUTCOME_KPI[study.stall_outcome])  # the study's P(stall)
    ex = study.execution
    common = {"execution": ExecutionOptions(store=store_file(ctx), workers=ex.workers,
                                            scheduler=ex.scheduler, chunk_size=ex.chunk_size,
                                            progress=as_reporter(ctx.progress))}
    ctx.progress(f"{study.kind}: model {spec.model}, {inputs.dim} inputs, n = {sampler.n}")
    if spec.model == "simulator":
        # compile the simulator here, saying so, rather than silently in the first sample
        from headopt.sim.warmup import prepare

        prepare(study.fidelity, ctx.progress)
    tables: dict[str, pd.DataFrame] = {}
    figures: dict[str, Any] = {}
    summary: dict[str, Any] = {"model": spec.model, "seed": study.seed,
                               "sampler": sampler.method, "n": sampler.n}
    warnings: list[str] = morris_pool_warnings(study)
    notes: list[str] = []
    if study.kind == "monte_carlo":
        res = _monte_carlo(study, model, inputs, outputs, common, ctx, summary, notes,
                           warnings)
    elif study.kind == "sobol":
        sens = run_sobol(model, inputs, sampler.n, study.seed, outputs=outputs,
                         calc_second_order=sampler.second_order,
                         num_resamples=sampler.bootstrap, **common)
        res = sens.results
        for out, idx in sens.indices.items():
            frame = idx.ranked()
            tables[f"sobol_{out}"] = frame.reset_index()
            figures[f"sobol_{out}"] = sobol_figure(idx)
            summary[f"sobol_{out}"] = {name: {"S1": float(r.S1), "S1_conf": float(r.S1_conf),
                                              "ST": float(r.ST), "ST_conf": float(r.ST_conf)}
                                       for name, r in frame.iterrows()}
            notes.append(f"Ranking of {out} by the total index ST (S1; ± the {idx.conf_level:.0%}"
                         " bootstrap half-widths): " + "; ".join(
                             f"{name} {r.ST:.3g} ± {r.ST_conf:.2g} ({r.S1:.3g} ± {r.S1_conf:.2g})"
                             for name, r in frame.iterrows()) + ".")
            wide = frame[(frame["S1_conf"] > 0.1) | (frame["ST_conf"] > 0.1)]
            for name in wide.index:
                warnings.append(f"Sobol index of {out} for {name} not converged: bootstrap "
                                "half-width above 0.1; increase sampler.n")
            if not np.all(np.isfinite(frame[["S1", "ST"]].to_numpy())):
                warnings.append(f"Sobol indices of {out} are not finite (constant output?)")
        for out, value in sens.constant.items():
            warnings.append(f"{out} is {value:.6g} in every sample: it varies with no input, "
                            "so it has no Sobol indices")
            summary[f"sobol_{out}"] = {"constant": value}
        _undefined_warnings(sens, "Sobol", "sobol", summary, warnings)
    else:
        sens = run_morris(model, inputs, sampler.n, study.seed, outputs=outputs,
                          num_levels=sampler.levels, num_resamples=sampler.bootstrap, **common)
        res = sens.results
        for out, idx in sens.indices.items():
            frame = idx.ranked()
            tables[f"morris_{out}"] = frame.reset_index()
            figures[f"morris_{out}"] = morris_figure(idx)
            # SALib gives no sigma for a group of several inputs moved together (NaN)
            summary[f"morris_{out}"] = {name: {k: float(r[k]) if np.isfinite(r[k]) else None
                                               for k in ("mu", "mu_star", "mu_star_conf",
                                                         "sigma")}
                                        for name, r in frame.iterrows()}
            notes.append(f"Ranking of {out} by mu* (± its {idx.conf_level:.0%} bootstrap "
                         "half-width; sigma, none for a group of inputs moved together): "
                         + "; ".join(
                             f"{name} {r.mu_star:.3g} ± {r.mu_star_conf:.2g} "
                             f"({r.sigma:.3g})".replace("(nan)", "(none)")
                             for name, r in frame.iterrows()) + ".")
        _undefined_warnings(sens, "Morris", "morris", summary, warnings)
    stats = summarize(res, outputs)
    tables["statistics"] = stats.reset_index()
    tables["samples"] = res.frame
    summary["evaluations"] = len(res.frame)
    summary["failed"] = res.n_failed
    summary["reused_from_store"] = int(res.frame["reused"].sum())
    summary["statistics"] = {str(k): {c: float(v) for c, v in row.items()
                                      if isinstance(v, (int, float, np.floating))
                                      and np.isfinite(v)}  # open intervals: in the table
                             for k, row in stats.iterrows()}
    if res.n_failed:
        reasons = res.failures()["reason"].value_counts().head(3)
        warnings.append(f"{share_of(res.n_failed, len(res.frame), 'sample')} failed: "
                        + "; ".join(f"{r} ({c})" for r, c in reasons.items()))
    ok = res.ok
    thresholds: dict[str, float] = {}
    if spec.threshold is not None:
        thresholds = {out: spec.threshold for out in outputs}
    elif spec.model == "simulator":
        # the stall shares: P(at least one stall) = the first attack failed somewhere,
        # and P(cannot process), each with its Wilson interval
        thresholds = {k: 0.5 for k in ("stalls", *OUTCOME_KPI.values()) if k in outputs}
    for out, limit in thresholds.items():
        est = exceedance_probability(ok[out].to_numpy(dtype=float), limit)
        summary.setdefault("exceedance", {})[out] = {"threshold": limit, **est.as_dict()}
    chosen = OUTCOME_KPI[study.stall_outcome]
    if spec.model == "simulator" and chosen in thresholds:
        summary["stall_outcome"] = {"outcome": study.stall_outcome, "kpi": chosen,
                                    **summary["exceedance"][chosen]}
    fig, axes = subplots(1, len(outputs), figsize=(4 * len(outputs), 3), squeeze=False)
    for ax, out in zip(axes[0], outputs, strict=True):
        ax.hist(ok[out].to_numpy(dtype=float), bins=30)
        ax.set_xlabel(out)
        ax.set_ylabel("samples")
    fig.tight_layout()
    figures["histograms"] = fig
    refs = [PAPER_REFERENCE, "Saltelli, A. et al. (2010) Variance based sensitivity analysis "
            "of model output, Comput. Phys. Commun. 181; Morris, M. D. (1991) Technometrics "
            "33(2); computed with SALib (Herman & Usher 2017, JOSS 2(9))."]
    return KindResult(tables=tables, figures=figures, summary=summary, warnings=warnings,
                      references=refs, notes=notes)


def headline(summary: dict) -> list[str]:
    """Each output's mean with its interval, the stall shares, the inputs that matter most.

    See :func:`headopt.report.answers.sensitivity_answer`.
    """
    from headopt.report.answers import sensitivity_answer

    return sensitivity_answer(summary)
