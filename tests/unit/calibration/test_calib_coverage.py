"""Coverage of the random-effects fit of the k's in three regimes of regenerated campaigns.

The campaigns are built here, independently of ``scripts/generate_campaign.py``
(other true k's, other geometry, other noise model; the same physics): each curve is a
branch section (``headopt.laws.delimbing``: diameter, insertion angle, knife) whose
force F(p) = m(T) [k_x A_xeq + k_z A_zeq + k_L L_eq] is evaluated at known k's, the
branch's k's are the means times a multiplicative branch effect, and each point gets a
noise. The points go straight to :func:`fit_cutting_coefficients` (no CSV round trip,
so that hundreds of campaigns fit in seconds).

Regimes (64 curves each):

* ``easy``: independent 15 % effects per k, 1 % point noise (proportional to the force);
* ``noisy``: independent 6 % effects, 3 % point noise (proportional): each curve's own
  noise on k_x and k_L (~9 % and ~21 %) is larger than the spread;
* ``branches``: 16 branches of 4 curves each (the curves of a branch share its k's and
  its moisture), independent 8 % effects, a noise constant in newtons (2 % of the
  median peak force), the ``branch_id`` column given.

Tolerances: 150 campaigns per regime; each k's 95 % intervals, if right, cover
~Binomial(150, 0.95) (mean 142.5, sd 2.7): the asserted band 90-99 % is 135..148, which a
right method leaves with probability < 0.01 per check.
"""

import math

import numpy as np
import pandas as pd
import pytest

from headopt.calibration.cutting import K_NAMES, REGRESSORS, fit_cutting_coefficients
from headopt.laws.delimbing import (
    KnifeGeometry,
    branch_section_axes,
    cut_area_x,
    cut_area_z,
    cutting_coefficients,
    equivalent_edge_length,
)

MEAN = np.array([6.5e6, 1.6e8, 7.0e4])   # k_x [Pa], k_z [Pa], k_L [N/m] at T_ref
T_REF, MP, RATIO = 0.8, 0.25, 1.8
LAW = {"reference_moisture_ratio": T_REF, "fibre_saturation_moisture": MP,
       "dry_to_green_ratio": RATIO}
KNIFE = KnifeGeometry(math.radians(6), math.radians(28), math.radians(56), thickness=7e-3,
                      width=0.11, length=0.14)
N_CAMPAIGNS = 150
REGIMES = {
    # name: (curves per branch, CoV of the effect, common factor?, noise, noise kind)
    "easy": (1, 0.15, False, 0.01, "proportional"),
    "noisy": (1, 0.06, False, 0.03, "proportional"),
    "branches": (4, 0.08, False, 0.02, "constant"),
}


def make_campaign(rng, per_branch=1, cov=0.15, common=False, noise=0.01,
                  noise_kind="proportional", n_curves=64, n_points=40) -> pd.DataFrame:
    """Curve points (SI) of one generated campaign; the truth is MEAN, cov * MEAN."""
    n_branch = n_curves // per_branch
    z = rng.standard_normal((n_branch, 1 if common else 3))
    k_branch = MEAN * (1.0 + cov * z)
    moist_branch = rng.uniform(0.08, 0.45, n_branch)
    branch = np.repeat(np.arange(n_branch), per_branch)
    diameter = rng.uniform(0.018, 0.05, n_curves)
    angle = np.radians(rng.uniform(30.0, 90.0, n_curves))
    a, b = branch_section_axes(diameter, angle)
    a, b = np.asarray(a)[:, None], np.asarray(b)[:, None]
    p = np.linspace(0.03, 0.97, n_points)[None, :] * a
    x = np.stack([np.asarray(cut_area_x(p, a, b)), np.asarray(cut_area_z(p, a, b, KNIFE)),
                  np.asarray(equivalent_edge_length(p, a, b))], axis=-1)
    m = np.asarray(cutting_coefficients(moist_branch[branch], {
        **LAW, **dict(zip(K_NAMES, MEAN, strict=True))}).k_x) / MEAN[0]
    force = np.einsum("gnj,gj->gn", x, k_branch[branch] * m[:, None])
    if noise_kind == "proportional":
        force = force * (1.0 + noise * rng.standard_normal(force.shape))
    else:
        # one noise sd in newtons for the campaign: noise x the median peak force
        force = force + noise * np.median(force.max(axis=1)) * rng.standard_normal(
            force.shape)
    curve = np.repeat(np.arange(n_curves), n_points)
    frame = pd.DataFrame({"curve_id": [f"C{i:02d}" for i in curve],
                          "moisture_ratio": moist_branch[branch][curve],
                          **dict(zip(REGRESSORS, x.reshape(-1, 3).T, strict=True)),
                          "force": force.ravel()})
    if per_branch > 1:
        frame["branch_id"] = [f"B{i:02d}" for i in branch[curve]]
    return frame


