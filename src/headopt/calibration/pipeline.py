"""Run the whole calibration on a folder of records and write the calibrated set.

Inputs in ``directory``: ``gripping_tests.csv``, ``feeding_tests.csv``,
``cutting_curves.csv`` and ``knives.csv`` (schemas in :mod:`headopt.calibration.records`
and ``headopt/data/experiments/README.md``). Outputs in ``out_dir``: ``<name>.yaml`` (the
calibrated parameter set, format of docs/ARCHITECTURE.md "Calibrated parameter set"),
``excluded_records.csv``, ``fits.csv``, ``factor_effects.csv``, ``cutting_curves_fit.csv``
and ``figures/*.png``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from headopt.calibration.cutting import (
    K_NAMES,
    K_UNITS,
    REGRESSORS,
    CuttingFit,
    fit_cutting_coefficients,
)
from headopt.calibration.derive import (
    Exclusion,
    cutting_regressors,
    derive_stress_parallel,
    derive_stress_perpendicular,
    knives_from_table,
    unknown_knives,
)
from headopt.calibration.factors import FACTORS, factor_effects
from headopt.calibration.fitting import FitComparison, bootstrap_fit, fit_candidates
from headopt.calibration.records import RecordError, RecordTable, read_records
from headopt.params import load_parameter_set

__all__ = ["CalibrationResult", "calibrate", "calibrate_cutting", "read_record_folder",
           "FILES", "FACTORS"]

FILES = {"gripping": "gripping_tests.csv", "feeding": "feeding_tests.csv",
         "cutting": "cutting_curves.csv", "knives": "knives.csv"}


@dataclass
class CalibrationResult:
    """Everything the calibration found (also written to disk by :func:`calibrate`)."""

    perpendicular: pd.DataFrame
    parallel: pd.DataFrame
    fits: dict[str, FitComparison]
    factor_tables: dict[str, pd.DataFrame]
    cutting_points: pd.DataFrame
    cutting: CuttingFit
    per_curve: pd.DataFrame
    moisture_fit: FitComparison
    exclusions: list[Exclusion]
    document: dict
    outputs: dict[str, Path] = field(default_factory=dict)


def _si(value: float, unit: str) -> str:
    return f"{value:.6g} {unit}"


def calibrate(directory: str | Path, out_dir: str | Path | None = None, *, seed: int = 20261213,
              n_boot: int = 1000, name: str = "calibrated_oak", figures: bool = True,
              command: str | None = None) -> CalibrationResult:
    """Calibrate sigma_perp, sigma_par and the k's from a folder of test records.

    Parameters
    ----------
    directory : str or Path
        Folder with the four record files (see :data:`FILES`).
    out_dir : str or Path, optional
        Where to write the parameter set, tables and figures (nothing written if None).
    seed : int
        Root seed of the bootstrap resampling (recorded in the output).
    n_boot : int
        Bootstrap resamples per quantity [-].
    name : str
        Name of the parameter set (and of its YAML file).
    figures : bool
        Also draw the figures.
    command : str, optional
        The command line recorded in ``generated.by``.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    RecordError
        Listing the problems of every record file at once (:func:`read_record_folder`).
    """
    tables = read_record_folder(directory)
    directory = Path(directory)
    exclusions: list[Exclusion] = []
    perp = derive_stress_perpendicular(tables["gripping"], exclusions)
    par = derive_stress_parallel(tables["feeding"], exclusions)
    ss = np.random.SeedSequence(seed)
    seeds = [int(s.generate_state(1)[0]) for s in ss.spawn(3)]
    fits: dict[str, FitComparison] = {}
    mean_se: dict[str, float] = {}
    tables_f: dict[str, pd.DataFrame] = {}
    for quantity, frame, s in (("stress_perpendicular", perp, seeds[0]),
                               ("stress_parallel", par, seeds[1])):
        sample = frame.loc[frame["included"], quantity].to_numpy(float)
        comp = fit_candidates(sample, quantity)
        ci, reps = bootstrap_fit(sample, comp.best.family, n_boot, s)
        comp.bootstrap, comp.bootstrap_samples, comp.seed = ci, n_boot, s
        mean_se[quantity] = float(np.std(reps[:, -2], ddof=1))  # bootstrap sd of the mean
        fits[quantity] = comp
        tables_f[quantity] = factor_effects(frame[frame["included"]], quantity, FACTORS)
    points, cut = calibrate_cutting(tables["cutting"], tables["knives"], exclusions)
    used = points[points["included"]]
    moisture = used.groupby("curve_id")["moisture_ratio"].first().to_numpy(float)
    mfit = fit_candidates(moisture, "moisture_ratio")
    mci, mreps = bootstrap_fit(moisture, mfit.best.family, n_boot, seeds[2])
    mfit.bootstrap, mfit.bootstrap_samples, mfit.seed = mci, n_boot, seeds[2]
    mean_se[mfit.quantity] = float(np.std(mreps[:, -2], ddof=1))
    doc = _document(name, directory, seed, fits, cut, mfit, mean_se, tables, exclusions,
                    command)
    result = CalibrationResult(perp, par, fits, tables_f, points, cut, cut.per_curve, mfit,
                               exclusions, doc)
    if out_dir is not None:
        _write(result, Path(out_dir), name, figures)
    return result


def read_record_folder(directory: str | Path) -> dict[str, RecordTable]:
    """Read and check the four record files of a folder, reporting every file's problems.

    Parameters
    ----------
    directory : str or Path
        Folder with the files of :data:`FILES`.

    Returns
    -------
    dict
        Schema name -> :class:`RecordTable`.

    Raises
    ------
    FileNotFoundError
        If the folder or one of the files does not exist (every missing file named).
    RecordError
        With the problems of every file at once (each naming its file, row and column),
        including cutting records naming a knife absent from ``knives.csv``.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"{directory}: no such folder of test records; expected a "
                                f"folder holding {', '.join(sorted(FILES.values()))}")
    missing = [f for f in FILES.values() if not (directory / f).is_file()]
    if missing:
        raise FileNotFoundError(f"{directory}: missing record file(s) {missing}; expected "
                                f"{sorted(FILES.values())}")
    tables: dict[str, RecordTable] = {}
    problems = []
    for schema, fname in FILES.items():
        try:
            tables[schema] = read_records(directory / fname, schema)
        except RecordError as exc:
            problems.extend(exc.problems)
    if "cutting" in tables and "knives" in tables:
        names = set(tables["knives"].frame["knife"].astype(str))
        problems.extend(unknown_knives(tables["cutting"], names))
    if problems:
        raise RecordError(problems)
    return tables


