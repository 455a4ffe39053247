"""Study kinds ``monte_carlo``, ``sobol`` and ``morris``: the UQ layer's analyses.

The sampling, evaluation (joblib / dask), results store (resume) and the analyses are
:mod:`headopt.uq`'s (:func:`~headopt.uq.run_monte_carlo`, :func:`~headopt.uq.run_sobol`,
:func:`~headopt.uq.run_morris`). The models are the force laws of :mod:`headopt.laws`
(c_adh of a roller, the cutting force of a branch) wrapped as vectorised UQ models;
this module maps the study onto those calls and their results onto report tables.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from headopt.study.errors import Problem
from headopt.study.kinds import KindResult, RunContext
from headopt.study.kinds.common import PAPER_REFERENCE, check_parameter_ref, material_parameters
from headopt.study.schema import SensitivitySpec, Study, UncertainInput
from headopt.study.yamlio import YamlDocument

__all__ = ["requires", "check", "run", "MODEL_INPUTS", "MODEL_OUTPUTS", "build_model",
           "build_inputs"]

#: inputs of each model and their SI units
MODEL_INPUTS = {
    "adhesion": {"stress_perpendicular": "Pa", "stress_parallel": "Pa", "clamp_force": "N",
                 "trunk_diameter": "m"},
    "cutting_load": {"cutting_coefficient_x": "Pa", "cutting_coefficient_z": "Pa",
                     "cutting_coefficient_edge": "N/m", "branch_diameter": "m",
                     "insertion_angle": "rad"},
}
MODEL_OUTPUTS = {
    "adhesion": ("c_adh", "max_feed_force_N", "body_contact"),
    "cutting_load": ("peak_force_N", "mean_force_N"),
}
_PENETRATION_POINTS = 201


def requires(study: Study | None) -> list[str]:
    """Layer API this kind calls."""
    return ["headopt.uq:run_monte_carlo", "headopt.uq:run_sobol", "headopt.uq:run_morris",
            "headopt.uq:VectorModel", "headopt.uq:Marginal",
            "headopt.laws.feeding:adhesion_coefficient_batch",
            "headopt.laws.delimbing:cutting_force"]


def _marginal_parameters(spec: UncertainInput, unit: str) -> tuple[str, dict[str, float]]:
    from headopt.params import parse_quantity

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
    if family == "triang":
        lo, mode, hi = q("low"), q("mode"), q("high")
        return "triang", {"c": (mode - lo) / (hi - lo), "loc": lo, "scale": hi - lo}
    from headopt.params import load_parameter_set

    dist = load_parameter_set(spec.parameter_set).extra["distributions"]
    return dist[spec._name]["family"], dict(dist[spec._name]["parameters"])  # type: ignore


def _input_problems(study: Study, doc: YamlDocument) -> list[Problem]:
    from headopt.params import UnitError, UnknownNameError, parse_quantity

    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    units = MODEL_INPUTS[spec.model]
    problems = []
    for name, dist in study.uncertain.items():
        where = ("uncertain", name)
        if name not in units:
            problems.append(Problem(where, str(UnknownNameError(
                f"input of model {spec.model!r}", name, units)), "one of: " + ", ".join(units),
                doc.line_of(where)))
            continue
        if dist.distribution == "calibrated":
            problems.append(Problem((*where, "distribution"), "'calibrated' inputs are read "
                                    "by the UQ layer from a calibrated set; give the family "
                                    "here", "norm, lognorm, uniform or triang",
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
                problems.append(Problem((*where, field), str(exc).lstrip(": "),
                                        f"a quantity in {units[name]}",
                                        doc.line_of((*where, field))))
        if "sd" in values and not values["sd"] > 0:
            problems.append(Problem((*where, "sd"), "must be positive", "sd > 0",
                                    doc.line_of((*where, "sd"))))
        if "low" in values and "high" in values and not values["low"] < values["high"]:
            problems.append(Problem((*where, "high"), "must be above low", "low < high",
                                    doc.line_of((*where, "high"))))
    if not study.uncertain:
        problems.append(Problem(("uncertain",), "no uncertain inputs given",
                                "one or more of: " + ", ".join(units), doc.line_of(())))
    return problems


def check(study: Study, doc: YamlDocument) -> list[Problem]:
    """Model inputs, units and outputs; sampler of the right kind; fixed values given."""
    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    problems = check_parameter_ref(study.parameters, ("parameters",), doc)
    problems += _input_problems(study, doc)
    valid_out = MODEL_OUTPUTS[spec.model]
    for i, out in enumerate(study.outputs):
        if out not in valid_out:
            from headopt.params import closest_name

            best = closest_name(out, valid_out)
            problems.append(Problem(("outputs", i), f"unknown output {out!r} of model "
                                    f"{spec.model!r}" + (f"; did you mean {best!r}?"
                                                         if best else ""),
                                    "one of: " + ", ".join(valid_out),
                                    doc.line_of(("outputs", i))))
    wanted = {"monte_carlo": ("mc", "lhs", "sobol"), "sobol": ("saltelli",),
              "morris": ("morris",)}[study.kind]
    if study.sampler is None:
        problems.append(Problem(("sampler",), f"a {study.kind} study needs a sampler",
                                f"method: {' or '.join(wanted)} and n", doc.line_of(())))
    elif study.sampler.method not in wanted:
        problems.append(Problem(("sampler", "method"), f"{study.sampler.method!r} does not "
                                f"fit a {study.kind} study", " or ".join(wanted),
                                doc.line_of(("sampler", "method"))))
    need = (("roller", "roller_diameter", "spike") if spec.model == "adhesion" else ())
    fixed = {"adhesion": ("clamp_force", "trunk_diameter"),
             "cutting_load": ("branch_diameter", "insertion_angle")}[spec.model]
    for field in need + tuple(f for f in fixed if f not in study.uncertain):
        if getattr(spec, field) is None:
            problems.append(Problem(("sensitivity", field), f"model {spec.model!r} needs "
                                    f"{field!r} (fixed, or listed under 'uncertain')",
                                    "a value", doc.line_of(("sensitivity",))))
    if spec.model == "cutting_load":
        try:
            from headopt.params import load_parameter_set

            load_parameter_set("knives").group(spec.knife)
        except KeyError as exc:
            problems.append(Problem(("sensitivity", "knife"), str(exc.args[0]),
                                    "a knife of data/parameters/knives.yaml",
                                    doc.line_of(("sensitivity", "knife"))))
    return problems


def build_inputs(study: Study) -> list[Any]:
    """The UQ layer's inputs (:class:`headopt.uq.Marginal`) of a study."""
    from headopt.uq import Marginal

    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    units = MODEL_INPUTS[spec.model]
    out = []
    for name, dist in study.uncertain.items():
        family, params = _marginal_parameters(dist, units[name])
        out.append(Marginal(name, family, params, unit=units[name]))
    return out


