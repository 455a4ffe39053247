"""The cutting coefficients k_Sx, k_Sz, k_L from force-penetration curves (paper Eq. 3).

Model: ``F = m(T_H) [k_x A_xeq(p) + k_z A_zeq(p) + k_L L_eq(p)]`` where the k's hold at
the reference moisture ratio and ``m(T_H) = f(T_H) / f(T_ref)`` is the moisture law of
:func:`headopt.laws.delimbing.cutting_coefficients` (Wood Handbook Eq. 5-3 factor with
ratio R = P12/Pg and fibre saturation Mp):
``log m(T) = c(T) log R``, ``c(T) = [(Mp - min(T, Mp)) - (Mp - min(T_ref, Mp))] / (Mp - 0.12)``.

Every curve cuts a branch, and branches differ: the k's are random effects,
``k_i = k_mean + b_i``, with ``b_i`` the branch-to-branch spread. Two quantities follow,
and they are kept apart:

* the **population spread** (what a Monte Carlo over branches samples): the covariance
  of ``b_i``;
* the **uncertainty of the mean** ``k_mean`` (for statements about the mean).

Method (:func:`fit_cutting_coefficients`), a **two-stage random-effects fit** with the
branch as the independent unit (a curve is its own branch unless the records give a
``branch_id``; curves cut from one branch share its k's):

1. each curve alone: least squares of its points gives its branch's k's at its own
   moisture, with their estimation covariance V_i (a sandwich with the point variances
   of the campaign's noise model, robust to a noise that varies along the curve);
   a curve whose k is non-positive alone is kept (a warning says so) and weighted by
   its information;
2. across curves: a random-effects meta-analysis of the per-curve estimates with the
   V_i known, fitted by REML in standardised units, the moisture ratio R with the mean
   by generalised least squares (no log of a per-curve k); the mean's covariance is the
   leave-one-branch-out jackknife (t intervals on B - 1 degrees of freedom); each
   spread sd has the
   Q-profile interval. Details, and why scipy rather than a mixed model of the points:
   :mod:`headopt.calibration.random_effects`.

Why not the pooled fit over all points (:func:`fit_pooled`, kept for the fitted curves
and as a diagnostic): it weights a curve by the size of its regressors, so the few large
branches carry the estimate and their random k's leak between the nearly collinear
regressors, and its ``s^2 (J^T J)^-1`` treats every point as independent, far too small
when branches differ (``tests/unit/calibration/test_calib_random_effects.py``).
When every curve lies at or above Mp (or at one moisture), R is not identifiable and is
not fitted.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import optimize, stats

from headopt.calibration.leastsq import LinearFit, linear_least_squares
from headopt.calibration.random_effects import fit_random_effects, per_curve_least_squares
from headopt.laws.delimbing import cutting_coefficients
from headopt.laws.wood import moisture_factor

__all__ = ["CuttingFit", "PooledFit", "PopulationSpread", "K_NAMES", "K_UNITS", "REGRESSORS",
           "fit_cutting_coefficients", "fit_pooled", "fit_curves"]

K_NAMES = ("cutting_coefficient_x", "cutting_coefficient_z", "cutting_coefficient_edge")
K_UNITS = ("Pa", "Pa", "N/m")
#: the columns of a curve-point frame that multiply k_x, k_z, k_L (m^2, m^2, m)
REGRESSORS = ("area_x", "area_z", "edge_length")
_R_BOUNDS = (1.0 + 1e-6, 6.0)
_R_UNFITTED = 1.0 + 1e-6


def _exponent(moisture, reference: float, mp: float) -> np.ndarray:
    """c(T) with ``log m(T) = c(T) log R``."""
    t = np.asarray(moisture, dtype=float)
    return ((mp - np.minimum(t, mp)) - (mp - min(reference, mp))) / (mp - 0.12)


def _scale(moisture, ratio: float, reference: float, mp: float) -> np.ndarray:
    return (np.asarray(moisture_factor(moisture, ratio, mp), dtype=float)
            / float(moisture_factor(reference, ratio, mp)))


def _identifiable(moisture: np.ndarray, mp: float) -> bool:
    t = np.asarray(moisture, dtype=float)
    return bool(np.any(t < mp - 1e-9) and np.ptp(np.minimum(t, mp)) > 1e-6)


# --- the pooled fit (all points as if independent): fitted curves and diagnostic ------

@dataclass(frozen=True)
class PooledFit:
    """One least-squares fit of the k's (and R) over all points, as if independent.

    Attributes
    ----------
    linear : LinearFit
        The fit of the k's at the optimal R.
    mean : numpy.ndarray
        k_x [Pa], k_z [Pa], k_L [N/m] at the reference moisture.
    point_independent_covariance : numpy.ndarray
        ``s^2 (J^T J)^-1`` of the k's (marginal over R): right only when all points are
        independent, i.e. when every curve has the same k's; a diagnostic otherwise.
    point_independent_full_covariance : numpy.ndarray
        The same for (k_x, k_z, k_L[, R]).
    reference_moisture_ratio, fibre_saturation : float
        T_ref and Mp [-].
    dry_to_green_ratio : float or None
        Fitted R [-], or None when not identifiable.
    dry_to_green_ratio_se : float or None
        Its point-independent standard error [-].
    moisture_scale : numpy.ndarray
        m(T_H) of every point [-].
    """

    linear: LinearFit
    mean: np.ndarray
    point_independent_covariance: np.ndarray
    point_independent_full_covariance: np.ndarray
    reference_moisture_ratio: float
    fibre_saturation: float
    dry_to_green_ratio: float | None
    dry_to_green_ratio_se: float | None
    moisture_scale: np.ndarray


def fit_pooled(design: np.ndarray, force: np.ndarray, moisture: np.ndarray,
               reference_moisture_ratio: float, fibre_saturation: float) -> PooledFit:
    """Least-squares k's (and the moisture ratio R) over all curve points.

    Parameters
    ----------
    design : numpy.ndarray
        ``(n, 3)`` regressors: A_xeq [m^2], A_zeq [m^2], L_eq [m].
    force : numpy.ndarray
        ``(n,)`` measured cutting force [N].
    moisture : numpy.ndarray
        ``(n,)`` moisture ratio T_H of each point's branch [-].
    reference_moisture_ratio : float
        T_ref at which the k's are reported [-].
    fibre_saturation : float
        Mp [-] (Wood Handbook Table 5-13).

    Returns
    -------
    PooledFit
    """
    x = np.asarray(design, dtype=float)
    y = np.asarray(force, dtype=float)
    t = np.asarray(moisture, dtype=float)
    if not _identifiable(t, fibre_saturation):
        scale = _scale(t, _R_UNFITTED, reference_moisture_ratio, fibre_saturation)
        lin = linear_least_squares(x * scale[:, None], y, K_NAMES)
        return PooledFit(lin, lin.coefficients, lin.covariance, lin.covariance,
                         reference_moisture_ratio, fibre_saturation, None, None, scale)

    def rss(ratio: float) -> float:
        s = _scale(t, ratio, reference_moisture_ratio, fibre_saturation)
        xs = x * s[:, None]
        beta, *_ = np.linalg.lstsq(xs, y, rcond=None)
        r = y - xs @ beta
        return float(r @ r)

    grid = np.linspace(*_R_BOUNDS, 61)
    vals = [rss(r) for r in grid]
    j = int(np.argmin(vals))
    lo, hi = grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)]
    res = optimize.minimize_scalar(rss, bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-12})
    ratio = float(res.x)
    scale = _scale(t, ratio, reference_moisture_ratio, fibre_saturation)
    lin = linear_least_squares(x * scale[:, None], y, K_NAMES)
    # Gauss-Newton Jacobian in (k, R): d/dR of m(T) = m(T) * c(T) / R
    dscale = scale * _exponent(t, reference_moisture_ratio, fibre_saturation) / ratio
    jac = np.column_stack([x * scale[:, None], (x @ lin.coefficients) * dscale])
    colscale = np.sqrt(np.sum(jac**2, axis=0))
    js = jac / colscale
    cov_full = lin.sigma**2 * np.linalg.inv(js.T @ js) / np.outer(colscale, colscale)
    return PooledFit(lin, lin.coefficients, cov_full[:3, :3], cov_full,
                     reference_moisture_ratio, fibre_saturation, ratio,
                     float(np.sqrt(cov_full[3, 3])), scale)


# --- stage 1: every curve alone --------------------------------------------------------

@dataclass(frozen=True)
class CurveFits:
    """The k's of each curve at its own moisture (stage 1).

    Attributes
    ----------
    curve_ids : list of str
        The curves fitted.
    branch_ids : list of str
        The branch each was cut from (its own curve id when no ``branch_id`` is given).
    moisture : numpy.ndarray
        ``(G,)`` moisture ratio of each [-].
    k : numpy.ndarray
        ``(G, 3)`` k's at the curve's own moisture [Pa, Pa, N/m].
    covariance : numpy.ndarray
        ``(G, 3, 3)`` their estimation covariances V_i (HC2, heteroscedasticity-consistent).
    residual_std : numpy.ndarray
        ``(G,)`` residual sd of each curve [N].
    rss : float
        Sum of the curves' residual sums of squares [N^2].
    dof : int
        Sum of their residual degrees of freedom.
    skipped : list of tuple
        ``(curve_id, reason)`` of every curve whose k's cannot be fitted alone.
    noise_ratio : numpy.ndarray
        ``(G,)`` each curve's residual variance over the campaign's noise model [-].
    noisier : numpy.ndarray
        ``(G,)`` curves beyond the model's 0.999 quantile (their own level is used).
    """

    curve_ids: list
    branch_ids: list
    moisture: np.ndarray
    k: np.ndarray
    covariance: np.ndarray
    residual_std: np.ndarray
    rss: float
    dof: int
    skipped: list
    noise_ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))
    noisier: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))


def fit_curves(points: pd.DataFrame) -> CurveFits:
    """Least squares of each curve's points alone (its branch's k's at its moisture).

    Parameters
    ----------
    points : pandas.DataFrame
        Included curve points with ``curve_id``, ``moisture_ratio``, ``area_x``,
        ``area_z``, ``edge_length`` and ``force`` (SI); optionally ``branch_id``.

    Returns
    -------
    CurveFits

    Raises
    ------
    ValueError
        If a curve's points name more than one branch.
    """
    codes, ids = pd.factorize(points["curve_id"], sort=False)
    fit = per_curve_least_squares(points[list(REGRESSORS)].to_numpy(float),
                                  points["force"].to_numpy(float), codes, len(ids))
    first = np.unique(codes, return_index=True)[1]
    moisture = points["moisture_ratio"].to_numpy(float)[first]
    if "branch_id" in points.columns:
        branch = points["branch_id"].astype(str).to_numpy()
        mixed = pd.Series(branch).groupby(codes).nunique().to_numpy() > 1
        if mixed.any():
            raise ValueError(f"cutting curves: curve(s) {list(ids[mixed])} name more than "
                             "one branch_id; a curve is cut from one branch")
        branches = branch[first]
    else:
        branches = np.asarray([str(c) for c in ids])
    ok = fit.fitted
    skipped = [(str(ids[g]), fit.reason[g]) for g in np.flatnonzero(~ok)]
    return CurveFits([str(c) for c in ids[ok]], [str(b) for b in branches[ok]], moisture[ok],
                     fit.coefficients[ok], fit.covariance[ok], fit.residual_std[ok],
                     float(fit.rss[ok].sum()), int(fit.dof[ok].sum()), skipped,
                     fit.noise_ratio[ok], fit.noisier[ok])


# --- stage 2: across curves --------------------------------------------------------------

@dataclass(frozen=True)
class PopulationSpread:
    """Branch-to-branch distribution of the k's at the reference moisture.

    Attributes
    ----------
    covariance : numpy.ndarray
        Sigma, the REML estimate [Pa^2, Pa*N/m, (N/m)^2] (see
        :mod:`headopt.calibration.random_effects`).
    sample_covariance : numpy.ndarray
        S, sample covariance (ddof 1) of the per-curve k's at T_ref (their observed
        scatter: each spread variance is at most its diagonal).
    within_covariance : numpy.ndarray
        Mean of the per-curve estimation covariances at T_ref (the force noise).
    sd_intervals : numpy.ndarray
        ``(3, 2)`` Q-profile interval of each spread sd at ``level``.
    level : float
        Confidence level of ``sd_intervals``.
    n_curves : int
        G.
    n_branches : int
        B, the independent units (branches; each curve its own branch when the records
        give no ``branch_id``).
    """

    covariance: np.ndarray
    sample_covariance: np.ndarray
    within_covariance: np.ndarray
    sd_intervals: np.ndarray
    level: float
    n_curves: int
    n_branches: int

    @property
    def sd(self) -> np.ndarray:
        """Spread standard deviation of each k [Pa, Pa, N/m]."""
        return np.sqrt(np.diag(self.covariance))

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix of the spread (0 off the diagonal where an sd is 0)."""
        sd = self.sd
        outer = np.outer(sd, sd)
        c = np.divide(self.covariance, outer, out=np.zeros_like(outer), where=outer > 0)
        np.fill_diagonal(c, 1.0)
        return c