def calibrate_cutting(cutting: RecordTable, knives: RecordTable,
                      exclusions: list[Exclusion]) -> tuple[pd.DataFrame, CuttingFit]:
    """The mean k's with their uncertainty, and their curve-to-curve spread.

    Parameters
    ----------
    cutting : RecordTable
        Force-penetration curve points (schema ``cutting``).
    knives : RecordTable
        The knives of the bench (schema ``knives``).
    exclusions : list of Exclusion
        Appended with the points beyond severing and any curve that cannot be fitted
        alone.

    Returns
    -------
    points : pandas.DataFrame
        Every curve point with its regressors, ``included`` and ``fitted_force`` [N]
        (the curve's own fit).
    cut : CuttingFit
        Mean k's at T_ref with their (jackknife) uncertainty, the population spread,
        the per-curve k's and the moisture ratio R.
    """
    points = cutting_regressors(cutting, knives_from_table(knives), exclusions)
    used = points[points["included"]]
    ref = load_parameter_set("paper_reference")
    wh = load_parameter_set("wood_handbook_green")
    cut = fit_cutting_coefficients(used, ref["reference_moisture_ratio"],
                                   wh["species.white_oak.fibre_saturation_moisture"])
    points = points.copy()
    points["fitted_force"] = np.nan
    own = cut.per_curve.set_index("curve_id")[list(K_NAMES)]
    fitted = used["curve_id"].isin(own.index)
    ks = own.loc[used.loc[fitted, "curve_id"]].to_numpy(float)
    regress = used.loc[fitted, list(REGRESSORS)].to_numpy(float)
    points.loc[used.index[fitted], "fitted_force"] = np.sum(regress * ks, axis=1)
    rows = points.groupby("curve_id", sort=False)["row"].first()
    for cid, reason in cut.skipped:
        exclusions.append(Exclusion(str(cutting.path), int(rows[cid]), cid,
                                    "cutting_spread", "curve_not_identifiable",
                                    f"its k's cannot be fitted from this curve alone "
                                    f"({reason})"))
    return points, cut


