"""Study kinds ``simulation`` and ``design_comparison``: named cases on the same trees.

Each case is a head (named set + overrides), a drive (``ideal`` speed control or
``torque_limited``) and a feed speed; every case runs on the same generated trees, so a
comparison (one-piece against articulated frame, ideal against torque-limited drive)
differs only by the design. The science is :func:`headopt.sim.simulate` on trees from
:func:`headopt.trees.generate_population`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from headopt.study.errors import Problem
from headopt.study.kinds import KindResult, RunContext
from headopt.study.kinds.common import PAPER_REFERENCE, check_parameter_ref, material_parameters
from headopt.study.schema import Case, SimulationSpec, Study
from headopt.study.yamlio import YamlDocument

__all__ = ["requires", "check", "run", "KPI_NAMES"]

KPI_NAMES = ("delimbing_time_s", "mean_speed_m_s", "peak_power_kW", "mean_power_kW",
             "peak_roller_torque_Nm", "energy_per_metre_kJ_m", "stalls", "slip_fraction",
             "branches_uncut")


def _spec(study: Study) -> SimulationSpec:
    return study.simulation if study.kind == "simulation" else study.comparison  # type: ignore


def _block(study: Study) -> str:
    return "simulation" if study.kind == "simulation" else "comparison"


def requires(study: Study) -> list[str]:
    """Layer API this kind calls."""
    return ["headopt.sim:load_head", "headopt.sim:simulate",
            "headopt.trees:generate_population"]


def check(study: Study, doc: YamlDocument) -> list[Problem]:
    """The heads exist, the trees are given, the material set and overrides are valid."""
    problems = check_parameter_ref(study.parameters, ("parameters",), doc)
    if study.trees is None:
        problems.append(Problem(("trees",), f"a {study.kind} study needs a tree population",
                                "a 'trees:' mapping (species, count, ...)", None))
    spec = _spec(study)
    for name, case in spec.cases.items():
        ref = case.head or study.head
        where = (_block(study), "cases", name, "head") if case.head else ("head",)
        if ref is None:
            problems.append(Problem((_block(study), "cases", name), "no head given",
                                    "a top-level 'head:' or a 'head:' in the case",
                                    doc.line_of((_block(study), "cases", name))))
            continue
        try:
            _head(ref)
        except (KeyError, ValueError, FileNotFoundError) as exc:
            msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
            problems.append(Problem(where, str(msg), "a head in data/heads with valid "
                                    "overrides", doc.line_of(where)))
    if study.fidelity == "analytic":
        problems.append(Problem(("fidelity",), "a simulation needs a simulator fidelity",
                                "'planar' or 'reduced'", doc.line_of(("fidelity",))))
    return problems


def _head(ref):
    from headopt.sim import load_head

    head = load_head(ref.set)
    if ref.overrides:
        head = head.with_overrides(dict(ref.overrides))
    return head


def _trees(study: Study) -> list[Any]:
    from headopt.trees import generate_population

    t = study.trees
    assert t is not None
    spec: dict[str, Any] = {"species": t.species}
    for key in ("sweep_class", "flexuosity", "length"):
        if getattr(t, key) is not None:
            spec[key] = getattr(t, key)
    for key in ("dbh", "height"):
        rng = getattr(t, key)
        if rng is not None:
            spec[key] = (rng.min, rng.max)
    seed = t.seed if t.seed is not None else study.seed
    return generate_population(spec, t.count, seed)


def _one(head, tree, case: Case, spec: SimulationSpec, fidelity: str, params) -> Any:
    from headopt.sim import simulate

    kwargs: dict[str, Any] = {"feed_speed": case.feed_speed or spec.feed_speed,
                              "fidelity": case.fidelity or fidelity, "drive": case.drive,
                              "params": params}
    if spec.dt is not None:
        kwargs["dt"] = spec.dt
    return simulate(head, tree, **kwargs)


def run(study: Study, ctx: RunContext) -> KindResult:
    """Simulate every case on every tree; tabulate KPIs, plot the first tree's traces."""
    import matplotlib.pyplot as plt
    from joblib import Parallel, delayed

    spec = _spec(study)
    params = material_parameters(study)
    trees = _trees(study)
    heads = {name: _head(case.head or study.head) for name, case in spec.cases.items()}
    jobs = [(name, i) for name in spec.cases for i in range(len(trees))]
    ctx.progress(f"{len(jobs)} simulations ({len(spec.cases)} cases x {len(trees)} trees, "
                 f"{study.execution.workers} worker(s))")
    results = Parallel(n_jobs=study.execution.workers)(
        delayed(_one)(heads[name], trees[i], spec.cases[name], spec, study.fidelity, params)
        for name, i in jobs)
    rows, warnings = [], []
    first: dict[str, Any] = {}
    for (name, i), res in zip(jobs, results, strict=True):
        row: dict[str, Any] = {"case": name, "tree": i, "ok": bool(res.ok),
                               "failure_reason": res.failure_reason or ""}
        row.update({k: float(v) for k, v in res.kpis.items()})
        rows.append(row)
        if not res.ok:
            warnings.append(f"case {name}, tree {i}: simulation failed ({res.failure_reason})")
        first.setdefault(name, res)
    table = pd.DataFrame(rows)
    summary: dict[str, Any] = {}
    for name in spec.cases:
        sub = table[table["case"] == name]
        kpi_cols = [c for c in sub.columns if c not in ("case", "tree", "ok", "failure_reason")]
        summary[name] = {c: float(np.mean(sub[c])) for c in kpi_cols}
        summary[name]["trees"] = len(sub)
        summary[name]["failed"] = int((~sub["ok"]).sum())
    figures = {}
    for name, res in first.items():
        ts = res.timeseries
        groups = [("force", "knife force [kN]", 1e-3), ("power", "power [kW]", 1e-3),
                  ("torque", "roller torque [N·m]", 1.0)]
        present = [(key, label, scale) for key, label, scale in groups
                   if any(key in c for c in ts.columns)]
        if not present or "t" not in ts.columns and "time_s" not in ts.columns:
            continue
        tcol = "time_s" if "time_s" in ts.columns else "t"
        fig, axes = plt.subplots(len(present), 1, figsize=(7, 2.3 * len(present)),
                                 sharex=True, squeeze=False)
        for ax, (key, label, scale) in zip(axes[:, 0], present, strict=True):
            for col in [c for c in ts.columns if key in c]:
                ax.plot(ts[tcol], ts[col] * (1e-3 if col.endswith(("_N", "_W")) else scale),
                        lw=0.8, label=col)
            ax.set_ylabel(label)
            ax.legend(fontsize=6, ncol=3)
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(f"{name}: tree 0")
        figures[f"traces_{name}"] = fig
    kpis = [k for k in KPI_NAMES if k in table.columns]
    if kpis and len(spec.cases) > 1:
        fig, axes = plt.subplots(1, len(kpis), figsize=(2.2 * len(kpis), 3), squeeze=False)
        for ax, k in zip(axes[0], kpis, strict=True):
            means = [summary[n][k] for n in spec.cases]
            ax.bar(range(len(means)), means)
            ax.set_xticks(range(len(means)), list(spec.cases), rotation=30, fontsize=7)
            ax.set_title(k, fontsize=8)
        fig.tight_layout()
        figures["kpi_comparison"] = fig
    return KindResult(tables={"kpis": table}, figures=figures, summary=summary,
                      warnings=warnings, references=[PAPER_REFERENCE],
                      notes=["Each case runs on the same generated trees (same seed), so "
                             "the cases differ only by head, drive and feed speed."])
