"""Analyses: Ishigami indices through the whole layer, intervals, convergence, Morris."""

import numpy as np
import pytest
import scipy.stats

from headopt import uq
from headopt.uq.testfunctions import ishigami_indices, ishigami_model, ishigami_space


def test_ishigami_sobol_indices_lie_within_their_bootstrap_intervals():
    study = uq.run_sobol(ishigami_model(), ishigami_space(), 1024, 20261213,
                         num_resamples=1000, progress=False)
    idx = study.indices["y"]
    exact = ishigami_indices()
    # the textbook values, to three decimals
    np.testing.assert_allclose(exact["S1"], [0.314, 0.442, 0.0], atol=5e-4)
    np.testing.assert_allclose(exact["ST"], [0.558, 0.442, 0.244], atol=5e-4)
    # each estimate within its reported 95 % bootstrap half-width of the analytic value
    assert np.all(np.abs(idx.S1 - exact["S1"]) <= idx.S1_conf), (idx.S1, idx.S1_conf)
    assert np.all(np.abs(idx.ST - exact["ST"]) <= idx.ST_conf), (idx.ST, idx.ST_conf)
    assert abs(idx.S2[0, 2] - exact["S13"]) <= idx.S2_conf[0, 2]
    # and the intervals are informative, not huge (half-widths below 0.1)
    assert idx.S1_conf.max() < 0.1 and idx.ST_conf.max() < 0.1
    frame = idx.to_frame()
    assert list(frame.index) == ["x1", "x2", "x3"]
    assert study.results.metadata["counts"]["total"] == 1024 * 8


def test_grouped_sobol_indices_of_ishigami():
    study = uq.run_sobol(ishigami_model(), ishigami_space(), 1024, 7,
                         groups={"x1_and_x3": ["x1", "x3"]}, calc_second_order=False,
                         num_resamples=500, progress=False)
    idx = study.indices["y"]
    exact = ishigami_indices()
    # group {x1, x3}: closed first-order index (V1 + V3 + V13)/V = ST1; total the same
    s_group = exact["ST"][0]
    assert idx.names == ("x1_and_x3", "x2")
    assert abs(idx.S1[0] - s_group) <= idx.S1_conf[0]
    assert abs(idx.ST[0] - s_group) <= idx.ST_conf[0]
    assert abs(idx.S1[1] - exact["S1"][1]) <= idx.S1_conf[1]


def test_joint_group_enters_sobol_as_one_group():
    space = uq.InputSpace([
        uq.JointNormal(("a", "b"), [0.0, 0.0], [[1.0, 0.8], [0.8, 1.0]], group="ab"),
        uq.Marginal("c", "norm", {"loc": 0.0, "scale": 1.0})])
    model = uq.VectorModel(lambda x: {"y": x["a"] + x["b"] + x["c"]}, ("y",), name="sum")
    idx = uq.run_sobol(model, space, 512, 3, calc_second_order=False, num_resamples=200,
                       progress=False).indices["y"]
    # var(a + b) = 2 + 2·0.8 = 3.6, var(c) = 1: S_ab = 3.6/4.6 (additive: S1 = ST)
    assert idx.names == ("ab", "c")
    assert abs(idx.S1[0] - 3.6 / 4.6) <= idx.S1_conf[0]
    assert abs(idx.ST[1] - 1.0 / 4.6) <= idx.ST_conf[1]


def test_sobol_refuses_designs_with_failures():
    def f(x):
        y = x["x1"].copy()
        y[x["x2"] > 3.0] = np.nan
        return {"y": y}

    model = uq.VectorModel(f, ("y",), name="holes")
    with pytest.raises(ValueError, match="failed"):
        uq.run_sobol(model, ishigami_space(), 256, 1, progress=False)


def test_a_constant_output_is_named_with_its_value_and_the_others_get_indices():
    """An output that is the same in every sample (a motor at its torque limit throughout)
    has no Sobol indices; the study names it with its value and analyses the rest."""
    model = uq.VectorModel(lambda x: {"y": x["x1"] + x["x2"],
                                      "limit": np.full(x["x1"].shape, 2500.0)},
                           ("y", "limit"), name="limited")
    study = uq.run_sobol(model, ishigami_space(), 256, 2, calc_second_order=False,
                         num_resamples=100, progress=False)
    assert study.constant == {"limit": 2500.0}
    assert set(study.indices) == {"y"}
    idx = study.indices["y"]
    assert idx.ST[2] < 0.05 and idx.ST[0] > 0.3  # x3 does not enter y
    with pytest.raises(ValueError, match="constant"):  # asked for alone, it still refuses
        uq.sobol_indices(study.results, "limit")


