"""Figures and tables of a parameter study: KPIs against design values, a 2-D map, sizing.

A parameter study runs designs (the baseline head with some design values changed) on
the same stems as the baseline. :func:`kpi_levels` gives each design's KPI means with
their intervals (Wilson for a 0/1 share, Student t otherwise, :mod:`headopt.uq.intervals`);
:func:`effect_figure` draws, for one KPI, its paired difference against the baseline
(95 % Student-t interval over the stems, from
:func:`headopt.report.comparison.paired_differences`) against each design value;
:func:`design_map_figure` a KPI's mean over two design values; :func:`sizing_curve` the
smallest level of one design value that meets a share target at each level of another,
with its band from the share's Clopper-Pearson bounds, and :func:`sizing_figure` draws it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from headopt._figures import subplots
from headopt.head.design import DESIGN_VALUES, design_value_shown
from headopt.uq.intervals import clopper_pearson, paired_t_interval, wilson

__all__ = ["kpi_levels", "effect_figure", "design_map_figure", "value_label", "SHARE_KPIS",
           "sizing_curve", "sizing_figure"]

#: KPIs that are a 0/1 outcome per stem (their mean is a share, Wilson interval)
SHARE_KPIS = ("stall_probability", "first_attack_stall", "cannot_process")


def value_label(name: str) -> str:
    """Axis label of a design value with the unit it is shown in."""
    shown = DESIGN_VALUES[name].shown
    return name if shown == "1" else f"{name} [{shown}]"


def _shown(name: str, values) -> np.ndarray:
    return np.array([design_value_shown(name, float(v)) for v in np.asarray(values)])


def kpi_levels(table: pd.DataFrame, kpis: Sequence[str], conf_level: float = 0.95
               ) -> pd.DataFrame:
    """Each design's mean of each KPI over its stems, with a confidence interval.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per (design, stem): ``case``, ``ok`` and the KPI columns.
    kpis : sequence of str
    conf_level : float

    Returns
    -------
    pandas.DataFrame
        ``design``, ``kpi``, ``mean``, ``low``, ``high``, ``n``, ``interval`` (Wilson
        score for the shares of :data:`SHARE_KPIS`; Student t of the mean otherwise; NaN
        bounds with fewer than two stems).
    """
    rows = []
    ok = table[table["ok"]]
    for design in dict.fromkeys(table["case"]):
        sub = ok[ok["case"] == design]
        for kpi in kpis:
            x = sub[kpi].to_numpy(dtype=float)
            x = x[np.isfinite(x)]
            if kpi in SHARE_KPIS and x.size:
                k = int((x > 0.5).sum())
                lo, hi = wilson(k, x.size, conf_level)
                mean, method = k / x.size, "wilson"
            else:
                # the t interval of a mean: paired_t_interval of the values themselves
                mean, lo, hi = paired_t_interval(x, conf_level)
                method = "student_t"
            rows.append({"design": design, "kpi": kpi, "mean": mean, "low": lo, "high": hi,
                         "n": int(x.size), "interval": method})
    return pd.DataFrame(rows)


def _panel(ax, name: str, kpi: str, designs: pd.DataFrame, diff: pd.DataFrame,
           variables: Sequence[str], baseline: Mapping[str, float], method: str) -> None:
    d = diff[diff["kpi"] == kpi].set_index("case")
    rows = designs
    if method == "one_at_a_time":
        rows = designs[designs["moved"] == name]
    others = [v for v in variables if v != name and method == "grid"]
    groups = list(rows.groupby(others, sort=True)) if others else [((), rows)]
    span = np.ptp(_shown(name, rows[name])) if len(rows) else 0.0
    for g, (key, grp) in enumerate(groups):
        grp = grp.sort_values(name)
        # lines of a grid side by side (a small offset), so their intervals stay apart
        dodge = (g - (len(groups) - 1) / 2) * 0.012 * span if len(groups) > 1 else 0.0
        x = _shown(name, grp[name]) + dodge
        sel = d.loc[grp["design"]]
        y = sel["mean_difference"].to_numpy(dtype=float)
        lo = np.nan_to_num(y - sel["ci_low"].to_numpy(dtype=float))
        hi = np.nan_to_num(sel["ci_high"].to_numpy(dtype=float) - y)
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join(f"{o} {design_value_shown(o, k):.4g}"
                          for o, k in zip(others, key, strict=True))
        ax.errorbar(x, y, yerr=np.vstack([lo, hi]), fmt="o-" if method != "lhs" else "o",
                    capsize=3, ms=4, lw=1, label=label or None)
    ax.axhline(0.0, color="k", lw=0.8)
    if np.isfinite(baseline.get(name, np.nan)):
        ax.axvline(design_value_shown(name, baseline[name]), color="grey", ls=":", lw=1,
                   label="baseline")
    ax.set_xlabel(value_label(name))
    ax.grid(alpha=0.3)
    if others and len(rows) and len(ax.get_legend_handles_labels()[0]) <= 8:
        ax.legend(fontsize=6)


def effect_figure(kpi: str, designs: pd.DataFrame, diff: pd.DataFrame,
                  variables: Sequence[str], baseline: Mapping[str, float], method: str,
                  conf_level: float = 0.95):
    """One KPI's paired difference against the baseline, against each design value.

    Parameters
    ----------
    kpi : str
    designs : pandas.DataFrame
        One row per design: ``design`` (its name), one SI column per design value, and
        for a one-at-a-time study ``moved`` (the value it moves).
    diff : pandas.DataFrame
        :func:`headopt.report.comparison.paired_differences` of the designs against the
        baseline (``case`` = design name).
    variables : sequence of str
        The design values swept.
    baseline : mapping
        The baseline head's value of each [SI] (a dotted line).
    method : {"grid", "one_at_a_time", "lhs"}
        A grid draws one line per level of the other values.
    conf_level : float

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(variables)
    fig, axes = subplots(1, n, figsize=(3.6 * n + 0.6, 3.4), squeeze=False,
                             sharey=True)
    for ax, name in zip(axes[0], variables, strict=True):
        _panel(ax, name, kpi, designs, diff, variables, baseline, method)
    axes[0][0].set_ylabel(f"{kpi}: design - baseline\n({conf_level:.0%} CI, paired by stem)",
                          fontsize=8)
    fig.suptitle(f"{kpi} against each design value", fontsize=10)
    fig.tight_layout()
    return fig


