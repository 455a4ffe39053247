"""Analyses of study results: summaries, exceedance probabilities, convergence, indices.

- :func:`summarize`: mean (Student-t interval), standard deviation (chi-square
  interval), quantiles with distribution-free order-statistic intervals.
- :func:`exceedance_probability`: P(Y > t) or P(Y < t) with a binomial interval
  (Wilson score or Clopper–Pearson exact).
- :func:`convergence`: an estimate and its interval against the sample size.
- :func:`sobol_indices`: S1, ST, S2 with bootstrap intervals (SALib), over groups.
- :func:`morris_indices`: μ, μ*, σ of elementary effects (SALib).

Failed samples are never silently dropped: every function reports how many it left out,
and the Sobol and Morris estimators, which need every row of their designs, refuse to
run on a design with failures.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import scipy.stats
from SALib.analyze import morris as salib_morris
from SALib.analyze import sobol as salib_sobol

from headopt.uq.intervals import binomial_interval
from headopt.uq.intervals import check_level as _check_level
from headopt.uq.results import StudyResults

__all__ = [
    "ProbabilityEstimate",
    "binomial_interval",
    "exceedance_probability",
    "summarize",
    "UndefinedOutputError",
    "convergence",
    "SobolIndices",
    "MorrisIndices",
    "sobol_indices",
    "morris_indices",
]


class UndefinedOutputError(ValueError):
    """An index estimator met an output undefined (NaN) in some samples of its design.

    ``output`` and ``count``: which, and in how many samples.
    """

    def __init__(self, message: str, output: str, count: int) -> None:
        super().__init__(message)
        self.output = output
        self.count = count


def _finite(values: Any, what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float).ravel()
    bad = int((~np.isfinite(arr)).sum())
    if bad:
        raise ValueError(f"{what}: {bad} non-finite value(s) among {arr.size}; pass the "
                         "successful samples only (StudyResults.values drops failures)")
    if arr.size == 0:
        raise ValueError(f"{what}: no values")
    return arr


@dataclass(frozen=True)
class ProbabilityEstimate:
    """A probability with a confidence interval."""

    probability: float
    lower: float
    upper: float
    count: int
    n: int
    conf_level: float
    method: str

    def as_dict(self) -> dict[str, Any]:
        """Plain dict."""
        return dict(self.__dict__)


def exceedance_probability(values: Any, threshold: float, *, above: bool = True,
                           conf_level: float = 0.95,
                           method: str = "wilson") -> ProbabilityEstimate:
    """Probability that an output exceeds (or falls below) a threshold.

    Parameters
    ----------
    values : array-like
        Output values of the successful samples [unit of the output].
    threshold : float
        Threshold [unit of the output].
    above : bool
        ``True``: P(Y > threshold) (peak torque above a limit); ``False``:
        P(Y < threshold) (c_adh below a target).
    conf_level : float
        Confidence level [-].
    method : {"wilson", "clopper-pearson"}
        Binomial interval.

    Returns
    -------
    ProbabilityEstimate
        Estimate, interval, count and n.
    """
    arr = _finite(values, "exceedance_probability")
    k = int((arr > threshold).sum() if above else (arr < threshold).sum())
    lo, hi = binomial_interval(k, arr.size, conf_level, method)
    return ProbabilityEstimate(k / arr.size, lo, hi, k, int(arr.size), conf_level, method)


def _order_statistic_interval(sorted_values: np.ndarray, q: float, conf_level: float
                              ) -> tuple[float, float]:
    n = sorted_values.size
    alpha = 1.0 - conf_level
    lo_rank = int(scipy.stats.binom.ppf(alpha / 2, n, q))          # 1-based rank l
    hi_rank = int(scipy.stats.binom.ppf(1 - alpha / 2, n, q)) + 1  # 1-based rank u
    lo = sorted_values[lo_rank - 1] if lo_rank >= 1 else -np.inf
    hi = sorted_values[hi_rank - 1] if hi_rank <= n else np.inf
    return float(lo), float(hi)


def summarize(results: StudyResults | pd.DataFrame, outputs: list[str] | None = None, *,
              conf_level: float = 0.95,
              quantiles: tuple[float, ...] = (0.05, 0.5, 0.95)) -> pd.DataFrame:
    """Summary statistics of each output with confidence intervals.

    Parameters
    ----------
    results : StudyResults or DataFrame
        Study results (failed rows are left out and counted).
    outputs : list of str, optional
        Outputs (default: all the model's outputs).
    conf_level : float
        Confidence level of every interval [-].
    quantiles : tuple of float
        Quantile levels [-]; each gets an order-statistic interval (exact, distribution
        free; infinite where n is too small to bound it).

    Returns
    -------
    pandas.DataFrame
        One row per output: ``n`` (the successful samples in which it is defined),
        ``n_failed``, ``n_undefined`` (successful samples that leave it undefined:
        :attr:`StudyResults.undefined`), ``mean``, ``mean_lower``,
        ``mean_upper``, ``std``, ``std_lower``, ``std_upper``, ``min``, ``max`` and
        ``q<level>`` / ``q<level>_lower`` / ``q<level>_upper``.
    """
    conf_level = _check_level(conf_level)
    if isinstance(results, StudyResults):
        frame, names = results.frame, list(outputs or results.outputs)
    else:
        frame = results
        if outputs is None:
            raise ValueError("summarize(DataFrame) needs the output names")
        names = list(outputs)
    ok = frame["status"] == "ok" if "status" in frame else pd.Series(True, index=frame.index)
    undefined = results.undefined if isinstance(results, StudyResults) else ()
    rows = []
    for name in names:
        x = frame.loc[ok, name].to_numpy(dtype=float)
        n_undefined = int(np.isnan(x).sum()) if name in undefined else 0
        if n_undefined:
            x = x[~np.isnan(x)]
        x = np.sort(_finite(x, f"summarize({name!r})"))
        n = x.size
        mean = float(x.mean())
        std = float(x.std(ddof=1)) if n > 1 else float("nan")
        row: dict[str, Any] = {"output": name, "n": n, "n_failed": int((~ok).sum()),
                               "n_undefined": n_undefined,
                               "mean": mean, "std": std, "min": float(x[0]),
                               "max": float(x[-1])}
        if n > 1:
            t = scipy.stats.t.isf((1 - conf_level) / 2, n - 1)
            half = t * std / np.sqrt(n)
            chi_lo = scipy.stats.chi2.ppf((1 - conf_level) / 2, n - 1)
            chi_hi = scipy.stats.chi2.isf((1 - conf_level) / 2, n - 1)
            row |= {"mean_lower": mean - half, "mean_upper": mean + half,
                    "std_lower": std * np.sqrt((n - 1) / chi_hi),
                    "std_upper": std * np.sqrt((n - 1) / chi_lo)}
        else:
            row |= {"mean_lower": -np.inf, "mean_upper": np.inf,
                    "std_lower": 0.0, "std_upper": np.inf}
        for q in quantiles:
            tag = f"q{q:g}"
            row[tag] = float(np.quantile(x, q))
            row[f"{tag}_lower"], row[f"{tag}_upper"] = _order_statistic_interval(x, q,
                                                                                 conf_level)
        rows.append(row)
    return pd.DataFrame(rows).set_index("output")


def convergence(values: Any, *, statistic: str = "mean", threshold: float | None = None,
                above: bool = True, sizes: Any = None, conf_level: float = 0.95,
                method: str = "wilson") -> pd.DataFrame:
    """An estimate and its interval against the sample size (prefixes of the samples).

    Parameters
    ----------
    values : array-like
        Output values in sample order [unit].
    statistic : {"mean", "exceedance"}
        The mean (t interval) or P(Y > threshold) / P(Y < threshold) (binomial interval).
    threshold : float, optional
        Threshold for ``exceedance`` [unit].
    above : bool
        Direction of the exceedance.
    sizes : array-like of int, optional
        Prefix sizes [-] (default: powers of two from 16, and n).
    conf_level : float
        Confidence level [-].
    method : str
        Binomial interval method for ``exceedance``.

    Returns
    -------
    pandas.DataFrame
        Columns ``n``, ``estimate``, ``lower``, ``upper``, ``half_width``.
    """
    arr = _finite(values, "convergence")
    if sizes is None:
        sizes = [2 ** k for k in range(4, int(np.log2(arr.size)) + 1)]
        if not sizes or sizes[-1] != arr.size:
            sizes.append(arr.size)
    sizes = sorted({int(s) for s in sizes})
    if sizes[0] < 2 or sizes[-1] > arr.size:
        raise ValueError(f"sizes must lie in [2, {arr.size}], got {sizes[0]}..{sizes[-1]}")
    rows = []
    for n in sizes:
        x = arr[:n]
        if statistic == "mean":
            est = float(x.mean())
            half = float(scipy.stats.t.isf((1 - conf_level) / 2, n - 1) * x.std(ddof=1)
                         / np.sqrt(n))
            lo, hi = est - half, est + half
        elif statistic == "exceedance":
            if threshold is None:
                raise ValueError("statistic='exceedance' needs a threshold")
            e = exceedance_probability(x, threshold, above=above, conf_level=conf_level,
                                       method=method)
            est, lo, hi = e.probability, e.lower, e.upper
        else:
            raise ValueError(f"statistic must be 'mean' or 'exceedance', got {statistic!r}")
        rows.append({"n": n, "estimate": est, "lower": lo, "upper": hi,
                     "half_width": 0.5 * (hi - lo)})
    return pd.DataFrame(rows)


def _complete_output(results: StudyResults, output: str, method: str) -> np.ndarray:
    if results.samples.method != method:
        raise ValueError(f"these results come from a {results.samples.method!r} design; "
                         f"{method} indices need a {method!r} design")
    failed = results.n_failed
    if failed:
        raise ValueError(f"{failed} of {results.samples.n} evaluations failed (see "
                         "StudyResults.failures()); the estimator needs every row of the "
                         "design: fix the model or its input ranges")
    undefined = results.n_undefined(output)
    if undefined:
        raise UndefinedOutputError(
            f"{output} is undefined in {undefined} of {results.samples.n} samples; the "
            "estimator needs it in every row of the design", output, undefined)
    return results.values(output, ok_only=False)


def _bootstrap_seed(results: StudyResults) -> int:
    ss = np.random.SeedSequence(results.samples.root_seed, spawn_key=(2,))
    return int(ss.generate_state(1, np.uint32)[0]) | 1  # SALib ignores a seed of 0


@dataclass(frozen=True)
class SobolIndices:
    """Sobol indices of one output with bootstrap half-widths (conf_level)."""

    output: str
    names: tuple[str, ...]
    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    S2: np.ndarray | None
    S2_conf: np.ndarray | None
    conf_level: float
    n_base: int

    def to_frame(self) -> pd.DataFrame:
        """First and total indices with their intervals, one row per input or group."""
        return pd.DataFrame({"S1": self.S1, "S1_conf": self.S1_conf,
                             "S1_lower": self.S1 - self.S1_conf,
                             "S1_upper": self.S1 + self.S1_conf,
                             "ST": self.ST, "ST_conf": self.ST_conf,
                             "ST_lower": self.ST - self.ST_conf,
                             "ST_upper": self.ST + self.ST_conf},
                            index=pd.Index(self.names, name="input"))

    def ranked(self) -> pd.DataFrame:
        """:meth:`to_frame` ranked by the total index, largest first (``rank`` 1)."""
        return _ranked(self.to_frame(), "ST")

    def second_order_frame(self) -> pd.DataFrame:
        """Second-order indices of every pair with their half-widths."""
        if self.S2 is None:
            raise ValueError("second-order indices were not computed")
        rows = [{"input_1": self.names[i], "input_2": self.names[j], "S2": self.S2[i, j],
                 "S2_conf": self.S2_conf[i, j]}
                for i in range(len(self.names)) for j in range(i + 1, len(self.names))]
        return pd.DataFrame(rows)


def sobol_indices(results: StudyResults, output: str, *, num_resamples: int = 1000,
                  conf_level: float = 0.95) -> SobolIndices:
    """Sobol indices of one output of a Saltelli design (SALib ``analyze.sobol``).

    Parameters
    ----------
    results : StudyResults
        Results of a :func:`headopt.uq.saltelli_sample` design.
    output : str
        Output name.
    num_resamples : int
        Bootstrap resamples [-] (seeded from the study's root seed).
    conf_level : float
        Confidence level of the bootstrap intervals [-].

    Returns
    -------
    SobolIndices
        S1, ST (and S2) per input or group with half-widths.
    """
    y = _complete_output(results, output, "saltelli")
    if not np.std(y) > 0:
        raise ValueError(f"output {output!r} is constant over the design; Sobol indices are "
                         "undefined")
    info = results.samples.info
    si = salib_sobol.analyze(info["problem"], y, calc_second_order=info["calc_second_order"],
                             num_resamples=num_resamples, conf_level=_check_level(conf_level),
                             seed=_bootstrap_seed(results))
    second = info["calc_second_order"]
    return SobolIndices(output, tuple(info["groups"]), np.asarray(si["S1"]),
                        np.asarray(si["S1_conf"]), np.asarray(si["ST"]),
                        np.asarray(si["ST_conf"]),
                        np.asarray(si["S2"]) if second else None,
                        np.asarray(si["S2_conf"]) if second else None,
                        conf_level, int(info["n_base"]))


@dataclass(frozen=True)
class MorrisIndices:
    """Morris statistics of one output (elementary effects per unit probability)."""

    output: str
    names: tuple[str, ...]
    mu: np.ndarray
    mu_star: np.ndarray
    mu_star_conf: np.ndarray
    sigma: np.ndarray
    conf_level: float
    trajectories: int

    def to_frame(self) -> pd.DataFrame:
        """μ, μ*, its half-width and σ, one row per input or group."""
        return pd.DataFrame({"mu": self.mu, "mu_star": self.mu_star,
                             "mu_star_conf": self.mu_star_conf, "sigma": self.sigma},
                            index=pd.Index(self.names, name="input"))

    def ranked(self) -> pd.DataFrame:
        """:meth:`to_frame` ranked by μ*, largest first (``rank`` 1)."""
        return _ranked(self.to_frame(), "mu_star")


def _ranked(frame: pd.DataFrame, by: str) -> pd.DataFrame:
    """``frame`` sorted by ``by``, descending, with its rank (ties share the best)."""
    out = frame.sort_values(by, ascending=False, kind="stable")
    out.insert(0, "rank", out[by].rank(ascending=False, method="min").astype(int))
    return out


def morris_indices(results: StudyResults, output: str, *, num_resamples: int = 1000,
                   conf_level: float = 0.95) -> MorrisIndices:
    """Morris μ, μ* and σ of one output (SALib ``analyze.morris``).

    Parameters
    ----------
    results : StudyResults
        Results of a :func:`headopt.uq.morris_sample` design.
    output : str
        Output name.
    num_resamples : int
        Bootstrap resamples for the μ* interval [-].
    conf_level : float
        Confidence level [-].

    Returns
    -------
    MorrisIndices
        The statistics per input or group.
    """
    y = _complete_output(results, output, "morris")
    info = results.samples.info
    si = salib_morris.analyze(info["problem"], results.samples.u, y,
                              num_resamples=num_resamples, conf_level=_check_level(conf_level),
                              num_levels=info["num_levels"], seed=_bootstrap_seed(results))
    return MorrisIndices(output, tuple(info["groups"]), np.asarray(si["mu"], dtype=float),
                         np.asarray(si["mu_star"], dtype=float),
                         np.asarray(si["mu_star_conf"], dtype=float),
                         np.asarray(si["sigma"], dtype=float), conf_level,
                         int(info["trajectories"]))
