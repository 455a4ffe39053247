"""The k's as random effects: per-curve spread, and an honest uncertainty of the mean.

The generated campaigns come from ``scripts/generate_campaign.py`` (the same
generator as the shipped stand-in), each curve a branch with its own k's drawn around
the Table 2 means with the generator's stated curve-to-curve CoVs.
"""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from headopt.calibration.cutting import (
    K_NAMES,
    REGRESSORS,
    fit_cutting_coefficients,
    fit_pooled,
)
from headopt.calibration.pipeline import calibrate_cutting
from headopt.calibration.records import CUTTING, KNIVES, read_records, write_records
from headopt.laws.delimbing import (
    KnifeGeometry,
    branch_section_axes,
    cut_area_x,
    cut_area_z,
    cutting_coefficients,
    equivalent_edge_length,
)

ROOT = Path(__file__).resolve().parents[3]
_spec = importlib.util.spec_from_file_location(
    "generate_campaign", ROOT / "scripts" / "generate_campaign.py")
gen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gen)

TRUTH, SPREAD_COV = gen.cutting_truth()
MEAN_K = np.array([TRUTH[k] for k in K_NAMES])
SPREAD_SD = np.array([SPREAD_COV[k] for k in K_NAMES]) * MEAN_K
N_CAMPAIGNS = 50


def _campaign_fit(i: int, folder: Path):
    """Campaign i (20 points per curve, 64 curves) through the records and the fit."""
    rng, spread_rng = (np.random.default_rng(s)
                       for s in np.random.SeedSequence([7, i]).spawn(2))
    curves, knives, _ = gen.cutting_campaign(rng, spread_rng, TRUTH, SPREAD_COV,
                                             points_per_curve=20)
    write_records(folder / "cutting_curves.csv", CUTTING, curves, gen.CUTTING_UNITS,
                  ["generated for a test"])
    write_records(folder / "knives.csv", KNIVES, knives, gen.KNIFE_UNITS,
                  ["generated for a test"])
    _, cut = calibrate_cutting(read_records(folder / "cutting_curves.csv", "cutting"),
                               read_records(folder / "knives.csv", "knives"), [])
    return cut


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    folder = tmp_path_factory.mktemp("campaigns")
    return [_campaign_fit(i, folder) for i in range(N_CAMPAIGNS)]


@pytest.mark.slow
def test_mean_intervals_cover_the_truth_at_their_stated_rate(campaigns):
    # 50 campaigns x 3 k's = 150 stated 95 % intervals. If they are right the count that
    # covers is ~Binomial(150, 0.95) (the k's' estimates are nearly uncorrelated: the
    # generator draws them independently): mean 142.5, sd 2.7. The band 90-99 % of the
    # brief is 135..148; a right method falls below it with probability 0.0036 and
    # above with 0.0041. Each k alone: >= 43 of 50 (86 %), P(<= 42 | 0.95) = 0.003.
    inside = np.array([(c.mean_intervals(0.95)[:, 0] <= MEAN_K)
                       & (MEAN_K <= c.mean_intervals(0.95)[:, 1]) for c in campaigns])
    assert 135 <= inside.sum() <= 148, inside.sum(axis=0)
    assert np.all(inside.sum(axis=0) >= 43), inside.sum(axis=0)


@pytest.mark.slow
def test_point_independent_covariance_does_not_cover(campaigns):
    # the former route: one least-squares fit over all points with s^2 (J^T J)^-1. Its
    # 95 % intervals cover the truth in about half of the campaigns (73 of 150 at these
    # seeds); at a true 95 % the chance of <= 110 of 150 is below 1e-20
    inside = np.array([np.abs(c.pooled.mean - MEAN_K)
                       <= stats.norm.ppf(0.975)
                       * np.sqrt(np.diag(c.pooled.point_independent_covariance))
                       for c in campaigns])
    assert inside.sum() <= 110, inside.sum(axis=0)


@pytest.mark.slow
def test_spread_intervals_cover_the_generators_spread(campaigns):
    # the same binomial band for the 150 intervals of the spread sd's
    inside = np.array([(c.spread.sd_intervals[:, 0] <= SPREAD_SD)
                       & (SPREAD_SD <= c.spread.sd_intervals[:, 1]) for c in campaigns])
    assert 135 <= inside.sum() <= 148, inside.sum(axis=0)
    # and the spread is not the uncertainty of the mean: sd / se ~ sqrt(64) = 8
    ratio = np.array([c.spread.sd / c.mean_se for c in campaigns])
    assert 6.0 < np.median(ratio) < 10.0