def _dist_entry(comp: FitComparison, unit: str, mean_se: float) -> dict:
    best = comp.best
    lo, hi = comp.bootstrap["mean"]
    return {
        "family": best.family,
        "parameters": {k: float(v) for k, v in best.parameters.items()},
        "unit": unit,
        "aic": float(best.aic),
        "ks_pvalue": float(best.ks_pvalue),
        "ad_statistic": float(best.ad_statistic),
        "n": int(best.n),
        "mean": float(best.mean),
        "std": float(best.std),
        "ci95": {k: [float(a), float(b)] for k, (a, b) in comp.bootstrap.items()},
        "bootstrap": {"samples": comp.bootstrap_samples, "seed": comp.seed,
                      "method": "percentile"},
        "candidates": {f.family: {"aic": float(f.aic), "ks_pvalue": float(f.ks_pvalue),
                                  "ad_statistic": float(f.ad_statistic)}
                       for f in comp.fits},
        "spread": "population: the test-to-test distribution above (family, parameters) is "
                  "what a Monte Carlo samples by default",
        "mean_uncertainty": {"se": float(mean_se), "ci95": [float(lo), float(hi)],
                             "unit": unit,
                             "method": "percentile bootstrap of the mean over the sample "
                                       f"({comp.bootstrap_samples} resamples, seed "
                                       f"{comp.seed}); se = sd of the bootstrap means"},
    }


def _matrix(m) -> list[list[float]]:
    return [[float(v) for v in row] for row in np.asarray(m)]


def _covariance_units(units) -> list[list[str]]:
    def prod(i: int, j: int) -> str:
        a, b = units[min(i, j)], units[max(i, j)]
        return f"{a}^2" if a == b else f"{a}*{b}"

    return [[prod(i, j) for j in range(len(units))] for i in range(len(units))]


def _cutting_entry(cut: CuttingFit) -> dict:
    """The ``extra.cutting_coefficients`` block: mean, population spread, mean uncertainty."""
    mean = np.asarray(cut.mean, dtype=float)
    g, b = int(cut.n_curves), int(cut.n_branches)
    spread = cut.spread
    ci_mean = cut.mean_intervals(0.95)
    sd = spread.sd
    units = list(K_UNITS)
    return {
        "names": list(K_NAMES),
        "units": units,
        "covariance_units": _covariance_units(units),
        "mean": [float(v) for v in mean],
        "population_spread": {
            "meaning": "branch-to-branch (curve-to-curve) distribution of the k's at T_ref: "
                       "what a Monte Carlo over branches samples (the default of "
                       "headopt.uq.load_calibrated_inputs)",
            "family": "joint_normal",
            "covariance": _matrix(spread.covariance),
            "sd": [float(v) for v in sd],
            "coefficient_of_variation": [float(v) for v in sd / mean],
            "correlation": _matrix(spread.correlation),
            "sd_ci95": _matrix(spread.sd_intervals),
            "n_curves": spread.n_curves,
            "n_branches": spread.n_branches,
            "method": "random-effects meta-analysis of the per-curve k's (each curve alone "
                      "by least squares, its estimation covariance from the campaign's "
                      "noise model a + b F^2 fitted to all residuals), in units of each "
                      "k's median, curves of one branch combined: each variance by REML "
                      "of that k alone (never above the observed scatter), each "
                      "correlation by REML of the pair, made positive semi-definite; sd "
                      "interval: Q-profile (generalised Q statistic, chi-square with "
                      "n_branches - 1 dof)",
        },
        "mean_uncertainty": {
            "meaning": "uncertainty of the estimated mean k's (NOT a spread of branches): "
                       "for statements about the mean; sampled by headopt.uq only with "
                       "uncertainty='mean_uncertainty'",
            "covariance": _matrix(cut.mean_covariance),
            "se": [float(v) for v in cut.mean_se],
            "ci95": _matrix(ci_mean),
            "dof": b - 1,
            "method": "generalised least squares mean of the per-curve k's at T_ref "
                      "(weights: the spread plus each curve's estimation covariance), the "
                      "moisture ratio R from the same estimating equations; covariance by "
                      f"the leave-one-branch-out jackknife over the {b} branches ({g} "
                      f"curves), R included; t intervals with {b - 1} dof",
        },
        "warnings": list(cut.warnings),
        "n_points": int(cut.pooled.linear.residuals.size) if cut.pooled else None,
        "within_curve_residual_std": cut.within_curve_residual_std,
        "diagnostics": ({
            "point_independent_mean": [float(v) for v in cut.pooled.mean],
            "point_independent_se": [float(v) for v in
                                     np.sqrt(np.diag(cut.pooled.point_independent_covariance))],
            "pooled_residual_std": float(cut.pooled.linear.sigma),
            "note": "the former route, NOT an estimate to use: one least-squares fit over "
                    "all curve points with s^2 (J^T J)^-1 standard errors, as if every "
                    "point were independent. It weights a curve by the size of its "
                    "branch, so a few large branches' own k's carry it (and leak between "
                    "the nearly collinear regressors), and its standard errors ignore "
                    "that the points of one curve share their branch; shown only for "
                    "comparison with mean and mean_uncertainty",
        } if cut.pooled else None),
    }