def design_map_figure(levels: pd.DataFrame, designs: pd.DataFrame, x: str, y: str, kpi: str,
                      baseline: Mapping[str, float] | None = None, title: str = ""):
    """A KPI's mean over two design values (a grid: cells; other designs: points).

    Where the designs form a full grid in ``x`` and ``y``, each cell shows the mean
    (averaged over any other design values) and, when no other value varies, its
    interval from ``levels``; otherwise each design is a point coloured by its mean.

    Parameters
    ----------
    levels : pandas.DataFrame
        :func:`kpi_levels`.
    designs : pandas.DataFrame
        As for :func:`effect_figure`.
    x, y : str
        Design values on the axes.
    kpi : str
    baseline : mapping, optional
        The baseline's values [SI] (a star).
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    lv = levels[levels["kpi"] == kpi].set_index("design")
    data = designs.set_index("design")[[x, y]].join(lv[["mean", "low", "high"]], how="inner")
    fig, ax = subplots(figsize=(6.2, 4.8))
    xs, ys = np.unique(data[x]), np.unique(data[y])
    grid = data.groupby([x, y])["mean"].mean()
    full = len(grid) == xs.size * ys.size and xs.size > 1 and ys.size > 1
    share = kpi in SHARE_KPIS
    vmin, vmax = (0.0, 1.0) if share else (None, None)
    if full:
        z = np.array([[grid[(a, b)] for a in xs] for b in ys])
        ex, ey = _edges(_shown(x, xs)), _edges(_shown(y, ys))
        mesh = ax.pcolormesh(ex, ey, z, cmap="viridis_r" if share else "viridis",
                             vmin=vmin, vmax=vmax, shading="flat")
        ax.set_xticks(_shown(x, xs))
        ax.set_yticks(_shown(y, ys))
        single = data.groupby([x, y]).size().max() == 1
        for i, b in enumerate(ys):
            for j, a in enumerate(xs):
                text = f"{z[i, j]:.3g}"
                if single:
                    row = data[(data[x] == a) & (data[y] == b)].iloc[0]
                    text += f"\n[{row['low']:.2g}, {row['high']:.2g}]"
                ax.text(_shown(x, [a])[0], _shown(y, [b])[0], text, ha="center",
                        va="center", fontsize=7, color="w" if share and z[i, j] < 0.5 else "k")
    else:
        mesh = ax.scatter(_shown(x, data[x]), _shown(y, data[y]), c=data["mean"], s=60,
                          cmap="viridis_r" if share else "viridis", vmin=vmin, vmax=vmax,
                          edgecolors="k", linewidths=0.5)
    if baseline is not None and all(np.isfinite(baseline.get(v, np.nan)) for v in (x, y)):
        ax.plot(design_value_shown(x, baseline[x]), design_value_shown(y, baseline[y]), "o",
                mfc="none", mec="r", mew=2, ms=30, label="baseline head")
        ax.legend(fontsize=7, loc="upper right", markerscale=0.4)
    fig.colorbar(mesh, ax=ax, label=f"{kpi} (mean over the stems)")
    ax.set_xlabel(value_label(x))
    ax.set_ylabel(value_label(y))
    ax.set_title(title or f"{kpi} over {x} x {y}", fontsize=9)
    fig.tight_layout()
    return fig


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges halfway between sorted cell centres (the outer ones mirrored)."""
    c = np.asarray(centres, dtype=float)
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def sizing_curve(table: pd.DataFrame, designs: pd.DataFrame, minimise: str, against: str,
                 kpi: str, alpha: float, conf_level: float = 0.95) -> pd.DataFrame:
    """The smallest ``minimise`` level whose share of stems with ``kpi`` > 0 is <= alpha.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per (design, stem): ``case``, ``ok`` and ``kpi``.
    designs : pandas.DataFrame
        One row per design: ``design`` and the SI columns ``minimise`` and ``against``
        (a grid: every pair of their levels).
    minimise, against : str
        Design values.
    kpi : str
        The per-stem outcome; a stem counts when its value is > 0.
    alpha : float
        Target share [-].
    conf_level : float
        Confidence of the one-sided Clopper-Pearson bounds [-].

    Returns
    -------
    pandas.DataFrame
        One row per ``against`` level: ``against``, ``minimum`` (the smallest level whose
        observed share is <= alpha), ``minimum_shown`` (its one-sided upper bound <=
        alpha: the designs shown to meet the target), ``minimum_not_excluded`` (its
        one-sided lower bound <= alpha: the target not excluded), NaN where no level of
        the range does; and at ``minimum``: ``share``, ``share_low`` and ``share_high``
        (its one-sided ``conf_level`` Clopper-Pearson bounds), ``stems``, ``failures``
        (stems with the outcome); and the lowest share of the range at that level
        (where the target is out of reach, how far): ``best_level`` (the smallest
        ``minimise`` level with it), ``best_share``, ``best_share_low``,
        ``best_share_high``.
    """
    ok = table[table["ok"]]
    counts = {}
    for name, grp in ok.groupby("case"):
        x = grp[kpi].to_numpy(dtype=float)
        x = x[np.isfinite(x)]
        counts[name] = (int((x > 0).sum()), int(x.size))
    rows = []
    two_sided = 2.0 * conf_level - 1.0  # its tails are the one-sided bounds at conf_level
    for a, grp in designs.groupby(against, sort=True):
        grp = grp.sort_values(minimise)
        found: dict[str, float] = {}
        at: dict[str, float] = {}
        best: dict[str, float] = {}
        for row in grp.itertuples(index=False):
            k, n = counts.get(row.design, (0, 0))
            if n == 0:
                continue
            lo, hi = clopper_pearson(k, n, two_sided)
            level = float(getattr(row, minimise))
            if not best or k / n < best["best_share"]:
                best = {"best_level": level, "best_share": k / n, "best_share_low": lo,
                        "best_share_high": hi}
            for key, share in (("minimum", k / n), ("minimum_shown", hi),
                               ("minimum_not_excluded", lo)):
                if key not in found and share <= alpha:
                    found[key] = level
                    if key == "minimum":
                        at = {"share": k / n, "share_low": lo, "share_high": hi,
                              "stems": n, "failures": k}
        rows.append({"against": float(a), **{key: found.get(key, float("nan")) for key in (
            "minimum", "minimum_shown", "minimum_not_excluded")},
            **{key: at.get(key, float("nan")) for key in (
                "share", "share_low", "share_high", "stems", "failures")},
            **{key: best.get(key, float("nan")) for key in (
                "best_level", "best_share", "best_share_low", "best_share_high")}})
    return pd.DataFrame(rows)


