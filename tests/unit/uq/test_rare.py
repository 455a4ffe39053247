"""Rare events: subset simulation agrees with plain Monte Carlo within its stated error;
FORM is exact where the limit state is linear in standard normal space."""

from pathlib import Path

import numpy as np
import pytest
import scipy.integrate
import scipy.stats

from headopt import uq
from headopt.laws import delimbing as dl
from headopt.laws import feeding as fd
from headopt.params import load_parameter_set
from headopt.uq import models
from headopt.uq.calibrated import load_calibrated_inputs
from headopt.uq.rare import form, subset_simulation

FIXTURE = Path(__file__).parent / "data" / "calibrated_fixture.yaml"


def _agree(p_a, se_a, p_b, se_b, k=3.0):
    """|a - b| within k combined standard errors (k = 3: a 0.3 % false-alarm rate)."""
    return abs(p_a - p_b) <= k * np.hypot(se_a, se_b)


def test_subset_simulation_matches_monte_carlo_on_a_nonlinear_limit_state():
    space = uq.InputSpace([uq.Marginal("a", "norm", {"loc": 0.0, "scale": 1.0}),
                           uq.Marginal("b", "lognorm", {"s": 0.3, "scale": 2.0})])

    def g(x):
        return 17.0 - x["a"] - 0.6 * x["b"] ** 2

    # independent route: P = E_b[Φ(0.6 b² - 17)] by quadrature over ln b
    def integrand(t):
        b = 2.0 * np.exp(0.3 * t)
        return scipy.stats.norm.sf(17.0 - 0.6 * b * b) * scipy.stats.norm.pdf(t)

    exact = scipy.integrate.quad(integrand, -10, 10, epsabs=1e-14)[0]
    n = 4_000_000
    y = g(uq.sample(space, n, 3).values)
    p_mc = float(np.mean(y <= 0))
    se_mc = np.sqrt(p_mc * (1 - p_mc) / n)
    assert 1e-4 < p_mc < 1e-3                       # a rare event, still affordable by MC
    assert _agree(p_mc, se_mc, exact, 0.0)
    est = subset_simulation(g, space, 11, n_per_level=2000, repeats=1)
    assert est.probability < 1e-3
    assert _agree(est.probability, est.standard_error, p_mc, se_mc)
    assert _agree(est.probability, est.standard_error, exact, 0.0)
    assert est.n_evaluations < n / 400             # far fewer evaluations than MC
    assert est.lower < est.probability < est.upper
    assert len(est.levels) >= 2


def test_subset_simulation_stated_error_is_honest():
    # 40 independent runs: their spread about the exact answer, P(z1 + z2 > 3.5 sqrt 2),
    # matches the mean stated coefficient of variation (measured ratio 1.01 at N = 2000;
    # the level-independence approximation understates it by ~30 % at N = 1000). The
    # spread of 40 runs is itself known to ~11 %: accept a ratio in [0.7, 1.4].
    space = uq.InputSpace([uq.Marginal(f"z{i}", "norm", {"loc": 0.0, "scale": 1.0})
                           for i in (1, 2)])
    exact = scipy.stats.norm.sf(3.5)

    def g(x):
        return 3.5 * np.sqrt(2.0) - x["z1"] - x["z2"]

    runs = [subset_simulation(g, space, seed, n_per_level=2000, repeats=1)
            for seed in range(40)]
    p = np.array([r.probability for r in runs])
    rms = np.sqrt(np.mean((p - exact) ** 2)) / exact
    stated = np.mean([r.cov for r in runs])
    assert 0.7 < rms / stated < 1.4
    assert abs(p.mean() / exact - 1) < 3 * stated / np.sqrt(40)   # unbiased to its noise


@pytest.mark.slow
def test_subset_simulation_default_intervals_cover_at_their_stated_rate():
    # 50 runs with the defaults (4 repeats of N = 1000) on g = 3.5 - (u1 + u2)/sqrt 2,
    # exact P = Phi(-3.5). A right 95 % interval covers ~Binomial(50, 0.95): the band
    # 90-99 % is 45..49 of 50 (a right method falls below it with probability 0.04).
    # One run's own Au & Beck cov (repeats=1) covered 89 of 100 runs at N = 1000.
    space = uq.InputSpace([uq.Marginal(f"u{i}", "norm", {"loc": 0.0, "scale": 1.0})
                           for i in (1, 2)])
    exact = scipy.stats.norm.sf(3.5)

    def g(x):
        return 3.5 - (x["u1"] + x["u2"]) / np.sqrt(2.0)

    runs = [subset_simulation(g, space, 500 + seed) for seed in range(50)]
    inside = sum(r.lower <= exact <= r.upper for r in runs)
    assert 45 <= inside <= 49, inside
    assert all(r.details["repeats"] == 4 for r in runs)
    # the stated cov matches the observed spread of the 50 estimates (the rms of 50
    # runs is known to ~10 %: accept a ratio in [0.75, 1.33])
    p = np.array([r.probability for r in runs])
    rms = np.sqrt(np.mean((p - exact) ** 2)) / exact
    assert 0.75 < rms / np.mean([r.cov for r in runs]) < 1.33