def _document(name, directory, seed, fits, cut: CuttingFit, mfit, mean_se, tables,
              exclusions, command) -> dict:
    generated_inputs = [str(t.path) for t in tables.values() if t.generated]
    note = ("Fitted by headopt.calibration from the records in "
            f"{directory}. ")
    if generated_inputs:
        note += ("Its input records are GENERATED stand-ins (scripts/"
                 "generate_campaign.py), not measurements: these values show the "
                 "pipeline at work and reproduce the paper's means by construction (the "
                 "k's within their stated mean_uncertainty: the generated branches "
                 "spread). ")
    note += (f"{len(exclusions)} record(s) excluded by rules (excluded_records.csv). "
             "Each quantity carries its population spread (test-to-test, branch-to-branch: "
             "what a Monte Carlo samples) and, separately, the uncertainty of its mean "
             "(mean_uncertainty; for the k's a jackknife over the curves).")
    cite = "calibration"
    perp, par = fits["stress_perpendicular"].best, fits["stress_parallel"].best
    params = {
        "stress_perpendicular": {"value": _si(perp.mean, "Pa"), "unit": "Pa",
                                 "citation": cite, "description": "fitted mean sigma_perp"},
        "stress_parallel": {"value": _si(par.mean, "Pa"), "unit": "Pa", "citation": cite,
                            "description": "fitted mean sigma_par"},
        "cutting_coefficient_x": {"value": _si(cut.mean[0], "Pa"), "unit": "Pa",
                                  "citation": cite, "description": "k_Sx at T_ref"},
        "cutting_coefficient_z": {"value": _si(cut.mean[1], "Pa"), "unit": "Pa",
                                  "citation": cite, "description": "k_Sz at T_ref"},
        "cutting_coefficient_edge": {"value": _si(cut.mean[2], "N/m"), "unit": "N/m",
                                     "citation": cite, "description": "k_L at T_ref"},
        "reference_moisture_ratio": {"value": float(cut.reference_moisture_ratio),
                                     "unit": "1", "citation": "paper_reference",
                                     "description": "T_ref at which the k's hold"},
        "fibre_saturation_moisture": {"value": float(cut.fibre_saturation), "unit": "1",
                                      "citation": "wood_handbook",
                                      "description": "Mp of the moisture law (white oak)"},
    }
    if cut.dry_to_green_ratio is not None:
        params["dry_to_green_ratio"] = {"value": float(cut.dry_to_green_ratio), "unit": "1",
                                        "citation": cite,
                                        "description": "fitted R = k(12 %) / k(green)"}
    moisture_model = {
        "kind": "wood_handbook_eq_5_3" if cut.dry_to_green_ratio is not None
        else "not_identified",
        "law": "headopt.laws.delimbing.cutting_coefficients",
        "formula": "k(T_H) = k_ref * f(T_H) / f(T_ref), "
                   "f(M) = R ** ((Mp - min(M, Mp)) / (Mp - 0.12))",
        "reference_moisture_ratio": float(cut.reference_moisture_ratio),
        "fibre_saturation_moisture": float(cut.fibre_saturation),
        "dry_to_green_ratio": (float(cut.dry_to_green_ratio)
                               if cut.dry_to_green_ratio is not None else None),
        "dry_to_green_ratio_se": (float(cut.dry_to_green_ratio_se)
                                  if cut.dry_to_green_ratio_se is not None else None),
        "dry_to_green_ratio_se_method": "leave-one-branch-out jackknife",
        "mean_uncertainty_with_ratio": _matrix(cut.mean_full_covariance),
    }
    return {
        "name": name,
        "description": "Calibrated strengths of the roller/trunk contact and cutting "
                       "coefficients with their distributions (headopt calibrate).",
        "generated": {"by": command or f"headopt calibrate {directory}", "seed": int(seed),
                      "note": note, "inputs": [str(t.path) for t in tables.values()],
                      "generated_inputs": generated_inputs},
        "citations": {
            "calibration": f"Fitted by headopt calibrate from {directory} "
                           f"({'GENERATED stand-in records' if generated_inputs else 'records'}).",
            "paper_reference": "Modelling and simulation of an harvester head mechanism "
                               "(ECOMEF), Table 2 context; reference moisture assumed in "
                               "headopt/data/parameters/paper_reference.yaml.",
            "wood_handbook": "Kretschmann (2010), Wood Handbook FPL-GTR-190, Table 5-13 "
                             "and Eq. 5-3.",
        },
        "parameters": params,
        "extra": {
            "distributions": {
                "stress_perpendicular": _dist_entry(fits["stress_perpendicular"], "Pa",
                                                    mean_se["stress_perpendicular"]),
                "stress_parallel": _dist_entry(fits["stress_parallel"], "Pa",
                                               mean_se["stress_parallel"]),
            },
            "cutting_coefficients": {**_cutting_entry(cut),
                                     "moisture_model": moisture_model},
            "moisture_ratio": {**_dist_entry(mfit, "1", mean_se["moisture_ratio"]),
                               "note": "distribution of the branch moisture ratios of the "
                                       "cutting campaign"},
            "excluded_records": len(exclusions),
        },
    }