def sizing_figure(curve: pd.DataFrame, designs: pd.DataFrame, minimise: str, against: str,
                  kpi: str, alpha: float, conf_level: float = 0.95, title: str = ""):
    """The sizing curve: the smallest ``minimise`` against ``against``, with its band.

    The band runs from the level not excluded to the level shown to meet the target; an
    ``against`` level where no level of the range meets it is marked at the top.
    """
    fig, ax = subplots(figsize=(6.4, 5.4))
    xs = _shown(against, curve["against"])
    tested_x = _shown(against, designs[against])
    tested_y = _shown(minimise, designs[minimise])
    ax.plot(tested_x, tested_y, ".", color="0.75", ms=5, label="designs run")
    top = float(np.max(tested_y))

    def col(name):
        v = curve[name].to_numpy(dtype=float)
        return np.array([design_value_shown(minimise, x) if np.isfinite(x) else np.nan
                         for x in v])

    point, shown, open_ = col("minimum"), col("minimum_shown"), col("minimum_not_excluded")
    width = 0.35 * (np.min(np.diff(xs)) if xs.size > 1 else 1.0)
    for x, lo, hi in zip(xs, open_, shown, strict=True):
        if not np.isfinite(lo):
            continue
        up = hi if np.isfinite(hi) else top
        ax.fill_between([x - width / 2, x + width / 2], [lo, lo], [up, up], color="C0",
                        alpha=0.2, lw=0)
        if not np.isfinite(hi):
            ax.plot(x, top, "^", color="C0", ms=7)
    ax.fill_between([], [], [], color="C0", alpha=0.2,
                    label=f"band ({conf_level:.0%} one-sided Clopper-Pearson): from the "
                          "target not excluded to shown met (^: not shown in the range)")
    ax.plot(xs, point, "o-", color="C0", lw=2, label="observed minimum")
    unmet = ~np.isfinite(point)
    if unmet.any():
        ax.plot(xs[unmet], np.full(unmet.sum(), top), "x", color="C3", ms=9, mew=2,
                label="not met in the range")
    ax.set_xlabel(value_label(against))
    ax.set_ylabel(f"smallest {value_label(minimise)}")
    ax.set_title(title or f"smallest {minimise} with share({kpi} > 0) <= {alpha:g}",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.16), ncol=1,
              frameon=False)
    fig.tight_layout()
    return fig