def test_subset_simulation_on_the_stall_model_matches_monte_carlo():
    roller = fd.RollerGeometry(diameter=0.35, width=0.2, rows=24, spikes_per_row_odd=4,
                               spikes_per_row_even=5, phase=0.0, spike_diameter=0.022,
                               spike_height=0.014, front_cut_angle=np.radians(30),
                               back_cut_angle=np.radians(45))
    knife = dl.KnifeGeometry.from_params(load_parameter_set("knives").group("plain_knife"))
    space = load_calibrated_inputs(FIXTURE, include=["stress_perpendicular", "stress_parallel",
                                                     "cutting_coefficients"])
    stall = models.stall_model(roller, knife, max_torque_per_roller=2500.0, method="table",
                               defaults={"clamp_force": 19e3, "trunk_diameter": 0.3,
                                         "branch_diameter": 0.009,
                                         "insertion_angle": np.radians(60)})
    n = 300_000
    mc = uq.run_monte_carlo(stall, space, n, 1, progress=False)
    p_mc = float(mc.values("stall").mean())
    se_mc = np.sqrt(p_mc * (1 - p_mc) / n)
    assert p_mc < 1e-3 and mc.n_failed == 0
    # four independent runs: the cov is measured from their spread (no level-correlation
    # approximation)
    est = subset_simulation(lambda x: stall.function(x)["stall_margin_N"], space, 5,
                            n_per_level=2000, repeats=4)
    assert _agree(est.probability, est.standard_error, p_mc, se_mc)
    assert est.details["repeats"] == 4 and len(est.details["run_probabilities"]) == 4
    assert est.n_evaluations < n / 8


def test_form_is_exact_for_a_product_of_lognormals():
    # ln(x1 x2) is normal: x1 x2 <= c is a half-space in z, so FORM is exact
    s1, s2, m1, m2, c = 0.25, 0.4, 3.0, 2.0, 1.2
    space = [uq.Marginal("x1", "lognorm", {"s": s1, "scale": m1}),
             uq.Marginal("x2", "lognorm", {"s": s2, "scale": m2})]
    res = form(lambda x, a: x["x1"] * x["x2"] - c, space)
    beta = np.log(m1 * m2 / c) / np.hypot(s1, s2)
    assert res.converged
    assert res.beta == pytest.approx(beta, rel=1e-8)
    assert res.probability == pytest.approx(scipy.stats.norm.cdf(-beta), rel=1e-7)
    assert sum(res.importance.values()) == pytest.approx(1.0, rel=1e-10)
    assert res.design_point["x1"] * res.design_point["x2"] == pytest.approx(c, rel=1e-8)


def test_form_with_a_joint_normal_group_and_an_auxiliary_variable():
    cov = np.array([[4.0, 1.2], [1.2, 1.0]])
    space = [uq.JointNormal(("k1", "k2"), [10.0, 5.0], cov),
             uq.Marginal("m", "norm", {"loc": 1.0, "scale": 0.5})]
    a = np.array([1.0, 2.0, -3.0])
    b = 32.0

    def limit(x, aux):
        # g = b - aᵀx written through an auxiliary t tied by an equality constraint
        t = aux["t"]
        return b - t, [t - (a[0] * x["k1"] + a[1] * x["k2"] + a[2] * x["m"])]

    res = form(limit, space, auxiliary={"t": (-100.0, 100.0, 0.0)})
    mean = a @ np.array([10.0, 5.0, 1.0])
    sigma = np.sqrt(a[:2] @ cov @ a[:2] + (a[2] * 0.5) ** 2)
    assert res.converged
    assert res.beta == pytest.approx((b - mean) / sigma, rel=1e-7)


def test_form_sign_when_the_median_fails():
    space = [uq.Marginal("x", "norm", {"loc": 0.0, "scale": 1.0})]
    res = form(lambda x, a: x["x"] + 1.0, space)      # fails for x <= -1: P = Φ(-1)
    assert res.beta == pytest.approx(1.0, rel=1e-8)
    res2 = form(lambda x, a: x["x"] - 1.0, space)     # fails for x <= 1: P = Φ(1)
    assert res2.beta == pytest.approx(-1.0, rel=1e-8)
    assert res2.probability == pytest.approx(scipy.stats.norm.cdf(1.0), rel=1e-8)


def test_rare_event_inputs_must_be_continuous():
    space = [uq.Categorical("s", ("a", "b")), uq.Marginal("x", "norm", {"loc": 0, "scale": 1})]
    with pytest.raises(ValueError, match="continuous"):
        subset_simulation(lambda x: x["x"], space, 1)
    with pytest.raises(ValueError, match="closed-form quantile"):
        form(lambda x, a: x["g"] - 1.0, [uq.Marginal("g", "gamma", {"a": 2.0})])
