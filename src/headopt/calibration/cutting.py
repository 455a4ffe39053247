"""The cutting coefficients k_Sx, k_Sz, k_L from force-penetration curves (paper Eq. 3).

Model: ``F = m(T_H) [k_x A_xeq(p) + k_z A_zeq(p) + k_L L_eq(p)]`` where the k's hold at
the reference moisture ratio and ``m(T_H) = f(T_H) / f(T_ref)`` is the moisture law of
:func:`headopt.laws.delimbing.cutting_coefficients` (Wood Handbook Eq. 5-3 factor with
ratio R = P12/Pg and fibre saturation Mp). For a given R the model is linear in the k's;
R is found by minimising the residual sum of squares over R (a one-dimensional profile),
and the joint covariance of (k_x, k_z, k_L, R) is the Gauss-Newton ``s^2 (J^T J)^-1``
at the optimum. When every curve lies at or above Mp (or at one moisture), R is not
identifiable and is not fitted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import optimize

from headopt.calibration.leastsq import LinearFit, linear_least_squares
from headopt.laws.delimbing import cutting_coefficients
from headopt.laws.wood import moisture_factor

__all__ = ["CuttingFit", "K_NAMES", "fit_cutting_coefficients", "fit_curves_individually"]

K_NAMES = ("cutting_coefficient_x", "cutting_coefficient_z", "cutting_coefficient_edge")
_R_BOUNDS = (1.0 + 1e-6, 6.0)


@dataclass(frozen=True)
class CuttingFit:
    """Calibrated cutting coefficients.

    Attributes
    ----------
    linear : LinearFit
        The least-squares fit of the k's at the optimal moisture ratio R.
    mean : numpy.ndarray
        k_x [Pa], k_z [Pa], k_L [N/m] at the reference moisture.
    covariance : numpy.ndarray
        3x3 covariance of the k's (marginal over R when R is fitted).
    reference_moisture_ratio : float
        T_ref [-].
    fibre_saturation : float
        Mp [-].
    dry_to_green_ratio : float or None
        Fitted R [-], or None when not identifiable.
    dry_to_green_ratio_se : float or None
        Its standard error [-].
    full_covariance : numpy.ndarray
        Covariance of (k_x, k_z, k_L[, R]).
    moisture_scale : numpy.ndarray
        m(T_H) of every point [-].
    """

    linear: LinearFit
    mean: np.ndarray
    covariance: np.ndarray
    reference_moisture_ratio: float
    fibre_saturation: float
    dry_to_green_ratio: float | None
    dry_to_green_ratio_se: float | None
    full_covariance: np.ndarray
    moisture_scale: np.ndarray

    def params(self) -> dict[str, float]:
        """Mapping usable by :func:`headopt.laws.delimbing.cutting_coefficients`."""
        out = dict(zip(K_NAMES, (float(v) for v in self.mean), strict=True))
        out["reference_moisture_ratio"] = self.reference_moisture_ratio
        out["fibre_saturation_moisture"] = self.fibre_saturation
        out["dry_to_green_ratio"] = (self.dry_to_green_ratio
                                     if self.dry_to_green_ratio is not None else 1.0)
        return out


def _scale(moisture, ratio: float, reference: float, mp: float) -> np.ndarray:
    return (np.asarray(moisture_factor(moisture, ratio, mp), dtype=float)
            / float(moisture_factor(reference, ratio, mp)))


def fit_cutting_coefficients(design: np.ndarray, force: np.ndarray, moisture: np.ndarray,
                             reference_moisture_ratio: float,
                             fibre_saturation: float) -> CuttingFit:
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
    CuttingFit
    """
    x = np.asarray(design, dtype=float)
    y = np.asarray(force, dtype=float)
    t = np.asarray(moisture, dtype=float)
    identifiable = np.any(t < fibre_saturation - 1e-9) and np.ptp(np.minimum(
        t, fibre_saturation)) > 1e-6
    if not identifiable:
        scale = np.ones_like(y) * 0 + _scale(t, 1.0 + 1e-6, reference_moisture_ratio,
                                             fibre_saturation)
        lin = linear_least_squares(x * scale[:, None], y, K_NAMES)
        return CuttingFit(lin, lin.coefficients, lin.covariance, reference_moisture_ratio,
                          fibre_saturation, None, None, lin.covariance, scale)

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
    # Gauss-Newton Jacobian in (k, R): d/dR of m(T) = m(T) * dlog m / dR
    mp = fibre_saturation
    expo = ((mp - np.minimum(t, mp)) - (mp - min(reference_moisture_ratio, mp))) / (mp - 0.12)
    dscale = scale * expo / ratio
    jac = np.column_stack([x * scale[:, None], (x @ lin.coefficients) * dscale])
    colscale = np.sqrt(np.sum(jac**2, axis=0))
    js = jac / colscale
    cov_full = lin.sigma**2 * np.linalg.inv(js.T @ js) / np.outer(colscale, colscale)
    return CuttingFit(lin, lin.coefficients, cov_full[:3, :3], reference_moisture_ratio,
                      fibre_saturation, ratio, float(np.sqrt(cov_full[3, 3])), cov_full,
                      scale)


def fit_curves_individually(points: pd.DataFrame, fit: CuttingFit) -> pd.DataFrame:
    """The k's of each curve alone, scaled back to each curve's own moisture.

    Parameters
    ----------
    points : pandas.DataFrame
        Included curve points with ``curve_id``, ``moisture_ratio``, ``area_x``,
        ``area_z``, ``edge_length`` and ``force`` (SI).
    fit : CuttingFit
        The pooled fit (only its moisture law is used, to report the pooled model).

    Returns
    -------
    pandas.DataFrame
        One row per curve: moisture, per-curve k's at that moisture [Pa, Pa, N/m], their
        standard errors, and the pooled model's k's at that moisture.
    """
    rows = []
    params = fit.params()
    for cid, grp in points.groupby("curve_id", sort=False):
        x = grp[["area_x", "area_z", "edge_length"]].to_numpy(float)
        try:
            lin = linear_least_squares(x, grp["force"].to_numpy(float), K_NAMES)
        except ValueError:
            continue
        t = float(grp["moisture_ratio"].iloc[0])
        model = cutting_coefficients(t, params)
        rows.append({"curve_id": cid, "moisture_ratio": t,
                     **{f"{n}": v for n, v in zip(K_NAMES, lin.coefficients, strict=True)},
                     **{f"{n}_se": v for n, v in zip(K_NAMES, lin.standard_errors,
                                                     strict=True)},
                     "model_x": float(model.k_x), "model_z": float(model.k_z),
                     "model_edge": float(model.k_edge)})
    return pd.DataFrame(rows)
