"""Least squares with covariance, and the factor-effect (ANOVA) table."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from headopt.calibration.factors import factor_effects, level_means
from headopt.calibration.leastsq import linear_least_squares


def test_least_squares_matches_normal_equations_and_covariance():
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.uniform(0, 1e-3, 200), rng.uniform(0, 1e-4, 200),
                         rng.uniform(0, 0.05, 200)])
    beta = np.array([7.76e6, 1.8209e8, 8.527e4])
    y = x @ beta + rng.normal(0, 50.0, 200)
    fit = linear_least_squares(x, y, ["kx", "kz", "kl"])
    ref = np.linalg.solve(x.T @ x, x.T @ y)
    s2 = np.sum((y - x @ ref) ** 2) / (200 - 3)
    assert np.allclose(fit.coefficients, ref, rtol=1e-9)
    assert np.allclose(fit.covariance, s2 * np.linalg.inv(x.T @ x), rtol=1e-7)
    assert fit.dof == 197


def test_rank_deficient_design_is_refused():
    x = np.column_stack([np.arange(10.0), 2 * np.arange(10.0)])
    with pytest.raises(ValueError, match="rank deficient"):
        linear_least_squares(x, np.arange(10.0), ["a", "b"])


def _campaign(effect_debarked, rng):
    levels = {"debarked": [False, True], "spike": ["16x14", "20x14", "22x14"],
              "rows": [24, 48]}
    rows = []
    for d in levels["debarked"]:
        for s in levels["spike"]:
            for r in levels["rows"]:
                for _ in range(16):
                    y = 22.0 + (effect_debarked if d else 0.0) + rng.normal(0, 1.0)
                    rows.append({"debarked": d, "spike": s, "rows": r, "y": y})
    return pd.DataFrame(rows)


def test_balanced_anova_equals_between_level_sums_and_detects_the_effect():
    df = _campaign(1.0, np.random.default_rng(1))
    table = factor_effects(df, "y", ["debarked", "spike", "rows"])
    grand = df["y"].mean()
    for f in ("debarked", "spike", "rows"):
        g = df.groupby(f)["y"]
        ss_between = float(np.sum(g.size() * (g.mean() - grand) ** 2))
        assert table.loc[f, "sum_sq"] == pytest.approx(ss_between, rel=1e-9)
    # total SS decomposes exactly in a balanced main-effects design
    assert table["sum_sq"].sum() == pytest.approx(np.sum((df["y"] - grand) ** 2), rel=1e-9)
    assert table.loc["debarked", "p_value"] < 1e-6  # a 1-sd effect with 96 per level
    assert table.loc["debarked", "effect_range"] == pytest.approx(1.0, abs=0.3)


def test_null_factors_have_uniform_p_values():
    # with no effect at all, p-values of a factor are Uniform(0, 1): over 200 campaigns
    # the fraction below 0.05 is Binomial(200, 0.05)/200 = 0.05 +- 0.015
    rng = np.random.default_rng(2)
    p = [factor_effects(_campaign(0.0, rng), "y", ["debarked", "spike"]).loc["spike", "p_value"]
         for _ in range(200)]
    assert 0.01 <= np.mean(np.asarray(p) < 0.05) <= 0.10
    assert stats.kstest(p, "uniform").pvalue > 0.001


def test_level_means_with_intervals():
    df = _campaign(2.0, np.random.default_rng(3))
    lm = level_means(df, "y", "debarked")
    assert list(lm["n"]) == [96, 96]
    assert (lm["low"] < lm["mean"]).all() and (lm["mean"] < lm["high"]).all()
    assert lm.loc[True, "mean"] - lm.loc[False, "mean"] == pytest.approx(2.0, abs=0.4)
