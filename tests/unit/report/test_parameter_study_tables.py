"""The parameter study's tables from per-stem outcomes: levels and the sizing curve.

The outcomes are made up (0/1 per stem), so every share and bound is known: the
Clopper-Pearson bounds are checked against scipy's beta quantiles directly.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from headopt.report.parameter_study import kpi_levels, sizing_curve

PRESSURES = (12e6, 20e6)
TORQUES = (2000.0, 3000.0, 4000.0)
#: stems with the outcome per design (20 stems each): the share falls with the torque at
#: 20 MPa, never reaches 0.3 at 12 MPa
FAILURES = {(12e6, 2000.0): 14, (12e6, 3000.0): 12, (12e6, 4000.0): 9,
            (20e6, 2000.0): 10, (20e6, 3000.0): 5, (20e6, 4000.0): 1}
N = 20


def _tables():
    designs, rows = [], []
    for i, ((p, t), k) in enumerate(FAILURES.items()):
        name = f"d{i:03d}"
        designs.append({"design": name, "clamp_pressure": p, "motor_max_torque": t})
        for j in range(N):
            rows.append({"case": name, "tree": j, "ok": True,
                         "stall_probability": float(j < k), "stalls": float(j < k) * 2})
    return pd.DataFrame(rows), pd.DataFrame(designs)


def _upper(k, n, c=0.95):
    return 1.0 if k == n else stats.beta.ppf(c, k + 1, n - k)


def _lower(k, n, c=0.95):
    return 0.0 if k == 0 else stats.beta.ppf(1 - c, k, n - k + 1)


def test_the_smallest_torque_and_its_band_follow_the_bounds():
    table, designs = _tables()
    alpha = 0.3
    curve = sizing_curve(table, designs, "motor_max_torque", "clamp_pressure",
                         "stall_probability", alpha).set_index("against")
    for p in PRESSURES:
        ks = {t: FAILURES[(p, t)] for t in TORQUES}
        first = [t for t in TORQUES if ks[t] / N <= alpha]
        shown = [t for t in TORQUES if _upper(ks[t], N) <= alpha]
        open_ = [t for t in TORQUES if _lower(ks[t], N) <= alpha]
        row = curve.loc[p]
        for key, found in (("minimum", first), ("minimum_shown", shown),
                           ("minimum_not_excluded", open_)):
            if found:
                assert row[key] == found[0], (p, key)
            else:
                assert np.isnan(row[key]), (p, key)
    # at 20 MPa: 5/20 = 0.25 <= 0.3 at 3 kN·m, shown only at 4 kN·m (1/20: upper 0.216)
    assert curve.loc[20e6, "minimum"] == 3000.0
    assert curve.loc[20e6, "minimum_shown"] == 4000.0
    assert curve.loc[20e6, "share_high"] == pytest.approx(_upper(5, N), rel=1e-9)
    assert curve.loc[20e6, "share_low"] == pytest.approx(_lower(5, N), rel=1e-9)
    assert np.isnan(curve.loc[12e6, "minimum"])
    # a count KPI counts a stem with any (> 0): the same curve
    counts = sizing_curve(table, designs, "motor_max_torque", "clamp_pressure", "stalls",
                          alpha).set_index("against")
    pd.testing.assert_frame_equal(curve, counts)


def test_levels_give_the_share_with_wilson_and_means_with_t():
    table, _ = _tables()
    lv = kpi_levels(table, ["stall_probability", "stalls"]).set_index(["design", "kpi"])
    share = lv.loc[("d003", "stall_probability")]
    assert share["mean"] == 10 / N and share["interval"] == "wilson"
    z = stats.norm.isf(0.025)
    p = 0.5
    half = z * np.sqrt(p * (1 - p) / N + z * z / (4 * N * N)) / (1 + z * z / N)
    assert share["high"] - share["low"] == pytest.approx(2 * half, rel=1e-12)
    mean = lv.loc[("d003", "stalls")]
    x = np.array([2.0] * 10 + [0.0] * 10)
    t_half = stats.t.ppf(0.975, N - 1) * x.std(ddof=1) / np.sqrt(N)
    assert mean["mean"] == pytest.approx(1.0, rel=1e-15)
    assert mean["high"] - mean["low"] == pytest.approx(2 * t_half, rel=1e-12)


def test_the_outcome_shares_get_wilson_intervals_inside_zero_and_one():
    """cannot_process and first_attack_stall are 0/1 per stem, as stall_probability is:
    their levels are shares with the Wilson interval, never a t interval below 0 (1 of 20
    stems: the t interval's lower end would be -0.05)."""
    table, _ = _tables()
    table["cannot_process"] = table["stall_probability"]
    table["first_attack_stall"] = table["stall_probability"]
    lv = kpi_levels(table, ["stall_probability", "cannot_process", "first_attack_stall"])
    lv = lv.set_index(["design", "kpi"])
    for kpi in ("cannot_process", "first_attack_stall"):
        for design in ("d000", "d005"):
            got, ref = lv.loc[(design, kpi)], lv.loc[(design, "stall_probability")]
            assert got["interval"] == "wilson"
            assert (got["mean"], got["low"], got["high"]) == (ref["mean"], ref["low"],
                                                              ref["high"])
        row = lv.loc[("d005", kpi)]  # 1 of 20
        assert 0.0 < row["low"] < row["mean"] == 1 / N < row["high"] < 1.0