def _adhesion(study: Study):
    from headopt.laws.feeding import adhesion_coefficient_batch

    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    mat = material_parameters(study)
    r, spike = spec.roller, spec.spike
    assert r is not None and spike is not None
    design = {"diameter": spec.roller_diameter, "width": r.width, "rows": r.rows,
              "spikes_per_row_odd": r.spikes_per_row_odd,
              "spikes_per_row_even": r.spikes_per_row_even, "phase": r.phase,
              "spike_diameter": spike.diameter, "spike_height": spike.height,
              "front_cut_angle": r.front_cut_angle, "back_cut_angle": r.back_cut_angle}
    fixed = {"stress_perpendicular": mat["stress_perpendicular"],
             "stress_parallel": mat["stress_parallel"], "clamp_force": spec.clamp_force,
             "trunk_diameter": spec.trunk_diameter}

    def model(inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        n = len(next(iter(inputs.values())))
        v = {k: np.broadcast_to(np.asarray(inputs.get(k, fixed[k]), dtype=float), (n,))
             for k in fixed}
        res = adhesion_coefficient_batch(v["clamp_force"], v["trunk_diameter"], design,
                                         v["stress_perpendicular"], v["stress_parallel"])
        return {"c_adh": res.adhesion_coefficient, "max_feed_force_N": res.max_feed_force,
                "body_contact": res.body_contact.astype(float)}

    params = {**{k: v for k, v in fixed.items() if v is not None}, **design}
    return model, params


def _cutting(study: Study):
    from headopt.laws.delimbing import (
        CuttingCoefficients,
        KnifeGeometry,
        branch_section_axes,
        cutting_force,
    )
    from headopt.params import load_parameter_set

    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    mat = material_parameters(study)
    knife = KnifeGeometry.from_params(load_parameter_set("knives").group(spec.knife))
    fixed = {"cutting_coefficient_x": mat["cutting_coefficient_x"],
             "cutting_coefficient_z": mat["cutting_coefficient_z"],
             "cutting_coefficient_edge": mat["cutting_coefficient_edge"],
             "branch_diameter": spec.branch_diameter, "insertion_angle": spec.insertion_angle}
    fraction = np.linspace(0.0, 1.0, _PENETRATION_POINTS)

    def model(inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        n = len(next(iter(inputs.values())))
        v = {k: np.broadcast_to(np.asarray(inputs.get(k, fixed[k]), dtype=float), (n,))
             for k in fixed}
        peak, mean = np.empty(n), np.empty(n)
        for i in range(n):
            a_par, a_perp = branch_section_axes(v["branch_diameter"][i],
                                                v["insertion_angle"][i])
            coeff = CuttingCoefficients(v["cutting_coefficient_x"][i],
                                        v["cutting_coefficient_z"][i],
                                        v["cutting_coefficient_edge"][i])
            force = np.asarray(cutting_force(fraction * a_par, a_par, a_perp, knife, coeff))
            peak[i] = force.max()
            mean[i] = force.mean()
        return {"peak_force_N": peak, "mean_force_N": mean}

    return model, {k: v for k, v in fixed.items() if v is not None} | {"knife": spec.knife}


def build_model(study: Study):
    """The UQ model (:class:`headopt.uq.VectorModel`) of a sensitivity study."""
    from headopt.uq import VectorModel

    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    function, params = (_adhesion if spec.model == "adhesion" else _cutting)(study)
    return VectorModel(function, outputs=MODEL_OUTPUTS[spec.model],
                       name=f"headopt.study.{spec.model}", parameters=params)


def _bar_figure(frame: pd.DataFrame, cols: list[tuple[str, str]], title: str):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.4))
    x = np.arange(len(frame))
    width = 0.8 / len(cols)
    for j, (col, conf) in enumerate(cols):
        ax.bar(x + j * width, frame[col], width, yerr=frame[conf], capsize=3, label=col)
    ax.set_xticks(x + width * (len(cols) - 1) / 2, list(frame.index), rotation=20, fontsize=8)
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3, axis="y")
    return fig


