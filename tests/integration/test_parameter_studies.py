"""The shipped parameter study end to end, and its numbers recomputed from its own runs.

Reduced size (8 stems, one worker; the shipped study has 32 on two). The checks: every
design ran on the same stems as the baseline; the effects table's paired differences
and the levels table's stall shares follow from the stored per-run KPIs by an
independent computation; the design values reached the simulated heads (the motor torque
limit caps the peak roller torque of every run).
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from reportcheck import check_report
from scipy import stats

from headopt.cli import main
from headopt.uq.intervals import paired_share_interval

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("ps")
    rc = main(["run", str(ROOT / "studies" / "parameter_study.yaml"), "--reports-dir",
               str(out), "-q", "--set", "trees.count=8", "--set", "execution.workers=1"])
    assert rc == 0
    return out / "parameter_study"


def test_the_report_has_every_figure_and_table(report):
    summary = check_report(report)
    figures = set(json.loads((report / "report.json").read_text())["figures"])
    kpis = summary["kpis"]
    assert figures == {f"effect_{k}" for k in kpis} | {"map_stall_probability"}
    assert summary["method"] == "grid" and len(summary["designs"]) == 9
    assert summary["simulations"] == 10 * 8
    assert summary["baseline"]["values"] == {"roller_diameter": "350 mm",
                                             "motor_max_torque": "2500 N*m"}


def test_effects_and_levels_follow_from_the_runs(report):
    runs = pd.read_parquet(report / "results" / "runs.parquet")
    effects = pd.read_parquet(report / "results" / "effects.parquet")
    levels = pd.read_parquet(report / "results" / "levels.parquet")
    assert runs["ok"].all()
    by = {name: g.set_index("tree").sort_index() for name, g in runs.groupby("case")}
    trees = by["baseline"].index
    assert all(g.index.equals(trees) for g in by.values())  # the same stems for all
    for row in effects.itertuples():
        d = (by[row.case][row.kpi] - by["baseline"][row.kpi]).to_numpy()
        assert row.mean_difference == pytest.approx(d.mean(), rel=1e-12, abs=1e-12)
        if row.interval == "exact paired share":  # a 0/1 KPI: counted from the stems
            assert set(np.unique(d)) <= {-1.0, 0.0, 1.0}
            _, lo, hi = paired_share_interval(int(np.sum(d > 0)), int(np.sum(d < 0)), d.size)
            assert (row.ci_low, row.ci_high) == pytest.approx((lo, hi), rel=1e-12, abs=1e-15)
        elif d.std(ddof=1) > 0:
            assert row.interval == "paired t"
            half = stats.t.ppf(0.975, d.size - 1) * d.std(ddof=1) / np.sqrt(d.size)
            assert row.ci_high - row.ci_low == pytest.approx(2 * half, rel=1e-9)
    share = levels[levels["kpi"] == "stall_probability"].set_index("design")
    for name, g in by.items():
        assert share.loc[name, "mean"] == pytest.approx((g["stalls"] > 0).mean(), abs=0)
        assert share.loc[name, "low"] <= share.loc[name, "mean"] <= share.loc[name, "high"]


def test_the_design_values_reach_the_simulated_heads(report):
    runs = pd.read_parquet(report / "results" / "runs.parquet")
    designs = pd.read_parquet(report / "results" / "designs.parquet").set_index("design")
    limit = {"baseline": 2500.0, **designs["motor_max_torque"].to_dict()}
    # the torque-limited motors never exceed their own limit (1e-6 relative: round-off)
    for row in runs.itertuples():
        assert row.peak_roller_torque_Nm <= limit[row.case] * (1 + 1e-6)
    # 250 mm against 350 mm rollers at the same 2.5 kN·m: a torque-limited roller sits at
    # the limit in both, a grip-limited one turns with its feed force times its radius,
    # which the smaller roller has smaller (its c_adh is lower too, paper Fig. 11)
    small = designs[(designs["roller_diameter"] < 0.3)
                    & np.isclose(designs["motor_max_torque"], 2500.0)].index[0]
    a = runs[runs["case"] == small].set_index("tree")["peak_roller_torque_Nm"]
    b = runs[runs["case"] == "baseline"].set_index("tree")["peak_roller_torque_Nm"]
    assert (a <= b * (1 + 1e-6)).all()


def test_the_sizing_study_reads_its_curve_from_its_own_runs(tmp_path):
    rc = main(["run", str(ROOT / "studies" / "sizing.yaml"), "--reports-dir", str(tmp_path),
               "-q", "--set", "trees.count=3", "--set", "execution.workers=1"])
    assert rc == 0
    folder = tmp_path / "sizing"
    summary = check_report(folder)
    alpha = summary["sizing"]["alpha"]
    runs = pd.read_parquet(folder / "results" / "runs.parquet")
    designs = pd.read_parquet(folder / "results" / "designs.parquet")
    curve = pd.read_parquet(folder / "results" / "sizing.parquet").set_index("against")
    assert summary["sizing"]["kpi"] == "cannot_process" and alpha == 0.05
    share = (runs.assign(stalled=runs["cannot_process"] > 0).groupby("case")["stalled"].mean())
    for p, grp in designs.groupby("clamp_pressure"):
        met = [t for t, d in sorted(zip(grp["motor_max_torque"], grp["design"], strict=True))
               if share[d] <= alpha]
        expected = met[0] if met else np.nan
        assert curve.loc[p, "minimum"] == pytest.approx(expected, nan_ok=True)
    assert len(summary["sizing"]["curve"]) == 6
    # each point's sized head: its loads, and the range's lowest share where unmet
    structure = pd.read_parquet(folder / "results" / "sizing_structure.parquet")
    assert len(structure) == 6
    for point, row in zip(summary["sizing"]["curve"], structure.itertuples(), strict=True):
        assert point["best_in_range"]["share"] <= (point["share"] if point["share"] is not None
                                                   else 1.0)
        assert row.spike_utilisation == pytest.approx(row.spike_stress / 500e6)
        assert row.installed_hydraulic_power > 0 and row.clamp_force > 0
    # a higher pressure clamps harder (the same linkage)
    assert (np.diff(structure["clamp_force"]) > 0).all()
