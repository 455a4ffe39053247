"""End-to-end calibration: the stand-in campaign, the k's, exclusions listed."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from headopt.calibration.cutting import fit_pooled
from headopt.calibration.pipeline import calibrate
from headopt.calibration.records import RecordError
from headopt.laws.delimbing import (
    KnifeGeometry,
    branch_section_axes,
    cut_area_x,
    cut_area_z,
    cutting_coefficients,
    equivalent_edge_length,
)
from headopt.params import load_parameter_set

CAMPAIGN = Path(__file__).resolve().parents[3] / "src" / "headopt" / "data" / "experiments"
TRUTH = np.array([7.76e6, 182.09e6, 85.27e3])  # paper Table 2, SI
PARAMS = {"cutting_coefficient_x": TRUTH[0], "cutting_coefficient_z": TRUTH[1],
          "cutting_coefficient_edge": TRUTH[2], "reference_moisture_ratio": 0.8,
          "dry_to_green_ratio": 51.3 / 24.5, "fibre_saturation_moisture": 0.25}
KNIVES = [KnifeGeometry(math.radians(5), math.radians(25), math.radians(60), thickness=8e-3,
                        width=0.12, length=0.15),
          KnifeGeometry(math.radians(5), math.radians(25), math.radians(60), thickness=4e-3,
                        rib_pitch=20e-3, rib_width=6e-3, rib_thickness=10e-3, width=0.12,
                        length=0.15)]


def _curves(noise, rng, moisture_levels=(0.15, 0.2, 0.5, 0.8)):
    xs, fs, ts = [], [], []
    for d in (0.02, 0.04, 0.06):
        for ang in (30, 60, 90):
            for knife in KNIVES:
                for t in moisture_levels:
                    a, b = branch_section_axes(d, math.radians(ang))
                    p = np.linspace(0.03, 0.97, 30) * a
                    x = np.column_stack([cut_area_x(p, a, b), cut_area_z(p, a, b, knife),
                                         equivalent_edge_length(p, a, b)])
                    k = cutting_coefficients(t, PARAMS)
                    f = x @ np.array([k.k_x, k.k_z, k.k_edge])
                    xs.append(x)
                    fs.append(f + noise * rng.standard_normal(f.size))
                    ts.append(np.full(f.size, t))
    return np.vstack(xs), np.concatenate(fs), np.concatenate(ts)


def test_noise_free_curves_give_back_the_ks_within_0p1_percent():
    x, f, t = _curves(0.0, np.random.default_rng(0))
    fit = fit_pooled(x, f, t, 0.8, 0.25)
    assert np.allclose(fit.mean, TRUTH, rtol=1e-3)
    assert fit.dry_to_green_ratio == pytest.approx(51.3 / 24.5, rel=1e-3)


def test_noisy_curves_give_the_ks_within_their_stated_covariance():
    # identical branches (no curve-to-curve spread): the pooled fit's point-independent
    # covariance is right here (with a spread it is not: test_calib_random_effects).
    # (k_hat - k)^T C^-1 (k_hat - k) is chi-square with 3 dof if C is right; over 40
    # campaigns the fraction inside the 95 % ellipsoid is Binomial(40, .95)/40 ->
    # >= 34/40 is 2.9 sd below nominal, and the mean of the statistic is 3 +- 0.4
    rng = np.random.default_rng(1)
    d2 = []
    for _ in range(40):
        x, f, t = _curves(150.0, rng)
        fit = fit_pooled(x, f, t, 0.8, 0.25)
        diff = fit.mean - TRUTH
        d2.append(float(diff @ np.linalg.solve(fit.point_independent_covariance, diff)))
    d2 = np.asarray(d2)
    assert np.mean(d2 < stats.chi2.ppf(0.95, 3)) >= 34 / 40
    assert 1.8 < np.mean(d2) < 4.5


def test_single_moisture_leaves_the_moisture_ratio_unfitted():
    x, f, t = _curves(0.0, np.random.default_rng(0), moisture_levels=(0.8,))
    fit = fit_pooled(x, f, t, 0.8, 0.25)
    assert fit.dry_to_green_ratio is None
    assert np.allclose(fit.mean, TRUTH, rtol=1e-9)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("cal")
    return calibrate(CAMPAIGN, out, n_boot=200, figures=True), out


def test_stand_in_campaign_reproduces_the_paper_within_2_percent(campaign):
    res, _ = campaign
    ref = load_parameter_set("paper_reference")
    assert res.fits["stress_perpendicular"].best.mean == pytest.approx(
        ref["stress_perpendicular"], rel=0.02)
    assert res.fits["stress_parallel"].best.mean == pytest.approx(
        ref["stress_parallel"], rel=0.02)
    # the k's now spread from branch to branch (generator CoVs 14/18/16 %): the paper's
    # means lie inside the stated 95 % intervals of the mean k's (standard errors ~2 %)
    ci = res.cutting.mean_intervals(0.95)
    assert np.all((ci[:, 0] <= TRUTH) & (TRUTH <= ci[:, 1])), (ci, TRUTH)
    assert np.all(res.cutting.mean_se / res.cutting.mean < 0.03)
    # the generator's spread is the Wood Handbook CoV (28 %, 18 %) within a
    # configuration, plus the stated factor effects: the fitted CoV is within 3 points
    perp = res.fits["stress_perpendicular"].best
    par = res.fits["stress_parallel"].best
    assert perp.std / perp.mean == pytest.approx(0.28, abs=0.03)
    assert par.std / par.mean == pytest.approx(0.18, abs=0.03)


def test_factor_effects_found_where_the_generator_put_them(campaign):
    res, _ = campaign
    perp = res.factor_tables["stress_perpendicular"]
    # debarking (+-6 %) is the largest effect; roller diameter and phase were given none
    assert perp.loc["debarked", "p_value"] < 0.01
    assert perp.loc["roller_diameter_mm", "p_value"] > 0.001
    assert perp.loc["phase", "p_value"] > 0.001


def test_excluded_records_are_listed_with_file_row_and_reason(campaign):
    res, out = campaign
    ex = {(e.record, e.rule) for e in res.exclusions}
    assert ("G289", "depth_range") in ex
    assert ("G290", "outlier") in ex
    assert ("F289", "outlier") in ex
    text = (out / "excluded_records.csv").read_text()
    assert "G290" in text and "gripping_tests.csv" in text
    n_perp = res.fits["stress_perpendicular"].best.n
    assert n_perp == len(res.perpendicular) - 2  # nothing else dropped


def test_written_set_follows_the_contract_and_loads(campaign):
    res, out = campaign
    p = load_parameter_set(out / "calibrated_oak.yaml")
    dist = p.extra["distributions"]["stress_perpendicular"]
    frozen = getattr(stats, dist["family"])(**dist["parameters"])
    assert frozen.mean() == pytest.approx(p["stress_perpendicular"], rel=1e-5)
    cc = p.extra["cutting_coefficients"]
    assert cc["names"] == ["cutting_coefficient_x", "cutting_coefficient_z",
                           "cutting_coefficient_edge"]
    assert cc["units"] == ["Pa", "Pa", "N/m"] and cc["covariance_units"][0][2] == "Pa*N/m"
    spread = np.asarray(cc["population_spread"]["covariance"])
    of_mean = np.asarray(cc["mean_uncertainty"]["covariance"])
    for cov in (spread, of_mean):
        assert cov.shape == (3, 3) and np.all(np.linalg.eigvalsh(cov) > 0)
    # two different things: the spread of 64 branches is ~sqrt(64) = 8 times the
    # standard error of their mean (between 6 and 10 for every k)
    ratio = np.sqrt(np.diag(spread) / np.diag(of_mean))
    assert np.all((ratio > 6) & (ratio < 10)), ratio
    # only the two named uncertainties: no ambiguous top-level 'covariance' key
    assert "covariance" not in cc and "covariance_is" not in cc
    sd_ci = np.asarray(cc["population_spread"]["sd_ci95"])
    assert np.all(sd_ci[:, 0] < np.sqrt(np.diag(spread))) and np.all(
        np.sqrt(np.diag(spread)) < sd_ci[:, 1])
    mu = dist["mean_uncertainty"]
    assert mu["ci95"][0] < p["stress_perpendicular"] < mu["ci95"][1]
    assert mu["se"] == pytest.approx(dist["std"] / math.sqrt(dist["n"]), rel=0.15)
    assert res.document["generated"]["generated_inputs"]  # the campaign says so
    for fig in ("fitted_densities", "qq_plots", "cutting_curves", "factor_effects"):
        assert (out / "figures" / f"{fig}.png").stat().st_size > 10_000


def test_bad_record_stops_the_calibration_naming_file_row_column(tmp_path):
    for f in CAMPAIGN.glob("*.csv"):
        (tmp_path / f.name).write_text(f.read_text())
    path = tmp_path / "feeding_tests.csv"
    lines = path.read_text().splitlines()
    cells = lines[5].split(",")
    cells[-1] = "nan"  # crush
    lines[5] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(RecordError, match=r"feeding_tests.csv, row 6, column 'crush'"):
        calibrate(tmp_path, None, n_boot=20, figures=False)
