"""Random effects of the cutting coefficients: per-curve least squares and the meta-analysis.

Two array-level stages, both vectorised over curves (no Python loop over curves), so
that a campaign of 64 curves fits in a few tens of milliseconds and the coverage of the
stated intervals can be checked on hundreds of generated campaigns.

Stage 1, :func:`per_curve_least_squares`: each curve's k's by least squares of its own
points, with a heteroscedasticity-robust sandwich covariance ``A^-1 X' W X A^-1`` whose
point variances ``W`` come from the campaign's noise model ``a + b F^2`` (constant,
proportional to the force, or both), fitted to the squared residuals of all curves with
their exact expectation under the hat matrix (so it is unbiased whichever the noise);
a curve much noisier than the model (beyond the 0.999 chi-square quantile) keeps its own
level. The per-point HC2 sandwich is kept for comparison: its noise, on a k carried by a
few points (k_L: the first points of a cut), biases the spread upwards.

Stage 2, :func:`fit_random_effects`: a random-effects meta-analysis of the per-curve
estimates with their covariances known,

``k_i = m(T_i; R) (mu + b_branch(i)) + e_i``,  ``b ~ N(0, Sigma)``,  ``e_i ~ N(0, V_i)``,

where curves cut from one branch share that branch's effect ``b`` (a curve is its own
branch when no branch is given) and ``m = R^c(T)`` is the moisture law. Everything is
computed in standardised units (each k divided by the median of its per-curve values)
so that the three coefficients, whose SI values differ by ten orders of magnitude, are
comparable. The fit alternates

* the moisture ratio ``R`` with the mean, by the generalised-least-squares estimating
  equations ``sum X_i' C_i^-1 (k_i - m_i mu) = 0``, ``C_i = m_i^2 Sigma + V_i`` (Gauss-Newton
  with the weights renewed); no log of a per-curve k is taken, so a curve whose k is
  non-positive alone is kept with the weight of its information;
* ``Sigma`` given ``R``: the curves of a branch are first combined into the branch's
  estimate (generalised least squares, exact under the model); while R settles, each
  variance ``Sigma_jj`` is the REML estimate of the one-coefficient model
  ``y_cj ~ N(mu_j, Sigma_jj + V_cjj)`` (Fisher scoring); then the full Sigma is the REML
  estimate of the joint model ``y_c ~ N(mu, Sigma + V_c)`` (Cholesky factor, BFGS with
  the analytic gradient), which lets a k that a curve determines poorly alone (k_L)
  borrow from its correlations with the others; each variance is held at most at the
  observed variance of the per-curve values.

Intervals:

* the spread sd's: the Q-profile interval (Viechtbauer 2007): the generalised Q
  statistic ``sum (y_c - mu_hat)^2 / (tau^2 + v_c)`` is chi-square with (branches - 1)
  degrees of freedom at the true ``tau^2``, exactly under the model given ``R`` and the
  ``V``'s; the interval is the set of ``tau^2`` it does not reject;
* the mean k's and ``R``: the leave-one-branch-out jackknife of the estimating
  equations (one Newton step per branch left out, so cheap: the CR3 member of the
  cluster-robust family, which takes each branch's leverage into account), with t
  intervals on (branches - 1) degrees of freedom. It stays right when curves of one
  branch share its k's, when the spread is not normal and when a few curves carry R;
  the plain clustered sandwich stated R's error ~10 % too small in the generated
  campaigns.

Why scipy and not a linear mixed model (statsmodels ``MixedLM``): the per-curve
covariances ``V_i`` are known from stage 1 and differ from curve to curve (a mixed
model on the points would need a point-noise model for every curve), the moisture law
makes the mean non-linear in ``R``, and the two-stage form costs a few 3x3 solves per
curve; statsmodels would be a new dependency for a slower fit of a less fitting model.

References
----------
.. [1] Jackson, D., Riley, R., White, I. R. (2011). Multivariate meta-analysis: potential
   and promise. Statistics in Medicine 30(20), 2481-2498.
.. [2] Viechtbauer, W. (2007). Confidence intervals for the amount of heterogeneity in
   meta-analysis. Statistics in Medicine 26(1), 37-52.
.. [3] MacKinnon, J. G., White, H. (1985). Some heteroskedasticity-consistent covariance
   matrix estimators with improved finite sample properties. J. Econometrics 29, 305-325.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

__all__ = ["CurveLeastSquares", "RandomEffectsFit", "per_curve_least_squares",
           "fit_random_effects", "q_profile_interval"]

#: condition number of a curve's column-scaled design beyond which its k's are not fitted
MAX_CONDITION = 1e7
_TINY = 1e-300
_JITTER = 1e-20  # added to standardised per-curve variances: V = 0 (noise-free) stays invertible


@dataclass(frozen=True)
class CurveLeastSquares:
    """Each curve's k's by least squares of its own points.

    Attributes
    ----------
    coefficients : numpy.ndarray
        ``(G, 3)`` estimates (NaN where not fitted).
    covariance : numpy.ndarray
        ``(G, 3, 3)`` sandwich covariance ``A^-1 X' diag(sigma_n^2) X A^-1`` with each
        point's noise variance from the campaign's noise model (see ``noise_model``).
    hc2_covariance : numpy.ndarray
        ``(G, 3, 3)`` HC2 sandwich (each point's own squared residual).
    classical_covariance : numpy.ndarray
        ``(G, 3, 3)`` ``s^2 (X^T X)^-1`` (constant noise within the curve).
    residual_std : numpy.ndarray
        ``(G,)`` residual sd [response unit].
    rss : numpy.ndarray
        ``(G,)`` residual sums of squares.
    dof : numpy.ndarray
        ``(G,)`` residual degrees of freedom.
    condition : numpy.ndarray
        ``(G,)`` condition number of the column-scaled design.
    fitted : numpy.ndarray
        ``(G,)`` whether the curve's k's could be fitted.
    reason : list of str
        Why a curve was not fitted ('' when it was).
    noise_ratio : numpy.ndarray
        ``(G,)`` the curve's squared residuals over what the campaign's noise model
        predicts (about 1; chi-square over its degrees of freedom).
    noisier : numpy.ndarray
        ``(G,)`` curves whose ``noise_ratio`` exceeds the 0.999 quantile: their covariance
        is scaled by it (their own noise level is used).
    noise_model : tuple of float
        ``(a [unit^2], b [-])`` of the point variance ``a + b F_hat^2``.
    """

    coefficients: np.ndarray
    covariance: np.ndarray
    hc2_covariance: np.ndarray
    classical_covariance: np.ndarray
    residual_std: np.ndarray
    rss: np.ndarray
    dof: np.ndarray
    condition: np.ndarray
    fitted: np.ndarray
    reason: list
    noise_ratio: np.ndarray
    noisier: np.ndarray
    noise_model: tuple


def per_curve_least_squares(design, response, group, n_groups: int) -> CurveLeastSquares:
    """Least squares of every group of points alone, all groups at once.

    Parameters
    ----------
    design : array_like
        ``(n, 3)`` regressors [unit of each regressor].
    response : array_like
        ``(n,)`` observations [response unit].
    group : array_like
        ``(n,)`` integer group of each point, ``0 .. n_groups - 1``; every group has a point.
    n_groups : int
        Number of groups G.

    Returns
    -------
    CurveLeastSquares
    """
    x = np.asarray(design, dtype=float)
    y = np.asarray(response, dtype=float).ravel()
    grp = np.asarray(group, dtype=int).ravel()
    order = np.argsort(grp, kind="stable")
    x, y, grp = x[order], y[order], grp[order]
    counts = np.bincount(grp, minlength=n_groups)
    if np.any(counts == 0):
        raise ValueError("per_curve_least_squares: every group needs at least one point")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    scale = np.sqrt(np.add.reduceat(x**2, starts, axis=0))
    safe = np.where(scale > 0, scale, 1.0)
    xs = x / safe[grp]
    outer = xs[:, :, None] * xs[:, None, :]
    a = np.add.reduceat(outer, starts, axis=0)
    ev = np.linalg.eigvalsh(a)
    cond = np.sqrt(ev[:, -1] / np.maximum(ev[:, 0], _TINY))
    cond = np.where(ev[:, 0] > 0, cond, np.inf)
    fitted = (counts > 3) & np.all(scale > 0, axis=1) & (cond <= MAX_CONDITION)
    reason = []
    for g in range(n_groups):
        if counts[g] <= 3:
            reason.append(f"need more than 3 points, got {counts[g]}")
        elif not np.all(scale[g] > 0):
            reason.append("a regressor is identically zero on this curve")
        elif not cond[g] <= MAX_CONDITION:
            reason.append(f"design is rank deficient (condition {cond[g]:.3g}); the "
                          "regressors cannot be told apart by this curve alone")
        else:
            reason.append("")
    ainv = np.linalg.inv(np.where(fitted[:, None, None], a, np.eye(3)))
    beta_s = np.einsum("gij,gj->gi", ainv, np.add.reduceat(xs * y[:, None], starts, axis=0))
    res = y - np.einsum("ni,ni->n", xs, beta_s[grp])
    lev = np.einsum("ni,nij,nj->n", xs, ainv[grp], xs)
    dof = counts - 3
    rss = np.bincount(grp, weights=res**2, minlength=n_groups)
    s2 = rss / np.maximum(dof, 1)
    u = res**2 / np.maximum(1.0 - lev, 1e-12)  # HC2: E[u] = var of the point's noise
    unscale = 1.0 / (safe[:, :, None] * safe[:, None, :])
    hc2 = (ainv @ np.add.reduceat(outer * u[:, None, None], starts, axis=0) @ ainv) * unscale
    var, coef = _noise_model(res, y - res, xs, ainv, lev, grp, starts, fitted[grp])
    model_var = np.bincount(grp, weights=var, minlength=n_groups)
    ratio = np.bincount(grp, weights=u, minlength=n_groups) / np.maximum(model_var, _TINY)
    # effective degrees of freedom of the ratio (Satterthwaite: the noise varies along a
    # curve, so its squared residuals do not count equally)
    eff = (model_var**2 / np.maximum(np.bincount(grp, weights=var**2, minlength=n_groups),
                                     _TINY) * dof / np.maximum(counts, 1))
    eff = np.maximum(eff, 1.0)
    noisier = fitted & (ratio > stats.chi2.ppf(0.999, eff) / eff)
    var = var * np.where(noisier, ratio, 1.0)[grp]
    meat = np.add.reduceat(outer * var[:, None, None], starts, axis=0)
    cov = (ainv @ meat @ ainv) * unscale
    classical = s2[:, None, None] * ainv * unscale
    beta = np.where(fitted[:, None], beta_s / safe, np.nan)
    return CurveLeastSquares(beta, cov, hc2, classical, np.sqrt(s2), rss, dof, cond, fitted,
                             reason, ratio, noisier, coef)


def _nonnegative_fit(q, y, w) -> np.ndarray:
    """Weighted least squares of ``y ~ q @ (a, b)`` with a, b >= 0."""
    qw = q * w[:, None]
    gram, rhs = q.T @ qw, qw.T @ y
    coef = np.linalg.lstsq(gram, rhs, rcond=None)[0]
    if np.all(coef >= 0):
        return coef
    best, best_r = None, np.inf
    for j in range(2):
        c = np.zeros(2)
        c[j] = max(rhs[j] / max(gram[j, j], _TINY), 0.0)
        r = float(w @ (y - q @ c) ** 2)
        if r < best_r:
            best, best_r = c, r
    return best


def _noise_model(res, fitted_force, xs, ainv, lev, grp, starts, use):
    """Every point's noise variance ``a + b F_hat^2``, one (a, b >= 0) for the campaign.

    The squared residuals have the exact expectation ``E[e_n^2] = ((I - H) W (I - H))_nn``
    for ``W = diag(a + b z)`` (H the curve's hat matrix, ``z = F_hat^2 / max F_hat^2``),
    linear in (a, b): ``a (1 - h_n) + b [z_n (1 - 2 h_n) + x_n' A^-1 M_z A^-1 x_n]`` with
    ``M_z = sum_m z_m x_m x_m'``. (a, b) is their weighted least squares (weights
    ``1 / E[e^2]^2``, iterated) over all points of the fitted curves: a noise constant in
    newtons (b = 0), proportional to the force (a = 0), or both. Two numbers from all
    the points are nearly exact and unbiased; each point's own squared residual (HC2) or
    a curve's own noise level (~37 degrees of freedom) would put their noise into the
    weights of the meta-analysis, whose spread estimate it biases upwards where a
    curve's noise on a k is much larger than the spread (k_L); and HC2's
    ``e^2 / (1 - h)`` is itself biased when the noise varies along the curve.

    Returns
    -------
    var : numpy.ndarray
        ``(n,)`` noise variance of each point [unit^2].
    coef : tuple of float
        ``(a [unit^2], b [-])``.
    """
    f2 = fitted_force**2
    ref = max(float(np.max(f2[use])) if np.any(use) else 1.0, _TINY)
    z = f2 / ref
    mz = np.add.reduceat(xs[:, :, None] * xs[:, None, :] * z[:, None, None], starts, axis=0)
    inner = ainv @ mz @ ainv
    q0 = 1.0 - lev
    q1 = z * (1.0 - 2.0 * lev) + np.einsum("ni,nij,nj->n", xs, inner[grp], xs)
    e2 = res[use] ** 2
    q0u, q1u = q0[use], q1[use]
    scale0 = max(float(np.mean(e2)), _TINY)
    coef = np.array([scale0, 0.0])
    for _ in range(5):  # var(e^2) = 2 E[e^2]^2: weights 1 / E[e^2]^2
        expect = np.maximum(coef[0] * q0u + coef[1] * q1u, 1e-12 * scale0)
        coef = _nonnegative_fit(np.column_stack([q0u, q1u]), e2, 1.0 / expect**2)
    var = np.maximum(coef[0] + coef[1] * z, 1e-12 * scale0)
    return var, (float(coef[0]), float(coef[1]) / ref)


# --- the one- and two-coefficient random-effects models ---------------------------------

def _reml_tau2(y: np.ndarray, v: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """REML tau_j^2 of ``y_cj ~ N(mu_j, tau_j^2 + v_cj)`` on ``[0, cap_j]``, all j at once.

    Fisher scoring of the restricted likelihood (score and expected information in
    closed form), started from the moment estimate, projected on the bounds.
    """
    n = y.shape[0]
    if n < 2:
        return np.zeros(y.shape[1])
    t2 = np.clip(np.var(y, axis=0, ddof=1) - np.mean(v, axis=0), 0.0, cap)
    for _ in range(200):
        w = 1.0 / (t2 + v)
        sw = w.sum(axis=0)
        mu = np.sum(w * y, axis=0) / sw
        r2 = (y - mu) ** 2
        sw2, sw3 = (w**2).sum(axis=0), (w**3).sum(axis=0)
        score = 0.5 * (np.sum(w**2 * r2, axis=0) - sw + sw2 / sw)
        info = 0.5 * sw2 - sw3 / sw + 0.5 * (sw2 / sw) ** 2
        new = np.clip(t2 + score / np.maximum(info, _TINY), 0.0, cap)
        done = np.abs(new - t2) <= 1e-12 * np.maximum(cap, _TINY)
        t2 = new
        if np.all(done):
            break
    return t2


def q_profile_interval(y, v, level: float = 0.95) -> tuple[float, float]:
    """Q-profile interval of tau^2 in ``y_c ~ N(mu, tau^2 + v_c)`` (Viechtbauer 2007).

    Parameters
    ----------
    y : array_like
        ``(n,)`` estimates [any unit].
    v : array_like
        ``(n,)`` their known variances [unit^2].
    level : float
        Confidence level [-].

    Returns
    -------
    tuple of float
        ``(low, high)`` of tau^2 [unit^2]; a bound is 0 where even ``tau^2 = 0`` is not
        rejected on that side.
    """
    y = np.asarray(y, dtype=float)
    v = np.maximum(np.asarray(v, dtype=float), _TINY)
    n = y.size

    def q(t2: float) -> float:
        w = 1.0 / (t2 + v)
        mu = (w @ y) / w.sum()
        return float(w @ (y - mu) ** 2)

    alpha = 1.0 - level
    out = []
    for target in (stats.chi2.ppf(1 - alpha / 2, n - 1), stats.chi2.ppf(alpha / 2, n - 1)):
        if q(0.0) <= target:
            out.append(0.0)
            continue
        hi = max(float(np.var(y)), 1e-300)
        while q(hi) > target:
            hi *= 4.0
        out.append(float(optimize.brentq(lambda t, q0=target: q(t) - q0, 0.0, hi,
                                         xtol=1e-14 * hi, rtol=1e-12)))
    return out[0], out[1]


# --- the joint fit ---------------------------------------------------------------------

@dataclass(frozen=True)
class RandomEffectsFit:
    """Result of :func:`fit_random_effects` (SI units of the inputs).

    Attributes
    ----------
    mean : numpy.ndarray
        ``(3,)`` population mean at the reference moisture.
    log_ratio : float
        log R (0 when not fitted).
    covariance : numpy.ndarray
        ``(4, 4)`` jackknife covariance of (mean, log R) by branch (the last
        row and column 0 when R is not fitted).
    spread : numpy.ndarray
        ``(3, 3)`` branch-to-branch covariance Sigma.
    spread_variance_intervals : numpy.ndarray
        ``(3, 2)`` Q-profile interval of each Sigma_jj.
    branch_estimates : numpy.ndarray
        ``(B, 3)`` each branch's k's at the reference moisture (its curves combined).
    branch_covariance : numpy.ndarray
        ``(B, 3, 3)`` their estimation covariances.
    curve_values : numpy.ndarray
        ``(G, 3)`` each curve's k's at the reference moisture.
    curve_covariance : numpy.ndarray
        ``(G, 3, 3)`` their estimation covariances.
    scale : numpy.ndarray
        ``(3,)`` the standardising unit of each k.
    n_curves, n_branches : int
        G and B.
    iterations : int
        Passes of the (R, Sigma) alternation.
    """

    mean: np.ndarray
    log_ratio: float
    covariance: np.ndarray
    spread: np.ndarray
    spread_variance_intervals: np.ndarray
    branch_estimates: np.ndarray
    branch_covariance: np.ndarray
    curve_values: np.ndarray
    curve_covariance: np.ndarray
    scale: np.ndarray
    n_curves: int
    n_branches: int
    iterations: int


def _profile_mean(k, m, cinv):
    """GLS mean of ``k_i ~ N(m_i mu, C_i)``."""
    a = np.einsum("g,gij->ij", m**2, cinv)
    rhs = np.einsum("g,gij,gj->i", m, cinv, k)
    return np.linalg.solve(a, rhs)


def _fit_log_ratio(k, v, c, sigma, previous: float | None, bounds) -> float:
    """The log R solving the estimating equation of the mean (iteratively reweighted GLS).

    Gauss-Newton steps on (mu, log R) with the weights ``(m_i^2 Sigma + V_i)^-1``
    renewed at every step, until R stops moving: R then solves the GLS equation
    ``sum X_i' C_i^-1 r_i = 0`` with no term from the covariance, so an error in Sigma
    does not bias it and its variance needs no correction for Sigma being estimated.
    The first call starts from the best of a grid over the bounds.
    """
    if previous is None:
        grid = np.linspace(bounds[0], bounds[1], 25)
        logr = float(grid[int(np.argmin([_gls_objective(g, k, v, c, sigma) for g in grid]))])
    else:
        logr = previous
    for _ in range(100):
        m = np.exp(c * logr)
        w = np.linalg.inv(m[:, None, None] ** 2 * sigma + v)
        mu = _profile_mean(k, m, w)
        r = k - m[:, None] * mu
        x = np.zeros((k.shape[0], 3, 4))
        x[:, :, :3] = m[:, None, None] * np.eye(3)
        x[:, :, 3] = (c * m)[:, None] * mu
        xtw = np.einsum("gia,gij->gaj", x, w)
        step = np.linalg.solve(np.einsum("gaj,gjb->ab", xtw, x),
                               np.einsum("gaj,gj->a", xtw, r))[3]
        new = float(np.clip(logr + step, bounds[0], bounds[1]))
        if abs(new - logr) < 1e-10:
            return new
        logr = new
    return logr


def _gls_objective(logr: float, k, v, c, sigma) -> float:
    """GLS sum of squares of ``k_i ~ m_i(R) mu`` (weights at this R), mean profiled."""
    m = np.exp(c * logr)
    w = np.linalg.inv(m[:, None, None] ** 2 * sigma + v)
    r = k - m[:, None] * _profile_mean(k, m, w)
    return float(np.einsum("gi,gij,gj->", r, w, r))


def _branches(y, u, cluster, n_branches):
    """Combine the curves of each branch (GLS): the branch estimates and covariances."""
    if n_branches == y.shape[0]:
        order = np.argsort(cluster)
        return y[order], u[order]
    w = np.linalg.inv(u)
    wb = np.zeros((n_branches, 3, 3))
    np.add.at(wb, cluster, w)
    rhs = np.zeros((n_branches, 3))
    np.add.at(rhs, cluster, np.einsum("gij,gj->gi", w, y))
    vb = np.linalg.inv(wb)
    return np.einsum("bij,bj->bi", vb, rhs), vb


def _spread(yb, vb, cap) -> np.ndarray:
    """Working Sigma while R settles: REML variances one k at a time, no correlation."""
    return np.diag(_reml_tau2(yb, np.diagonal(vb, axis1=1, axis2=2), np.maximum(cap, 0.0)))


def _joint_nll(chol: np.ndarray, y: np.ndarray, v: np.ndarray) -> tuple[float, np.ndarray]:
    """Restricted negative log-likelihood of ``y_c ~ N(mu, L L' + V_c)`` and its gradient.

    With ``C_c = L L' + V_c``, ``A = sum C_c^-1`` and mu profiled (GLS), the gradient in
    Sigma is ``(sum C^-1 - sum C^-1 r r' C^-1 - sum C^-1 A^-1 C^-1) / 2``, and in L twice
    that times L (lower triangle).
    """
    low = np.zeros((3, 3))
    low[np.tril_indices(3)] = chol
    cov = low @ low.T + v
    sign, logdet = np.linalg.slogdet(cov)
    if np.any(sign <= 0):
        return np.inf, np.zeros_like(chol)
    cinv = np.linalg.inv(cov)
    a = cinv.sum(axis=0)
    ainv = np.linalg.inv(a)
    mu = ainv @ np.einsum("bij,bj->i", cinv, y)
    cr = np.einsum("bij,bj->bi", cinv, y - mu)
    value = 0.5 * float(logdet.sum() + np.einsum("bi,bi->", y - mu, cr)
                        + np.linalg.slogdet(a)[1])
    grad_sigma = 0.5 * (a - np.einsum("bi,bj->ij", cr, cr)
                        - np.einsum("bij,jk,bkl->il", cinv, ainv, cinv))
    grad = 2.0 * (0.5 * (grad_sigma + grad_sigma.T)) @ low
    return value, grad[np.tril_indices(3)]


def _reml_joint(y: np.ndarray, v: np.ndarray, start: np.ndarray, cap: np.ndarray):
    """Sigma by REML of the joint (three-coefficient) model, from ``start``.

    The joint model uses each curve's full estimation covariance, so a k that a curve
    determines poorly alone (k_L) borrows from its correlation with the others, in the
    noise and in the spread. Cholesky parametrisation (positive semi-definite by
    construction), BFGS with the analytic gradient; each variance is then held at most
    at the observed scatter ``cap`` (rows and columns scaled, which keeps the matrix
    positive semi-definite).
    """
    starts = []
    for guess in (start, np.cov(y, rowvar=False) - np.mean(v, axis=0)):  # and the moments
        w, vec = np.linalg.eigh(0.5 * (guess + guess.T))
        psd = (vec * np.maximum(w, 0.0)) @ vec.T
        jitter = 1e-9 * max(float(np.mean(np.diag(psd))), 1e-12) + 1e-14
        starts.append(np.linalg.cholesky(psd + jitter * np.eye(3))[np.tril_indices(3)])
    x0 = min(starts, key=lambda x: _joint_nll(x, y, v)[0])
    res = optimize.minimize(_joint_nll, x0, args=(y, v), jac=True, method="BFGS",
                            options={"maxiter": 500, "gtol": 1e-9})
    best = res.x if res.fun <= _joint_nll(x0, y, v)[0] else x0
    low = np.zeros((3, 3))
    low[np.tril_indices(3)] = best
    sigma = low @ low.T
    d = np.sqrt(np.minimum(1.0, np.maximum(cap, 0.0) / np.maximum(np.diag(sigma), _TINY)))
    return sigma * np.outer(d, d)


def _scores(theta, k, c, cinv, fit_ratio: bool) -> np.ndarray:
    """Per-curve estimating functions of (mu, log R): the GLS equations, weights held."""
    mu, logr = theta[:3], theta[3]
    m = np.exp(c * logr)
    r = k - m[:, None] * mu
    cr = np.einsum("gij,gj->gi", cinv, r)
    psi = np.zeros((k.shape[0], 4))
    psi[:, :3] = m[:, None] * cr
    if fit_ratio:
        psi[:, 3] = c * m * (cr @ mu)
    return psi


def _jackknife(theta, k, c, cinv, cluster, n_branches, fit_ratio: bool) -> np.ndarray:
    """Leave-one-branch-out jackknife covariance of (mu, log R), one Newton step each.

    Each branch left out moves the estimate by ``J_(-c)^-1 psi_c`` (one Newton step of
    the remaining branches' estimating equations from the full estimate, weights held),
    which is the jackknife with the leverage of each branch taken into account (CR3 of
    the cluster-robust family): it stays right when a few curves carry R.
    """
    p = 4 if fit_ratio else 3
    jac = np.zeros((k.shape[0], p, p))
    for a in range(p):
        h = 1e-6 * max(1.0, abs(theta[a]))
        tp, tm = theta.copy(), theta.copy()
        tp[a] += h
        tm[a] -= h
        jac[:, :, a] = (_scores(tp, k, c, cinv, fit_ratio)[:, :p]
                        - _scores(tm, k, c, cinv, fit_ratio)[:, :p]) / (2 * h)
    psi = _scores(theta, k, c, cinv, fit_ratio)[:, :p]
    psi_b = np.zeros((n_branches, p))
    jac_b = np.zeros((n_branches, p, p))
    np.add.at(psi_b, cluster, psi)
    np.add.at(jac_b, cluster, jac)
    # pseudo-inverse: leaving out the only branch that informs R makes the system singular
    shift = np.einsum("bij,bj->bi", np.linalg.pinv(jac.sum(axis=0)[None] - jac_b), psi_b)
    dev = shift - shift.mean(axis=0)
    out = np.zeros((4, 4))
    out[:p, :p] = (n_branches - 1) / n_branches * dev.T @ dev
    return 0.5 * (out + out.T)


def fit_random_effects(k, covariance, exponent, cluster, *, fit_ratio: bool,
                       log_ratio_bounds: tuple[float, float] = (1e-6, np.log(6.0)),
                       level: float = 0.95, max_iterations: int = 30) -> RandomEffectsFit:
    """Mean k's, moisture ratio and branch-to-branch spread from per-curve estimates.

    Parameters
    ----------
    k : array_like
        ``(G, 3)`` each curve's k's at its own moisture [SI].
    covariance : array_like
        ``(G, 3, 3)`` their estimation covariances [SI^2].
    exponent : array_like
        ``(G,)`` c(T_i), with ``m(T_i) = R^c(T_i)`` [-].
    cluster : array_like
        ``(G,)`` integer branch of each curve, ``0 .. B - 1``.
    fit_ratio : bool
        Fit R (else R = 1, m = 1).
    log_ratio_bounds : tuple of float
        Bounds of log R [-].
    level : float
        Level of the spread variance intervals [-].
    max_iterations : int
        Cap on the passes of the (R, Sigma) alternation.

    Returns
    -------
    RandomEffectsFit

    Raises
    ------
    ValueError
        With fewer than 3 branches.
    """
    k = np.asarray(k, dtype=float)
    cluster = np.asarray(cluster, dtype=int)
    n_curves, n_branches = k.shape[0], int(cluster.max()) + 1
    if n_branches < 3:
        raise ValueError(f"random effects: need at least 3 branches, got {n_branches}")
    scale = np.median(np.abs(k), axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    ks = k / scale
    vs = np.asarray(covariance, dtype=float) / np.outer(scale, scale) + _JITTER * np.eye(3)
    c = np.asarray(exponent, dtype=float) if fit_ratio else np.zeros(n_curves)
    sigma = 0.01 * np.eye(3)  # start: a 10 % spread of each k (standardised units)
    logr, it = 0.0, 0
    prev = None
    for it in range(1, max_iterations + 1):  # noqa: B007
        if fit_ratio:
            logr = _fit_log_ratio(ks, vs, c, sigma, prev, log_ratio_bounds)
        m = np.exp(c * logr)
        y, u = ks / m[:, None], vs / (m**2)[:, None, None]
        yb, vb = _branches(y, u, cluster, n_branches)
        sigma = _spread(yb, vb, np.var(y, axis=0, ddof=1))
        if not fit_ratio or (prev is not None and abs(logr - prev) < 1e-5):
            break
        prev = logr
    # the joint REML once R has settled, and R again with its weights, until both stay
    for _ in range(10):
        sigma = _reml_joint(yb, vb, sigma, np.var(y, axis=0, ddof=1))
        if not fit_ratio:
            break
        prev = logr
        logr = _fit_log_ratio(ks, vs, c, sigma, logr, log_ratio_bounds)
        m = np.exp(c * logr)
        y, u = ks / m[:, None], vs / (m**2)[:, None, None]
        yb, vb = _branches(y, u, cluster, n_branches)
        if abs(logr - prev) < 1e-9:
            break
    cinv = np.linalg.inv(m[:, None, None] ** 2 * sigma + vs)
    mu = _profile_mean(ks, m, cinv)
    theta = np.append(mu, logr)
    cov = _jackknife(theta, ks, c, cinv, cluster, n_branches, fit_ratio)
    units = np.append(scale, 1.0)
    ci = np.array([q_profile_interval(yb[:, j], vb[:, j, j], level) for j in range(3)])
    s2 = scale**2
    return RandomEffectsFit(mu * scale, float(logr), cov * np.outer(units, units),
                            sigma * np.outer(scale, scale), ci * s2[:, None],
                            yb * scale, vb * np.outer(scale, scale), y * scale,
                            u * np.outer(scale, scale), scale, n_curves, n_branches, it)
