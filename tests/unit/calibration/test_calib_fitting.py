"""Distribution fitting: MLE, goodness of fit, AIC choice, bootstrap intervals."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from headopt.calibration.fitting import (
    anderson_darling_statistic,
    bootstrap_fit,
    fit_candidates,
    fit_family,
)

MEAN_PERP = 22.14e6  # paper §2.2
COV_PERP = 0.28  # Wood Handbook Table 5-6, compression perpendicular


def test_aic_picks_lognormal_for_a_clearly_lognormal_sample():
    # s = 0.6 is strongly skewed; with n = 400 the lognormal's AIC lead over the
    # next family (gamma) is tens of units, far beyond sampling noise at this seed
    x = stats.lognorm(s=0.6, scale=20e6).rvs(400, random_state=np.random.default_rng(7))
    comp = fit_candidates(x, "stress")
    assert comp.best.family == "lognorm"
    assert comp.fits[1].aic - comp.best.aic > 10
    assert [f.family for f in comp.fits][-1] == "norm"


def test_aic_picks_normal_for_a_normal_sample():
    x = stats.norm(MEAN_PERP, COV_PERP * MEAN_PERP).rvs(
        1000, random_state=np.random.default_rng(11))
    assert fit_candidates(x).best.family == "norm"


@pytest.mark.parametrize("family,kwargs", [
    ("gamma", {"a": 5.0, "scale": 4e6}),
    ("weibull_min", {"c": 4.0, "scale": 25e6}),
    ("lognorm", {"s": 0.3, "scale": 22e6}),
])
def test_mle_matches_scipy_generic_optimiser(family, kwargs):
    # independent numeric route: scipy's own numerical MLE with loc fixed at 0;
    # both maximise the same likelihood, so they agree to the optimiser tolerance
    x = getattr(stats, family)(**kwargs).rvs(300, random_state=np.random.default_rng(3))
    ours = fit_family(x, family)
    ref = getattr(stats, family).fit(x, floc=0)
    names = list(ours.parameters)
    assert ours.parameters[names[0]] == pytest.approx(ref[0], rel=1e-6)
    assert ours.parameters["scale"] == pytest.approx(ref[2], rel=1e-6)
    # our loglik is at least as high as scipy's (it is the maximum)
    assert ours.loglik >= np.sum(getattr(stats, family).logpdf(x, *ref)) - 1e-6


def test_anderson_darling_matches_scipy_for_normal():
    x = stats.norm(3.0, 2.0).rvs(200, random_state=np.random.default_rng(5))
    ref = stats.anderson(x, dist="norm", method="interpolate")  # loc=mean, scale=std(ddof=1)
    ours = anderson_darling_statistic(x, stats.norm(np.mean(x), np.std(x, ddof=1)).cdf)
    assert ours == pytest.approx(ref.statistic, rel=1e-10)


def test_goodness_of_fit_flags_the_wrong_family():
    x = stats.lognorm(s=0.8, scale=1.0).rvs(500, random_state=np.random.default_rng(2))
    fits = {f.family: f for f in fit_candidates(x).fits}
    assert fits["norm"].ks_pvalue < 1e-3
    assert fits["lognorm"].ks_pvalue > 0.05
    assert fits["norm"].ad_statistic > 10 * fits["lognorm"].ad_statistic


def test_fitted_mean_and_spread_inside_bootstrap_interval_with_known_truth():
    # a campaign-sized sample (288 tests) with the paper's mean and the Wood Handbook CoV
    truth = stats.norm(MEAN_PERP, COV_PERP * MEAN_PERP)
    x = truth.rvs(288, random_state=np.random.default_rng(20261213))
    # The fitted values lie inside their own 95 % intervals. The truth lies outside a
    # 95 % interval for one campaign in twenty (at this seed the sample mean is 3.8 %
    # high, a 2.3-sigma draw, and misses it), so the truth is checked against the 99 %
    # interval here and the 95 % rate is measured by the coverage test below.
    fit = fit_family(x, "norm")
    ci95, reps = bootstrap_fit(x, "norm", 1000, seed=1)
    ci99, _ = bootstrap_fit(x, "norm", 1000, seed=1, level=0.99)
    assert reps.shape == (1000, 4)
    for name, est, true in (("mean", fit.mean, truth.mean()), ("std", fit.std, truth.std())):
        assert ci95[name][0] < est < ci95[name][1]
        assert ci99[name][0] < true < ci99[name][1]


def test_bootstrap_intervals_cover_the_truth_at_about_95_percent():
    # 80 independent campaigns; the number whose 95 % interval holds the true mean is
    # Binomial(80, 0.95): mean 76, sd 1.9. Percentile intervals at n = 288 undercover
    # by about 1 %; >= 68 is 4 sd below the nominal count, and <= 80 trivially.
    truth_mean, truth_sd = MEAN_PERP, COV_PERP * MEAN_PERP
    rng = np.random.default_rng(99)
    hits_mean = hits_sd = 0
    for k in range(80):
        x = rng.normal(truth_mean, truth_sd, 288)
        ci, _ = bootstrap_fit(x, "norm", 300, seed=k)
        hits_mean += ci["mean"][0] < truth_mean < ci["mean"][1]
        hits_sd += ci["std"][0] < truth_sd < ci["std"][1]
    assert hits_mean >= 68
    assert hits_sd >= 68


def test_bootstrap_is_reproducible_by_seed():
    x = np.linspace(1.0, 2.0, 50) ** 2
    a = bootstrap_fit(x, "gamma", 50, seed=4)[1]
    b = bootstrap_fit(x, "gamma", 50, seed=4)[1]
    c = bootstrap_fit(x, "gamma", 50, seed=5)[1]
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_bad_samples_are_refused():
    with pytest.raises(ValueError, match="NaN"):
        fit_family([1.0, np.nan, 2.0, 3.0], "norm")
    with pytest.raises(ValueError, match="positive"):
        fit_family([1.0, -1.0, 2.0, 3.0], "lognorm")
    with pytest.raises(ValueError, match="at least 3"):
        fit_family([1.0, 2.0], "norm")


@settings(max_examples=30, deadline=None)
@given(st.floats(0.1, 1e8), st.integers(0, 2**31 - 1))
def test_positive_family_scale_is_equivariant(factor, seed):
    # MLE of a scale family: fitting c*x gives the same shape and c times the scale
    x = stats.gamma(3.0).rvs(60, random_state=np.random.default_rng(seed)) + 0.1
    for fam in ("lognorm", "gamma", "weibull_min"):
        a = fit_family(x, fam).parameters
        b = fit_family(factor * x, fam).parameters
        shape = [k for k in a if k != "scale"][0]
        assert b[shape] == pytest.approx(a[shape], rel=1e-6)
        assert b["scale"] == pytest.approx(factor * a["scale"], rel=1e-6)