def run(study: Study, ctx: RunContext) -> KindResult:
    """Run the study through the UQ layer; the evaluations go to its store in ``ctx``."""
    import matplotlib.pyplot as plt

    from headopt.uq import run_monte_carlo, run_morris, run_sobol, summarize

    spec: SensitivitySpec = study.sensitivity  # type: ignore[assignment]
    sampler = study.sampler
    assert sampler is not None
    model = build_model(study)
    inputs = build_inputs(study)
    outputs = list(study.outputs) or list(MODEL_OUTPUTS[spec.model])
    ex = study.execution
    common: dict[str, Any] = {"store": ctx.store_dir / "evaluations.sqlite",
                              "workers": ex.workers, "scheduler": ex.scheduler,
                              "chunk_size": ex.chunk_size,
                              "progress": False}
    ctx.progress(f"{study.kind}: model {spec.model}, {len(inputs)} inputs, n = {sampler.n}")
    tables: dict[str, pd.DataFrame] = {}
    figures: dict[str, Any] = {}
    summary: dict[str, Any] = {"model": spec.model, "seed": study.seed,
                               "sampler": sampler.method, "n": sampler.n}
    warnings: list[str] = []
    if study.kind == "monte_carlo":
        res = run_monte_carlo(model, inputs, sampler.n, study.seed, sampler=sampler.method,
                              **common)
    elif study.kind == "sobol":
        sens = run_sobol(model, inputs, sampler.n, study.seed, outputs=outputs,
                         calc_second_order=sampler.second_order,
                         num_resamples=sampler.bootstrap, **common)
        res = sens.results
        for out, idx in sens.indices.items():
            frame = idx.to_frame()
            tables[f"sobol_{out}"] = frame.reset_index()
            figures[f"sobol_{out}"] = _bar_figure(frame, [("S1", "S1_conf"), ("ST", "ST_conf")],
                                                  f"Sobol indices of {out}")
            summary[f"sobol_{out}"] = {name: {"S1": float(r.S1), "S1_conf": float(r.S1_conf),
                                              "ST": float(r.ST), "ST_conf": float(r.ST_conf)}
                                       for name, r in frame.iterrows()}
            wide = frame[(frame["S1_conf"] > 0.1) | (frame["ST_conf"] > 0.1)]
            for name in wide.index:
                warnings.append(f"Sobol index of {out} for {name} not converged: bootstrap "
                                "half-width above 0.1; increase sampler.n")
            if not np.all(np.isfinite(frame[["S1", "ST"]].to_numpy())):
                warnings.append(f"Sobol indices of {out} are not finite (constant output?)")
    else:
        sens = run_morris(model, inputs, sampler.n, study.seed, outputs=outputs,
                          num_levels=sampler.levels, num_resamples=sampler.bootstrap, **common)
        res = sens.results
        for out, idx in sens.indices.items():
            frame = idx.to_frame()
            tables[f"morris_{out}"] = frame.reset_index()
            fig, ax = plt.subplots(figsize=(5, 4))
            ax.errorbar(frame["mu_star"], frame["sigma"], xerr=frame["mu_star_conf"], fmt="o")
            for name, r in frame.iterrows():
                ax.annotate(str(name), (r["mu_star"], r["sigma"]), fontsize=8)
            ax.set_xlabel("mu* (mean |elementary effect|)")
            ax.set_ylabel("sigma")
            ax.set_title(f"Morris screening of {out}")
            ax.grid(alpha=0.3)
            figures[f"morris_{out}"] = fig
            summary[f"morris_{out}"] = {name: {"mu_star": float(r["mu_star"]),
                                               "sigma": float(r["sigma"])}
                                        for name, r in frame.iterrows()}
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
        warnings.append(f"{res.n_failed} of {len(res.frame)} samples failed: "
                        + "; ".join(f"{r} ({c})" for r, c in reasons.items()))
    ok = res.ok
    fig, axes = plt.subplots(1, len(outputs), figsize=(4 * len(outputs), 3), squeeze=False)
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
                      references=refs)