def _fits(regime: str):
    per_branch, cov, common, noise, kind = REGIMES[regime]
    out = []
    for i in range(N_CAMPAIGNS):
        rng = np.random.default_rng(np.random.SeedSequence([20261223, i, len(regime)]))
        pts = make_campaign(rng, per_branch, cov, common, noise, kind)
        out.append(fit_cutting_coefficients(pts, T_REF, MP, pooled=False))
    return out, cov * MEAN


@pytest.fixture(scope="module", params=list(REGIMES))
def regime_fits(request):
    return request.param, *_fits(request.param)


@pytest.mark.slow
def test_mean_and_spread_intervals_cover_at_their_stated_rate(regime_fits):
    regime, fits, spread_sd = regime_fits
    mean_in = np.array([(f.mean_intervals(0.95)[:, 0] <= MEAN)
                        & (MEAN <= f.mean_intervals(0.95)[:, 1]) for f in fits]).sum(axis=0)
    sd_in = np.array([(f.spread.sd_intervals[:, 0] <= spread_sd)
                      & (spread_sd <= f.spread.sd_intervals[:, 1]) for f in fits]).sum(axis=0)
    assert np.all((135 <= mean_in) & (mean_in <= 148)), (regime, mean_in)
    assert np.all((135 <= sd_in) & (sd_in <= 148)), (regime, sd_in)
    # the median fitted spread sd within 20 % of the truth, each k
    median_sd = np.median([f.spread.sd for f in fits], axis=0)
    np.testing.assert_allclose(median_sd, spread_sd, rtol=0.2, err_msg=regime)
    # the spread is never larger than the observed scatter of the per-curve k's
    for f in fits:
        assert np.all(np.diag(f.spread.covariance)
                      <= np.diag(f.spread.sample_covariance) * (1 + 1e-9))
    # the moisture ratio: its 95 % interval covers too (same band)
    r_in = sum(abs(f.dry_to_green_ratio - RATIO) <= 1.96 * f.dry_to_green_ratio_se
               for f in fits)
    assert 135 <= r_in <= 148, (regime, r_in)


def test_a_campaign_with_a_6_percent_factor_and_3_percent_noise_gives_its_spread():
    # the case where the method of moments gave 7.4 / 4.8 / 24.9 %: each k's spread CoV
    # must come out within 3-12 % (truth 6 %; the sd of the estimate of k_L's is ~2 %)
    rng = np.random.default_rng(np.random.SeedSequence([20261223, 6]))
    fit = fit_cutting_coefficients(make_campaign(rng, 1, 0.06, True, 0.03), T_REF, MP,
                                   pooled=False)
    cov = fit.spread.sd / fit.mean
    assert np.all((0.03 <= cov) & (cov <= 0.12)), cov
    assert np.all(np.abs(fit.mean / MEAN - 1) < 0.05)
    # a common factor: the fitted spread correlations are near 1
    assert np.all(fit.spread.correlation[np.triu_indices(3, 1)] > 0.5)


def test_a_curve_non_positive_alone_is_kept_and_reported():
    rng = np.random.default_rng(11)
    pts = make_campaign(rng, 1, 0.06, False, 0.01)
    # one curve's edge force pushed down by 3 times the mean k_L (m(T) <= 2.2 here): its
    # k_L alone comes out negative; the calibration keeps it, says so, and goes on
    one = pts["curve_id"] == "C05"
    pts.loc[one, "force"] -= 3.0 * 7.0e4 * pts.loc[one, "edge_length"]
    fit = fit_cutting_coefficients(pts, T_REF, MP, pooled=False)
    row = fit.per_curve.set_index("curve_id").loc["C05"]
    assert row["cutting_coefficient_edge"] <= 0 and row["nonpositive_alone"]
    assert any(w.startswith("curve C05:") and "non-positive" in w for w in fit.warnings)
    assert fit.n_curves == 64
    assert np.all(np.abs(fit.mean / MEAN - 1) < 0.1)