def _write(result: CalibrationResult, out: Path, name: str, figures: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    paths["parameters"] = out / f"{name}.yaml"
    with open(paths["parameters"], "w", encoding="utf-8") as fh:
        fh.write("# Written by headopt calibrate; see 'generated' for how and from what.\n")
        yaml.safe_dump(result.document, fh, sort_keys=False, width=100)
    paths["excluded"] = out / "excluded_records.csv"
    ex = pd.DataFrame([asdict(e) for e in result.exclusions],
                      columns=["file", "row", "record", "quantity", "rule", "reason"])
    ex.to_csv(paths["excluded"], index=False)
    rows = []
    for q, comp in list(result.fits.items()) + [("moisture_ratio", result.moisture_fit)]:
        for f in comp.fits:
            rows.append({"quantity": q, "family": f.family, "aic": f.aic, "loglik": f.loglik,
                         "ks_statistic": f.ks_statistic, "ks_pvalue": f.ks_pvalue,
                         "ad_statistic": f.ad_statistic, "mean": f.mean, "std": f.std,
                         "parameters": f.parameters, "chosen": f is comp.best})
    paths["fits"] = out / "fits.csv"
    pd.DataFrame(rows).to_csv(paths["fits"], index=False)
    paths["factor_effects"] = out / "factor_effects.csv"
    pd.concat(result.factor_tables, names=["quantity"]).to_csv(paths["factor_effects"])
    paths["per_curve"] = out / "cutting_curves_fit.csv"
    result.per_curve.to_csv(paths["per_curve"], index=False)
    if figures:
        # matplotlib (about 1 s to import) only when figures are asked for
        from headopt.calibration.figures import draw_all

        paths.update(draw_all(result, out / "figures"))
    result.outputs = paths