@dataclass(frozen=True)
class CuttingFit:
    """Calibrated cutting coefficients: the mean, its uncertainty and the spread.

    Attributes
    ----------
    mean : numpy.ndarray
        Estimated population mean k_x [Pa], k_z [Pa], k_L [N/m] at the reference
        moisture (generalised least squares over the curves, each weighted by its
        information and the spread).
    mean_covariance : numpy.ndarray
        3x3 uncertainty (covariance) of ``mean``: leave-one-branch-out jackknife,
        including the fitted R. Not a spread of branches.
    mean_full_covariance : numpy.ndarray
        The same for (k_x, k_z, k_L[, R]).
    spread : PopulationSpread
        The branch-to-branch covariance of the k's (what a Monte Carlo samples).
    per_curve : pandas.DataFrame
        One row per curve fitted alone: ``curve_id``, ``branch_id``, ``moisture_ratio``,
        ``moisture_scale`` m(T_H) [-], the k's at the curve's own moisture (``<name>``)
        and at T_ref (``<name>_ref``) with standard errors (``_se``, ``_ref_se``), the
        calibrated mean at that moisture (``model_x``, ``model_z``, ``model_edge``),
        ``residual_std`` [N] and ``nonpositive_alone`` (a k of the curve alone <= 0).
    skipped : list of tuple
        ``(curve_id, reason)`` of the curves that could not be fitted alone.
    n_curves : int
        G.
    n_branches : int
        B (the intervals of the mean take B - 1 degrees of freedom).
    within_curve_residual_std : float
        Pooled residual sd of the curves fitted alone [N] (the force noise).
    reference_moisture_ratio, fibre_saturation : float
        T_ref and Mp [-].
    dry_to_green_ratio : float or None
        Fitted R [-], or None when not identifiable.
    dry_to_green_ratio_se : float or None
        Its standard error [-] (jackknife, delta method).
    pooled : PooledFit or None
        The pooled all-points fit (fitted curves, diagnostic), when computed.
    warnings : list of str
        What the user should look at (e.g. curves whose k's are non-positive alone).
    """

    mean: np.ndarray
    mean_covariance: np.ndarray
    mean_full_covariance: np.ndarray
    spread: PopulationSpread
    per_curve: pd.DataFrame
    skipped: list
    n_curves: int
    n_branches: int
    within_curve_residual_std: float
    reference_moisture_ratio: float
    fibre_saturation: float
    dry_to_green_ratio: float | None
    dry_to_green_ratio_se: float | None
    pooled: PooledFit | None = None
    warnings: list = field(default_factory=list)

    def params(self) -> dict[str, float]:
        """Mapping usable by :func:`headopt.laws.delimbing.cutting_coefficients`."""
        out = dict(zip(K_NAMES, (float(v) for v in self.mean), strict=True))
        out["reference_moisture_ratio"] = self.reference_moisture_ratio
        out["fibre_saturation_moisture"] = self.fibre_saturation
        out["dry_to_green_ratio"] = (self.dry_to_green_ratio
                                     if self.dry_to_green_ratio is not None else 1.0)
        return out

    @property
    def mean_se(self) -> np.ndarray:
        """Standard errors of the mean k's [Pa, Pa, N/m]."""
        return np.sqrt(np.diag(self.mean_covariance))

    def mean_intervals(self, level: float = 0.95) -> np.ndarray:
        """``(3, 2)`` t intervals of the mean k's (B - 1 degrees of freedom)."""
        t = stats.t.ppf(0.5 + level / 2, self.n_branches - 1)
        half = t * self.mean_se
        return np.column_stack([self.mean - half, self.mean + half])


