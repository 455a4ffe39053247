"""Fit candidate distributions to a sample: maximum likelihood, goodness of fit, bootstrap.

The candidates are ``scipy.stats`` families: ``norm`` (loc, scale) and the positive
two-parameter families ``lognorm`` (s, scale), ``weibull_min`` (c, scale) and ``gamma``
(a, scale), with ``loc`` fixed at 0 (strengths are positive; a free location makes the
three-parameter fits ill-conditioned on a few hundred tests). Each fit reports its
log-likelihood, AIC = 2k - 2 ln L, the Kolmogorov-Smirnov statistic and p-value and the
Anderson-Darling statistic A^2 against the fitted distribution. The KS p-value is
computed with the fitted parameters (Lilliefors' caveat: it is optimistic); AIC is the
criterion that picks the family.

Bootstrap confidence intervals resample the data with replacement (percentile method),
refit the chosen family and record its parameters, mean and standard deviation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, special, stats

__all__ = [
    "CANDIDATE_FAMILIES",
    "DistributionFit",
    "FitComparison",
    "fit_family",
    "fit_candidates",
    "bootstrap_fit",
    "anderson_darling_statistic",
]

CANDIDATE_FAMILIES = ("norm", "lognorm", "weibull_min", "gamma")
_PARAM_NAMES = {
    "norm": ("loc", "scale"),
    "lognorm": ("s", "scale"),
    "weibull_min": ("c", "scale"),
    "gamma": ("a", "scale"),
}


@dataclass(frozen=True)
class DistributionFit:
    """A fitted distribution and its goodness of fit.

    Attributes
    ----------
    family : str
        ``scipy.stats`` name.
    parameters : dict
        Keyword arguments rebuilding it: ``getattr(scipy.stats, family)(**parameters)``.
    loglik : float
        Maximised log-likelihood.
    aic : float
        Akaike information criterion ``2k - 2 loglik``.
    ks_statistic, ks_pvalue : float
        Kolmogorov-Smirnov test against the fitted distribution.
    ad_statistic : float
        Anderson-Darling A^2 against the fitted distribution.
    n : int
        Sample size.
    """

    family: str
    parameters: dict[str, float]
    loglik: float
    aic: float
    ks_statistic: float
    ks_pvalue: float
    ad_statistic: float
    n: int

    def frozen(self):
        """The fitted ``scipy.stats`` frozen distribution."""
        return getattr(stats, self.family)(**self.parameters)

    @property
    def mean(self) -> float:
        """Mean of the fitted distribution."""
        return float(self.frozen().mean())

    @property
    def std(self) -> float:
        """Standard deviation of the fitted distribution."""
        return float(self.frozen().std())


@dataclass
class FitComparison:
    """All candidate fits of one sample, best (lowest AIC) first."""

    quantity: str
    fits: list[DistributionFit]
    bootstrap: dict[str, tuple[float, float]] = field(default_factory=dict)
    bootstrap_samples: int = 0
    seed: int | None = None

    @property
    def best(self) -> DistributionFit:
        """The fit with the lowest AIC."""
        return self.fits[0]


def _mle(family: str, x: np.ndarray) -> dict[str, float]:
    """Maximum-likelihood parameters of a family (closed forms where they exist)."""
    if family == "norm":
        return {"loc": float(np.mean(x)), "scale": float(np.std(x))}
    if np.any(x <= 0):
        raise ValueError(f"{family} needs a positive sample; got min {np.min(x)!r}")
    if family == "lognorm":
        lx = np.log(x)
        return {"s": float(np.std(lx)), "scale": float(np.exp(np.mean(lx)))}
    if family == "gamma":
        # profile likelihood in the shape a: log(a) - digamma(a) = log(mean) - mean(log)
        s = float(np.log(np.mean(x)) - np.mean(np.log(x)))
        a = (3 - s + np.sqrt((s - 3) ** 2 + 24 * s)) / (12 * s)  # Minka's start
        for _ in range(50):
            f = np.log(a) - special.digamma(a) - s
            fp = 1 / a - special.polygamma(1, a)
            step = f / fp
            a = max(a - step, a / 10)
            if abs(step) < 1e-12 * a:
                break
        return {"a": float(a), "scale": float(np.mean(x) / a)}
    if family == "weibull_min":
        # profile likelihood in the shape c (x scaled by its median for conditioning):
        # g(c) = 1/c + mean(ln x) - sum(x^c ln x) / sum(x^c) = 0, decreasing in c
        ref = float(np.median(x))
        lx = np.log(x / ref)
        mean_lx = float(np.mean(lx))

        def g(c: float) -> float:
            w = np.exp(c * (lx - lx.max()))
            return 1.0 / c + mean_lx - float(np.sum(w * lx) / np.sum(w))

        lo, hi = 1e-3, 1.0
        while g(hi) > 0 and hi < 1e4:
            hi *= 2.0
        c = float(optimize.brentq(g, lo, hi, xtol=1e-14, rtol=1e-13))
        scale = ref * float(np.mean(np.exp(c * lx))) ** (1.0 / c)
        return {"c": c, "scale": scale}
    raise ValueError(f"unknown family {family!r}; expected one of {CANDIDATE_FAMILIES}")


def _moments(family: str, p: dict[str, float]) -> tuple[float, float]:
    """Closed-form mean and standard deviation of a fitted family."""
    if family == "norm":
        return p["loc"], p["scale"]
    if family == "lognorm":
        m = p["scale"] * np.exp(p["s"] ** 2 / 2)
        return float(m), float(m * np.sqrt(np.expm1(p["s"] ** 2)))
    if family == "gamma":
        return p["a"] * p["scale"], float(np.sqrt(p["a"]) * p["scale"])
    g1 = special.gamma(1 + 1 / p["c"])
    g2 = special.gamma(1 + 2 / p["c"])
    return float(p["scale"] * g1), float(p["scale"] * np.sqrt(g2 - g1**2))


def anderson_darling_statistic(x: np.ndarray, cdf) -> float:
    """Anderson-Darling A^2 of a sample against a fully specified CDF.

    Parameters
    ----------
    x : numpy.ndarray
        Sample [any unit].
    cdf : callable
        CDF of the hypothesised distribution [same unit as x].

    Returns
    -------
    float
        A^2 = -n - (1/n) sum (2i - 1) [ln F(x_(i)) + ln(1 - F(x_(n+1-i)))].
    """
    xs = np.sort(np.asarray(x, dtype=float))
    n = xs.size
    u = np.clip(cdf(xs), 1e-300, 1 - 1e-16)
    i = np.arange(1, n + 1)
    return float(-n - np.mean((2 * i - 1) * (np.log(u) + np.log1p(-u[::-1]))))


def _check_sample(x, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float).ravel()
    if arr.size < 3:
        raise ValueError(f"{name}: need at least 3 values to fit a distribution, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: sample holds NaN or infinite values")
    return arr


def fit_family(x: Sequence[float], family: str) -> DistributionFit:
    """Fit one family by maximum likelihood and test its goodness of fit.

    Parameters
    ----------
    x : sequence of float
        Sample [any unit, e.g. Pa].
    family : str
        ``norm``, ``lognorm``, ``weibull_min`` or ``gamma``.

    Returns
    -------
    DistributionFit
    """
    arr = _check_sample(x, family)
    params = _mle(family, arr)
    dist = getattr(stats, family)(**params)
    loglik = float(np.sum(dist.logpdf(arr)))
    k = len(params)
    ks = stats.kstest(arr, dist.cdf)
    return DistributionFit(family, params, loglik, 2 * k - 2 * loglik,
                           float(ks.statistic), float(ks.pvalue),
                           anderson_darling_statistic(arr, dist.cdf), int(arr.size))


def fit_candidates(x: Sequence[float], quantity: str = "sample",
                   families: Sequence[str] = CANDIDATE_FAMILIES) -> FitComparison:
    """Fit every candidate family; sort by AIC (best first).

    Parameters
    ----------
    x : sequence of float
        Sample [any unit].
    quantity : str
        Name of the quantity (for messages and reports).
    families : sequence of str
        Families to try.

    Returns
    -------
    FitComparison
    """
    arr = _check_sample(x, quantity)
    fits = []
    for fam in families:
        if fam != "norm" and np.any(arr <= 0):
            continue
        fits.append(fit_family(arr, fam))
    fits.sort(key=lambda f: f.aic)
    return FitComparison(quantity, fits)


def bootstrap_fit(x: Sequence[float], family: str, n_boot: int, seed: int,
                  level: float = 0.95) -> tuple[dict[str, tuple[float, float]], np.ndarray]:
    """Percentile bootstrap intervals of a family's parameters, mean and std.

    Parameters
    ----------
    x : sequence of float
        Sample [any unit].
    family : str
        Family refitted on each resample.
    n_boot : int
        Number of resamples [-].
    seed : int
        Root seed of the resampling.
    level : float
        Confidence level [-].

    Returns
    -------
    intervals : dict
        ``{name: (low, high)}`` for each parameter and for ``mean`` and ``std``.
    replicates : numpy.ndarray
        ``(n_boot, n_params + 2)`` bootstrap replicates (parameters, mean, std).
    """
    arr = _check_sample(x, family)
    if n_boot < 10:
        raise ValueError(f"n_boot must be >= 10, got {n_boot}")
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    names = list(_PARAM_NAMES[family]) + ["mean", "std"]
    reps = np.empty((n_boot, len(names)))
    idx = rng.integers(0, arr.size, size=(n_boot, arr.size))
    for b in range(n_boot):
        sample = arr[idx[b]]
        p = _mle(family, sample)
        reps[b, :-2] = [p[k] for k in _PARAM_NAMES[family]]
        reps[b, -2:] = _moments(family, p)
    alpha = (1 - level) / 2
    lo = np.quantile(reps, alpha, axis=0)
    hi = np.quantile(reps, 1 - alpha, axis=0)
    return {n: (float(a), float(b)) for n, a, b in zip(names, lo, hi, strict=True)}, reps