def test_shipped_campaign_recovers_the_generators_spread_and_mean():
    ex = []
    folder = ROOT / "src" / "headopt" / "data" / "experiments"
    _, cut = calibrate_cutting(read_records(folder / "cutting_curves.csv", "cutting"),
                               read_records(folder / "knives.csv", "knives"), ex)
    lo, hi = cut.spread.sd_intervals.T
    assert np.all((lo <= SPREAD_SD) & (SPREAD_SD <= hi)), (lo, SPREAD_SD, hi)
    ci = cut.mean_intervals(0.95)
    assert np.all((ci[:, 0] <= MEAN_K) & (MEAN_K <= ci[:, 1])), (ci, MEAN_K)
    # against the branches the generator actually drew (its truth file): the estimate
    # of the mean misses their average only by the within-curve noise and the error of
    # the fitted R (a few 0.1 %), far below the standard error of the mean (~2 %)
    drawn = pd.read_csv(folder / "cutting_branches_truth.csv", comment="#")
    sample = drawn[list(K_NAMES)].mean().to_numpy()
    assert np.all(np.abs(cut.mean - sample) < 0.2 * cut.mean_se)
    # each curve alone gives its branch's k's at the curve's moisture (no R involved)
    # within 4.5 of their standard errors (64 x 3 normal scores: P(max > 4.5) ~ 1e-3)
    per = cut.per_curve.set_index("curve_id").loc[drawn["curve_id"]]
    for i, row in enumerate(drawn.itertuples(index=False)):
        own = cutting_coefficients(row.moisture_ratio, dict(TRUTH, **{
            k: getattr(row, k) for k in K_NAMES}))
        true_k = np.array([own.k_x, own.k_z, own.k_edge])
        got = per[list(K_NAMES)].to_numpy()[i]
        se = per[[f"{k}_se" for k in K_NAMES]].to_numpy()[i]
        assert np.all(np.abs(got - true_k) < 4.5 * se), (row.curve_id, (got - true_k) / se)


# --- closed forms on hand-built curves --------------------------------------------------

KNIFE = KnifeGeometry(math.radians(5), math.radians(25), math.radians(60), thickness=8e-3,
                      width=0.12, length=0.15)


def _points(branch_k: np.ndarray, moisture: np.ndarray, noise: float, rng) -> pd.DataFrame:
    rows = []
    cells = [(d, a) for d in (0.02, 0.03, 0.045) for a in (35, 60, 90)]
    for i, (kk, t) in enumerate(zip(branch_k, moisture, strict=True)):
        d, ang = cells[i % len(cells)]
        a, b = branch_section_axes(d, math.radians(ang))
        p = np.linspace(0.03, 0.97, 25) * a
        x = np.column_stack([cut_area_x(p, a, b), cut_area_z(p, a, b, KNIFE),
                             equivalent_edge_length(p, a, b)])
        k_t = cutting_coefficients(t, dict(TRUTH, **dict(zip(K_NAMES, kk, strict=True))))
        f = x @ np.array([k_t.k_x, k_t.k_z, k_t.k_edge])
        f = f + noise * rng.standard_normal(f.size)
        rows.append(pd.DataFrame({"curve_id": f"C{i:03d}", "moisture_ratio": t,
                                  **dict(zip(REGRESSORS, x.T, strict=True)), "force": f}))
    return pd.concat(rows, ignore_index=True)