def test_morris_of_a_linear_function_is_exact():
    space = uq.InputSpace([uq.Marginal(f"x{i}", "uniform", {"loc": 0.0, "scale": 1.0})
                           for i in (1, 2, 3)])
    model = uq.VectorModel(lambda x: {"y": 2.0 * x["x1"] - 0.5 * x["x2"] + 0.0 * x["x3"]},
                           ("y",), name="linear")
    idx = uq.run_morris(model, space, 20, 5, tail=0.0, progress=False).indices["y"]
    # elementary effects of a linear function are its coefficients (rtol: round-off)
    np.testing.assert_allclose(idx.mu_star, [2.0, 0.5, 0.0], atol=1e-9)
    np.testing.assert_allclose(idx.mu, [2.0, -0.5, 0.0], atol=1e-9)
    np.testing.assert_allclose(idx.sigma, [0.0, 0.0, 0.0], atol=1e-9)


def test_morris_ranks_ishigami_inputs():
    idx = uq.run_morris(ishigami_model(), ishigami_space(), 100, 2, progress=False).indices["y"]
    frame = idx.to_frame()
    assert set(frame.columns) == {"mu", "mu_star", "mu_star_conf", "sigma"}
    # x3 acts only through its interaction with x1: large σ relative to |μ|
    assert idx.sigma[2] > abs(idx.mu[2])


@pytest.mark.parametrize("k,n", [(0, 50), (3, 50), (17, 1000), (50, 50)])
@pytest.mark.parametrize("method,scipy_method", [("wilson", "wilson"),
                                                 ("clopper-pearson", "exact")])
def test_binomial_intervals_match_scipy(k, n, method, scipy_method):
    lo, hi = uq.binomial_interval(k, n, 0.95, method)
    ref = scipy.stats.binomtest(k, n).proportion_ci(0.95, method=scipy_method)
    assert lo == pytest.approx(ref.low, abs=1e-12) and hi == pytest.approx(ref.high, abs=1e-12)


def test_exceedance_probability_directions_and_nan_refusal():
    v = np.arange(100.0)
    above = uq.exceedance_probability(v, 89.5)
    below = uq.exceedance_probability(v, 10.0, above=False, method="clopper-pearson")
    assert (above.count, above.n, above.probability) == (10, 100, 0.1)
    assert below.count == 10 and below.lower < 0.1 < below.upper
    with pytest.raises(ValueError, match="non-finite"):
        uq.exceedance_probability(np.array([1.0, np.nan]), 0.5)


def test_summary_intervals():
    res = uq.run_monte_carlo(ishigami_model(), ishigami_space(), 4000, 3, progress=False)
    s = uq.summarize(res).loc["y"]
    y = res.values("y")
    lo, hi = scipy.stats.t.interval(0.95, y.size - 1, loc=y.mean(), scale=scipy.stats.sem(y))
    assert s["mean_lower"] == pytest.approx(lo, rel=1e-12)
    assert s["mean_upper"] == pytest.approx(hi, rel=1e-12)
    assert s["mean_lower"] < 3.5 < s["mean_upper"]          # E[y] = a/2 = 3.5 exactly
    var = ishigami_indices()["V"]
    assert s["std_lower"] < np.sqrt(var) < s["std_upper"]
    assert s["q0.5_lower"] <= s["q0.5"] <= s["q0.5_upper"]


def test_quantile_intervals_cover_at_their_level():
    # order-statistic intervals are exact (conservative): coverage of the 0.9 quantile of
    # U(0,1) over 200 samples of 60 is >= 0.95 up to binomial noise (sd 0.015): require
    # 0.91 (2.6 sd below)
    rng = np.random.default_rng(0)
    import pandas as pd

    hits = 0
    for _ in range(200):
        frame = pd.DataFrame({"y": rng.random(60), "status": "ok"})
        s = uq.summarize(frame, ["y"], quantiles=(0.9,)).loc["y"]
        hits += s["q0.9_lower"] <= 0.9 <= s["q0.9_upper"]
    assert hits / 200 >= 0.91


def test_convergence_half_width_shrinks_like_one_over_root_n():
    res = uq.run_monte_carlo(ishigami_model(), ishigami_space(), 2 ** 14, 5, progress=False)
    conv = uq.convergence(res.values("y"))
    assert list(conv["n"])[-1] == 2 ** 14 and conv["n"].iloc[0] == 16
    h = conv.set_index("n")["half_width"]
    # 16x the samples: a quarter of the half-width, within 15 % (the sd estimate varies)
    assert h[256] / h[4096] == pytest.approx(4.0, rel=0.15)
    exc = uq.convergence(res.values("y"), statistic="exceedance", threshold=10.0)
    assert (exc["lower"] <= exc["estimate"]).all() and (exc["estimate"] <= exc["upper"]).all()
