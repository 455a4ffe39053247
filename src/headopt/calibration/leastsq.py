"""Ordinary least squares with the parameter covariance and residual diagnostics.

The cutting law F(p) = k_Sx A_xeq(p) + k_Sz A_zeq(p) + k_L L_eq(p) is linear in the k's,
so the k's follow from one linear least-squares problem over all curve points, with
covariance ``s^2 (X^T X)^-1`` where ``s^2 = RSS / (n - k)`` (Gauss-Markov, independent
homoscedastic force noise). The solve uses a QR factorisation on column-scaled data
(the columns differ by orders of magnitude: m^2 against m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["LinearFit", "linear_least_squares"]


@dataclass(frozen=True)
class LinearFit:
    """Result of a linear least-squares fit ``y ~ X beta``.

    Attributes
    ----------
    names : tuple of str
        Parameter names.
    coefficients : numpy.ndarray
        Estimates beta_hat.
    covariance : numpy.ndarray
        ``s^2 (X^T X)^-1``.
    residuals : numpy.ndarray
        ``y - X beta_hat``.
    fitted : numpy.ndarray
        ``X beta_hat``.
    sigma : float
        Residual standard deviation s.
    dof : int
        Residual degrees of freedom n - k.
    r_squared : float
        Coefficient of determination.
    condition_number : float
        Condition number of the column-scaled design.
    """

    names: tuple[str, ...]
    coefficients: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray
    fitted: np.ndarray
    sigma: float
    dof: int
    r_squared: float
    condition_number: float

    @property
    def standard_errors(self) -> np.ndarray:
        """Square roots of the covariance diagonal."""
        return np.sqrt(np.diag(self.covariance))

    def confidence_intervals(self, level: float = 0.95) -> np.ndarray:
        """``(k, 2)`` t-intervals of the coefficients at ``level``."""
        t = stats.t.ppf(0.5 + level / 2, self.dof)
        half = t * self.standard_errors
        return np.column_stack([self.coefficients - half, self.coefficients + half])

    def mahalanobis_squared(self, truth) -> float:
        """``(beta_hat - truth)^T C^-1 (beta_hat - truth)`` (chi-square with k dof)."""
        d = self.coefficients - np.asarray(truth, dtype=float)
        return float(d @ np.linalg.solve(self.covariance, d))


def linear_least_squares(design, response, names) -> LinearFit:
    """Solve ``response ~ design @ beta`` by least squares, with covariance.

    Parameters
    ----------
    design : array_like
        ``(n, k)`` design matrix [unit of each regressor].
    response : array_like
        ``(n,)`` observations [response unit].
    names : sequence of str
        The k parameter names.

    Returns
    -------
    LinearFit

    Raises
    ------
    ValueError
        On NaN, shape mismatch, too few points, or a rank-deficient design.
    """
    x = np.asarray(design, dtype=float)
    y = np.asarray(response, dtype=float).ravel()
    names = tuple(names)
    if x.ndim != 2 or x.shape[0] != y.size or x.shape[1] != len(names):
        raise ValueError(f"design {x.shape} does not match response ({y.size},) and "
                         f"{len(names)} names")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("least squares: design or response holds NaN or inf")
    n, k = x.shape
    if n <= k:
        raise ValueError(f"least squares: need more than {k} points, got {n}")
    scale = np.sqrt(np.sum(x**2, axis=0))
    if np.any(scale == 0):
        bad = [nm for nm, s in zip(names, scale, strict=True) if s == 0]
        raise ValueError(f"least squares: regressor(s) {bad} are identically zero")
    xs = x / scale
    q, r = np.linalg.qr(xs)
    sv = np.linalg.svd(r, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    if not np.isfinite(cond) or cond > 1e10:
        raise ValueError(f"least squares: design is rank deficient (condition {cond:.3g}); "
                         "the regressors cannot be told apart by these records")
    beta_s = np.linalg.solve(r, q.T @ y)
    beta = beta_s / scale
    fitted = x @ beta
    res = y - fitted
    dof = n - k
    s2 = float(res @ res) / dof
    rinv = np.linalg.inv(r)
    cov = s2 * (rinv @ rinv.T) / np.outer(scale, scale)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(res @ res) / ss_tot if ss_tot > 0 else 1.0
    return LinearFit(names, beta, cov, res, fitted, float(np.sqrt(s2)), dof, r2, cond)