def test_noise_free_branches_give_back_each_branch_and_their_spread():
    rng = np.random.default_rng(3)
    g = 30
    branch_k = MEAN_K * (1 + 0.15 * rng.standard_normal((g, 3)))
    moisture = np.linspace(0.13, 0.9, g)
    cut = fit_cutting_coefficients(_points(branch_k, moisture, 0.0, rng), 0.8, 0.25)
    own = np.array([[c.k_x, c.k_z, c.k_edge] for c in (
        cutting_coefficients(t, dict(TRUTH, **dict(zip(K_NAMES, kk, strict=True))))
        for kk, t in zip(branch_k, moisture, strict=True))])
    np.testing.assert_allclose(cut.per_curve[list(K_NAMES)].to_numpy(), own, rtol=1e-8)
    # R comes from random branches, so it is estimated, not exact; given R, the k's at
    # T_ref are the per-curve k's over m(T), their mean is the mean, and with no force
    # noise the spread is their sample covariance
    ref = cut.per_curve[[f"{k}_ref" for k in K_NAMES]].to_numpy()
    scale = cutting_coefficients(moisture, cut.params()).k_x / cut.mean[0]
    np.testing.assert_allclose(ref, own / scale[:, None], rtol=1e-10)
    np.testing.assert_allclose(cut.mean, ref.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(cut.spread.covariance, np.cov(ref, rowvar=False), rtol=1e-6)


def test_identical_noise_free_branches_give_back_the_moisture_ratio():
    rng = np.random.default_rng(4)
    g = 18
    cut = fit_cutting_coefficients(_points(np.tile(MEAN_K, (g, 1)), np.linspace(0.13, 0.9, g),
                                           0.0, rng), 0.8, 0.25)
    assert cut.dry_to_green_ratio == pytest.approx(TRUTH["dry_to_green_ratio"], rel=1e-8)
    np.testing.assert_allclose(cut.mean, MEAN_K, rtol=1e-8)


def test_jackknife_of_the_mean_is_s_over_g_when_r_is_not_fitted():
    # every curve above fibre saturation: R is not identifiable. Without force noise
    # every curve has the same weight (the spread's inverse), so the GLS mean is the
    # plain mean of the per-curve k's, and the leave-one-branch-out jackknife of a plain
    # mean is exactly S/G (a linear estimator: its one Newton step is exact)
    rng = np.random.default_rng(5)
    g = 24
    branch_k = MEAN_K * (1 + 0.15 * rng.standard_normal((g, 3)))
    cut = fit_cutting_coefficients(_points(branch_k, np.full(g, 0.6), 0.0, rng), 0.8, 0.25)
    assert cut.dry_to_green_ratio is None
    k = cut.per_curve[list(K_NAMES)].to_numpy()
    np.testing.assert_allclose(cut.mean, k.mean(axis=0), rtol=1e-9)
    np.testing.assert_allclose(cut.mean_covariance, np.cov(k, rowvar=False) / g, rtol=1e-6)
    half = stats.t.ppf(0.975, g - 1) * np.sqrt(np.diag(np.cov(k, rowvar=False)) / g)
    np.testing.assert_allclose(cut.mean_intervals(0.95)[:, 1] - cut.mean, half, rtol=1e-6)
    # with force noise the curves are weighted by their information: the mean moves
    # off the plain mean, by less than a standard error
    noisy = fit_cutting_coefficients(_points(branch_k, np.full(g, 0.6), 60.0, rng), 0.8, 0.25)
    k = noisy.per_curve[list(K_NAMES)].to_numpy()
    assert np.all(np.abs(noisy.mean - k.mean(axis=0)) < noisy.mean_se)


def test_pooled_route_is_unchanged_and_right_without_spread():
    # identical branches: the point-independent covariance is the right one, and the
    # two-stage mean agrees with the pooled fit within its standard errors
    rng = np.random.default_rng(9)
    g = 30
    pts = _points(np.tile(MEAN_K, (g, 1)), np.linspace(0.13, 0.9, g), 80.0, rng)
    pooled = fit_pooled(pts[list(REGRESSORS)].to_numpy(), pts["force"].to_numpy(),
                        pts["moisture_ratio"].to_numpy(), 0.8, 0.25)
    cut = fit_cutting_coefficients(pts, 0.8, 0.25)
    se = np.sqrt(np.diag(pooled.point_independent_covariance))
    assert np.all(np.abs(pooled.mean - MEAN_K) < 4 * se)
    assert np.all(np.abs(cut.mean - MEAN_K) < 4 * cut.mean_se)
    # no true spread: what is left after the noise is taken out is small against a
    # 15 % spread (its interval reaches down to zero for at least one k)
    assert np.all(cut.spread.sd / MEAN_K < 0.05)
    assert np.any(cut.spread.sd_intervals[:, 0] == 0.0)