def _nonpositive_warnings(curves: CurveFits) -> list[str]:
    out = []
    for cid, row, cov in zip(curves.curve_ids, curves.k, curves.covariance, strict=True):
        bad = [f"{n} = {v:.4g} (se {np.sqrt(cov[j, j]):.3g})"
               for j, (n, v) in enumerate(zip(K_NAMES, row, strict=True)) if v <= 0]
        if bad:
            out.append(f"curve {cid}: {', '.join(bad)} when fitted alone (non-positive); "
                       "kept in the fit, weighted by its information (check its records)")
    for cid, ratio, flag in zip(curves.curve_ids, curves.noise_ratio, curves.noisier,
                                strict=True):
        if flag:
            out.append(f"curve {cid}: its residual variance is {ratio:.3g} times the "
                       "campaign's noise model; its own noise level is used")
    return out


def fit_cutting_coefficients(points: pd.DataFrame, reference_moisture_ratio: float,
                             fibre_saturation: float, *, level: float = 0.95,
                             pooled: bool = True) -> CuttingFit:
    """Mean k's with their uncertainty, and their branch-to-branch spread (random effects).

    Parameters
    ----------
    points : pandas.DataFrame
        Included curve points with ``curve_id``, ``moisture_ratio``, ``area_x``,
        ``area_z``, ``edge_length`` [m^2, m^2, m] and ``force`` [N]; optionally
        ``branch_id`` (curves cut from one branch share its k's).
    reference_moisture_ratio : float
        T_ref at which the k's are reported [-].
    fibre_saturation : float
        Mp [-] (Wood Handbook Table 5-13).
    level : float
        Confidence level of the spread sd intervals [-].
    pooled : bool
        Also run the pooled all-points fit (fitted forces, diagnostic).

    Returns
    -------
    CuttingFit

    Raises
    ------
    ValueError
        If fewer than 3 branches have a curve that can be fitted alone.
    """
    t_ref, mp = float(reference_moisture_ratio), float(fibre_saturation)
    curves = fit_curves(points)
    branch_codes, branch_names = pd.factorize(pd.Series(curves.branch_ids), sort=False)
    if len(branch_names) < 3:
        raise ValueError(f"cutting coefficients: only {len(curves.curve_ids)} curve(s) on "
                         f"{len(branch_names)} branch(es) could be fitted alone (skipped: "
                         f"{curves.skipped}); need at least 3 branches")
    fit_ratio = _identifiable(curves.moisture, mp)
    c = _exponent(curves.moisture, t_ref, mp)
    re = fit_random_effects(curves.k, curves.covariance, c, branch_codes,
                            fit_ratio=fit_ratio, log_ratio_bounds=tuple(np.log(_R_BOUNDS)),
                            level=level)
    ratio = float(np.exp(re.log_ratio))
    jac = np.diag([1.0, 1.0, 1.0, ratio])  # d(k, R) / d(k, log R)
    full = jac @ re.covariance @ jac
    scale = np.exp(re.log_ratio * c)
    k_ref, v_ref = re.curve_values, re.curve_covariance
    s = np.cov(k_ref, rowvar=False, ddof=1)
    sd_ci = np.sqrt(re.spread_variance_intervals)
    spread = PopulationSpread(re.spread, s, np.mean(v_ref, axis=0), sd_ci, float(level),
                              re.n_curves, re.n_branches)
    params = dict(zip(K_NAMES, (float(v) for v in re.mean), strict=True),
                  reference_moisture_ratio=t_ref, fibre_saturation_moisture=mp,
                  dry_to_green_ratio=ratio if fit_ratio else 1.0)
    model = cutting_coefficients(curves.moisture, params)
    se = np.sqrt(np.diagonal(curves.covariance, axis1=1, axis2=2))
    per = {"curve_id": curves.curve_ids, "branch_id": curves.branch_ids,
           "moisture_ratio": curves.moisture, "moisture_scale": scale,
           **dict(zip(K_NAMES, curves.k.T, strict=True)),
           **{f"{n}_se": v for n, v in zip(K_NAMES, se.T, strict=True)},
           **{f"{n}_ref": v for n, v in zip(K_NAMES, k_ref.T, strict=True)},
           **{f"{n}_ref_se": v / scale for n, v in zip(K_NAMES, se.T, strict=True)},
           "model_x": np.broadcast_to(model.k_x, scale.shape).astype(float),
           "model_z": np.broadcast_to(model.k_z, scale.shape).astype(float),
           "model_edge": np.broadcast_to(model.k_edge, scale.shape).astype(float),
           "residual_std": curves.residual_std, "noise_ratio": curves.noise_ratio,
           "nonpositive_alone": np.any(curves.k <= 0, axis=1)}
    pooled_fit = None
    if pooled:
        pooled_fit = fit_pooled(points[list(REGRESSORS)].to_numpy(float),
                                points["force"].to_numpy(float),
                                points["moisture_ratio"].to_numpy(float), t_ref, mp)
    return CuttingFit(re.mean, full[:3, :3], full if fit_ratio else full[:3, :3], spread,
                      pd.DataFrame(per), curves.skipped, re.n_curves, re.n_branches,
                      float(np.sqrt(curves.rss / curves.dof)), t_ref, mp,
                      ratio if fit_ratio else None,
                      float(np.sqrt(full[3, 3])) if fit_ratio else None, pooled_fit,
                      _nonpositive_warnings(curves))