def test_curves_of_one_branch_are_one_unit():
    rng = np.random.default_rng(12)
    pts = make_campaign(rng, 4, 0.08, False, 0.02, "constant")
    fit = fit_cutting_coefficients(pts, T_REF, MP, pooled=False)
    assert (fit.n_curves, fit.n_branches) == (64, 16)
    assert fit.spread.n_branches == 16
    # the same points without the branch column: 64 units, and a mean se too small
    alone = fit_cutting_coefficients(pts.drop(columns="branch_id"), T_REF, MP, pooled=False)
    assert alone.n_branches == 64
    assert np.all(alone.mean_se < fit.mean_se)
    # a curve naming two branches is refused, with its name
    bad = pts.copy()
    bad.loc[bad.index[bad["curve_id"] == "C03"][:2], "branch_id"] = "B99"
    with pytest.raises(ValueError, match="C03"):
        fit_cutting_coefficients(bad, T_REF, MP, pooled=False)


def test_the_branch_id_column_is_read_when_given_and_optional(tmp_path):
    from headopt.calibration.records import CUTTING, RecordError, read_records, write_records

    units = {"branch_diameter": "mm", "insertion_angle": "deg", "cutting_speed": "m/s",
             "moisture_ratio": "1", "penetration": "mm", "force": "N"}
    frame = pd.DataFrame({"curve_id": ["C1"] * 4 + ["C2"] * 4, "species": "oak",
                          "knife": "plain", "branch_diameter": 30.0, "insertion_angle": 60.0,
                          "cutting_speed": 0.05, "moisture_ratio": 0.5,
                          "penetration": [1.0, 2.0, 3.0, 4.0] * 2, "force": 100.0,
                          "branch_id": ["B1"] * 8})
    write_records(tmp_path / "with.csv", CUTTING, frame, units, ["test"])
    table = read_records(tmp_path / "with.csv", "cutting")
    assert list(table.frame["branch_id"]) == ["B1"] * 8
    write_records(tmp_path / "without.csv", CUTTING, frame.drop(columns="branch_id"), units,
                  ["test"])
    assert "branch_id" not in read_records(tmp_path / "without.csv", "cutting").frame
    # one value per curve, like the other per-curve columns: the row is named
    frame.loc[5, "branch_id"] = "B2"
    write_records(tmp_path / "mixed.csv", CUTTING, frame, units, ["test"])
    with pytest.raises(RecordError, match=r"row \d+, column 'branch_id'"):
        read_records(tmp_path / "mixed.csv", "cutting")


@pytest.mark.parametrize("kind", ["constant", "proportional"])
def test_the_campaign_noise_model_recovers_the_point_noise(kind):
    # 64 curves x 40 points: (a, b) of var = a + b F^2 from the residuals' exact
    # expectations; the per-curve covariances built on it match the scatter of the
    # per-curve k's over repeated noise draws on the same branches (to the 4 % that 400
    # draws resolve: the sd of a variance ratio over 400 draws is ~7 %, of its mean over
    # 64 curves ~1 %)
    from headopt.calibration.random_effects import per_curve_least_squares

    base = make_campaign(np.random.default_rng(3), 1, 0.1, False, 0.0)
    x = base[list(REGRESSORS)].to_numpy()
    f0 = base["force"].to_numpy()
    group = pd.factorize(base["curve_id"])[0]
    sd = 0.02 * np.median(base.groupby("curve_id")["force"].max())
    rng = np.random.default_rng(4)
    ks, covs = [], []
    for _ in range(400):
        noise = sd if kind == "constant" else 0.02 * f0
        fit = per_curve_least_squares(x, f0 + noise * rng.standard_normal(f0.size), group, 64)
        ks.append(fit.coefficients)
        covs.append(fit.covariance)
    a, b = fit.noise_model
    if kind == "constant":
        assert a == pytest.approx(sd**2, rel=0.05) and b < 0.05 * 0.02**2
    else:
        assert b == pytest.approx(0.02**2, rel=0.05) and a < 0.05 * sd**2
    ks, covs = np.array(ks), np.array(covs)
    ratio = np.var(ks, axis=0, ddof=1) / np.diagonal(covs.mean(axis=0), axis1=1, axis2=2)
    np.testing.assert_allclose(ratio.mean(axis=0), 1.0, atol=0.04)
