"""Rare events: P(failure) = P(g(X) ≤ 0) far below what plain Monte Carlo can afford.

Two methods, both working in the standard normal space ``z`` of an
:class:`~headopt.uq.InputSpace` (``x = T(z)``: quantile maps of the marginals, ``μ + L z``
for a joint normal group):

- :func:`subset_simulation` (Au & Beck, 2001): P(F) as a product of conditional
  probabilities ``p0`` of nested events ``g ≤ b_1 > b_2 > ... > 0``, each level
  populated by modified Metropolis chains started from the previous level's failures.
  It works on any vectorised limit state and states its own error. By default it makes
  4 independent runs and states the coefficient of variation of their mean from their
  spread, with Student-t intervals on 3 degrees of freedom: one run's own formula (the
  chains' correlation factor γ of Au & Beck, Eq. 27-29, summed over levels treated as
  uncorrelated) understates the error, because the levels are correlated (each level's
  chains start from the previous level's failures) — stated 0.29 against 0.39 observed
  on a linear limit state at N = 1000, its 95 % interval covering 89 of 100 runs.
- :func:`form` (first-order reliability method): the design point ``z*`` nearest the
  origin on ``g = 0``, found by IPOPT with CasADi's exact gradients, ``β = ±‖z*‖``,
  ``P ≈ Φ(-β)``. Exact when ``g(T(z))`` is linear in ``z``; otherwise an approximation
  whose error depends on the curvature of the limit state at ``z*`` (it has no
  statistical error bar; check it against subset simulation or Monte Carlo).

References
----------
.. [1] Au, S.-K., Beck, J. L. (2001). Estimation of small failure probabilities in high
   dimensions by subset simulation. Probabilistic Engineering Mechanics 16(4), 263-277.
.. [2] Hasofer, A. M., Lind, N. C. (1974). Exact and invariant second-moment code format.
   J. Eng. Mech. Div. ASCE 100, 111-121.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import scipy.stats

from headopt.uq.inputs import InputSpace, UncertainInput

__all__ = ["RareEventEstimate", "subset_simulation", "form", "FormResult"]


def _space(inputs: InputSpace | list[UncertainInput]) -> InputSpace:
    return inputs if isinstance(inputs, InputSpace) else InputSpace(inputs)


@dataclass(frozen=True)
class RareEventEstimate:
    """A small probability with its stated error."""

    probability: float
    cov: float
    lower: float
    upper: float
    n_evaluations: int
    method: str
    levels: tuple[float, ...] = ()
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def standard_error(self) -> float:
        """Standard error: coefficient of variation × probability."""
        return self.cov * self.probability


def _evaluate(limit_state: Callable, space: InputSpace, z: np.ndarray) -> np.ndarray:
    g = np.asarray(limit_state(space.from_standard_normal(z)), dtype=float).reshape(-1)
    if g.shape != (z.shape[0],):
        raise ValueError(f"limit_state returned shape {g.shape}, expected ({z.shape[0]},)")
    bad = ~np.isfinite(g)
    if bad.any():
        raise ValueError(f"limit_state returned {int(bad.sum())} non-finite value(s); the "
                         "rare-event estimate cannot treat them as safe or failed (check the "
                         "input ranges of the limit state)")
    return g


def _gamma(indicator: np.ndarray, p: float) -> float:
    """Chain correlation factor γ (Au & Beck 2001, Eq. 27-29); indicator is chains × steps."""
    n_chains, steps = indicator.shape
    n = n_chains * steps
    r0 = p * (1.0 - p)
    if r0 <= 0 or steps < 2:
        return 0.0
    gamma = 0.0
    for tau in range(1, steps):
        prod = (indicator[:, :-tau] * indicator[:, tau:]).sum()
        r = prod / (n - tau * n_chains) - p * p
        gamma += 2.0 * (1.0 - tau / steps) * r / r0
    return max(gamma, 0.0)


def subset_simulation(limit_state: Callable[[dict[str, np.ndarray]], np.ndarray],
                      inputs: InputSpace | list[UncertainInput], seed: int, *,
                      n_per_level: int = 1000, p0: float = 0.1, max_levels: int = 12,
                      proposal_sd: float = 1.0, conf_level: float = 0.95,
                      repeats: int = 4) -> RareEventEstimate:
    """Subset simulation of P(g(X) ≤ 0).

    With ``repeats = R > 1`` (the default, R = 4) the estimate is the mean of R
    independent runs and its cov is measured from their spread (``std / (mean √R)``),
    which needs no approximation; the interval ``p·exp(±t·cov)`` takes Student's t on
    R - 1 degrees of freedom (the cov is itself estimated from R runs). Measured on
    g = 3.5 - (u1 + u2)/√2 at N = 1000: stated cov 0.161 against 0.159 observed, the
    95 % interval covering 96 of 100 runs. With ``repeats = 1`` the stated coefficient
    of variation is Au & Beck's from one run, which neglects the correlation between
    levels: it matched the observed spread on a linear limit state at N = 2000 (ratio
    1.01) but understated it at N = 1000 (0.29 against 0.39; its 95 % interval covered
    89 of 100 runs) and by ~1.5x on the five-input stall model.

    Parameters
    ----------
    limit_state : callable
        Vectorised ``g(inputs: dict of arrays) -> array``; failure is ``g ≤ 0``.
        Use a model's output, e.g. ``lambda x: stall.function(x)["stall_margin_N"]``.
    inputs : InputSpace or list of UncertainInput
        Continuous inputs (marginals, joint normal groups, fixed values).
    seed : int
        Root seed [-] (draws from ``SeedSequence(seed, spawn_key=(3,))``, or
        ``(3, r)`` for repeat ``r``).
    n_per_level : int
        Samples per level N [-]; ``p0·N`` must be a whole number ≥ 2.
    p0 : float
        Conditional probability of each intermediate level [-].
    max_levels : int
        Level cap [-].
    proposal_sd : float
        Standard deviation of the component-wise Gaussian proposal [-].
    conf_level : float
        Level of the interval ``p·exp(±z·cov)`` (lognormal approximation) [-].
    repeats : int
        Independent runs (streams ``spawn_key=(3, r)``) whose spread gives the cov [-];
        1 for a single run with Au & Beck's stated cov (stream ``spawn_key=(3,)``).

    Returns
    -------
    RareEventEstimate
        Probability, stated coefficient of variation, interval, evaluation count and
        the intermediate thresholds (of the first run).
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    if repeats > 1:
        runs = [_subset_once(limit_state, inputs, seed, (3, r), n_per_level, p0, max_levels,
                             proposal_sd, conf_level) for r in range(repeats)]
        p = np.array([r.probability for r in runs])
        mean = float(p.mean())
        cov = float(p.std(ddof=1) / (mean * np.sqrt(repeats))) if mean > 0 else np.inf
        # the cov is itself estimated from `repeats` runs: Student's t on repeats - 1 dof
        zq = scipy.stats.t.isf((1 - conf_level) / 2, repeats - 1)
        return RareEventEstimate(mean, cov, mean * float(np.exp(-zq * cov)),
                                 mean * float(np.exp(zq * cov)),
                                 int(sum(r.n_evaluations for r in runs)), "subset_simulation",
                                 runs[0].levels,
                                 {"repeats": repeats, "run_probabilities": p.tolist(),
                                  "au_beck_cov_of_mean": float(np.mean([r.cov for r in runs])
                                                               / np.sqrt(repeats)),
                                  "seed": int(seed), "p0": p0, "n_per_level": n_per_level})
    return _subset_once(limit_state, inputs, seed, (3,), n_per_level, p0, max_levels,
                        proposal_sd, conf_level)


def _subset_once(limit_state, inputs, seed, spawn_key, n_per_level, p0, max_levels,
                 proposal_sd, conf_level) -> RareEventEstimate:
    space = _space(inputs)
    d = space.dim
    n_seeds = int(round(p0 * n_per_level))
    if not (0 < p0 < 1) or n_seeds < 2 or abs(n_seeds - p0 * n_per_level) > 1e-9:
        raise ValueError(f"need 0 < p0 < 1 and p0·n_per_level a whole number >= 2, got "
                         f"p0={p0}, n_per_level={n_per_level}")
    steps = n_per_level // n_seeds
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=spawn_key))
    z = rng.standard_normal((n_per_level, d))
    g = _evaluate(limit_state, space, z)
    n_eval = n_per_level
    probs: list[float] = []
    covs2: list[float] = []
    thresholds: list[float] = []
    gammas: list[float] = []
    chains_g: np.ndarray | None = None  # chains × steps of the current level (level ≥ 1)
    for _level in range(max_levels):
        order = np.argsort(g, kind="stable")
        b = 0.5 * (g[order[n_seeds - 1]] + g[order[n_seeds]])
        final = b <= 0.0
        threshold = 0.0 if final else float(b)
        p_level = float(np.mean(g <= threshold))
        gam = 0.0 if chains_g is None else _gamma((chains_g <= threshold).astype(float),
                                                 p_level)
        probs.append(p_level)
        gammas.append(gam)
        covs2.append((1 - p_level) / (p_level * n_per_level) * (1 + gam))
        if final:
            break
        thresholds.append(threshold)
        # modified Metropolis: n_seeds chains of `steps` states each, seeds first
        cz = z[order[:n_seeds]].copy()
        cg = g[order[:n_seeds]].copy()
        chain_z = np.empty((n_seeds, steps, d))
        chain_g = np.empty((n_seeds, steps))
        chain_z[:, 0], chain_g[:, 0] = cz, cg
        for k in range(1, steps):
            cand = cz + proposal_sd * rng.standard_normal(cz.shape)
            ratio = np.exp(0.5 * (cz ** 2 - cand ** 2))
            keep = rng.random(cz.shape) < np.minimum(1.0, ratio)
            cand = np.where(keep, cand, cz)
            moved = np.any(keep, axis=1)
            gc = cg.copy()
            if moved.any():
                gc[moved] = _evaluate(limit_state, space, cand[moved])
                n_eval += int(moved.sum())
            accept = moved & (gc <= threshold)
            cz = np.where(accept[:, None], cand, cz)
            cg = np.where(accept, gc, cg)
            chain_z[:, k], chain_g[:, k] = cz, cg
        z = chain_z.reshape(-1, d)
        g = chain_g.reshape(-1)
        chains_g = chain_g
    else:
        raise ValueError(f"subset simulation did not reach g <= 0 in {max_levels} levels "
                         f"(last threshold {thresholds[-1]:.4g}); the event may be "
                         "impossible, or raise max_levels")
    p = float(np.prod(probs))
    cov = float(np.sqrt(np.sum(covs2)))
    zq = scipy.stats.norm.isf((1 - conf_level) / 2)
    return RareEventEstimate(p, cov, p * float(np.exp(-zq * cov)), p * float(np.exp(zq * cov)),
                             n_eval, "subset_simulation", tuple(thresholds),
                             {"p0": p0, "n_per_level": n_per_level, "level_probabilities":
                              probs, "gammas": [float(x) for x in gammas], "seed": int(seed)})


@dataclass(frozen=True)
class FormResult:
    """FORM: reliability index, probability and design point."""

    beta: float
    probability: float
    design_point_z: np.ndarray
    design_point: dict[str, float]
    importance: dict[str, float]
    auxiliary: dict[str, float]
    n_iterations: int
    status: str
    constraint_violation: float

    @property
    def converged(self) -> bool:
        """IPOPT converged and the design point lies on the limit state (to 1e-6)."""
        return self.status == "Solve_Succeeded" and self.constraint_violation <= 1e-6


def form(limit_state: Callable, inputs: InputSpace | list[UncertainInput], *,
         auxiliary: Mapping[str, tuple[float, float, float]] | None = None,
         ipopt_options: Mapping[str, Any] | None = None) -> FormResult:
    """First-order reliability: min ‖z‖ subject to g(T(z)) = 0, by IPOPT with CasADi.

    Parameters
    ----------
    limit_state : callable
        ``limit_state(x, aux) -> g`` or ``-> (g, [h_1, ...])`` on CasADi symbols: ``x``
        maps input names to symbols, ``aux`` auxiliary variable names to symbols; the
        ``h_i = 0`` are equality constraints tying the auxiliaries (e.g. the clamp
        equilibrium fixing the reference depth). Failure is ``g ≤ 0``. An auxiliary left
        free (e.g. the penetration at which the cutting force peaks) is optimised, which
        gives the design point of the union of the events over it.
    inputs : InputSpace or list of UncertainInput
        Continuous inputs with closed-form quantiles (norm, lognorm, uniform,
        weibull_min, joint normal, fixed).
    auxiliary : mapping of name to (lower, upper, initial), optional
        Bounded auxiliary variables.
    ipopt_options : mapping, optional
        Extra IPOPT options.

    Returns
    -------
    FormResult
        ``beta`` (negative if the median point fails), ``probability = Φ(-β)``, design
        point in z and x, importance factors ``α_i² = (z_i*/β)²`` per design column,
        IPOPT status and the constraint violation at the returned point (``converged``
        tells both). A kinked limit state (piecewise spike areas, wedge caps) can make
        IPOPT cycle near the design point: check ``converged``.
    """
    space = _space(inputs)
    d = space.dim
    aux = dict(auxiliary or {})
    z = ca.SX.sym("z", d)
    a = ca.SX.sym("a", len(aux))
    x = space.symbolic_from_standard_normal(z)
    a_map = {name: a[i] for i, name in enumerate(aux)}
    out = limit_state(x, a_map)
    g, eqs = (out[0], list(out[1])) if isinstance(out, tuple) else (out, [])
    lba = [v[0] for v in aux.values()]
    uba = [v[1] for v in aux.values()]
    a0 = [v[2] for v in aux.values()]
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-10, "ipopt.max_iter": 500} | dict(ipopt_options or {})
    # sign: does the median point (z = 0) fail for some admissible auxiliary?
    g0 = ca.substitute(g, z, ca.DM.zeros(d))
    eqs0 = [ca.substitute(h, z, ca.DM.zeros(d)) for h in eqs]
    if len(aux):
        sol0 = ca.nlpsol("form_sign", "ipopt", {"x": a, "f": g0, "g": ca.vertcat(*eqs0)}
                         if eqs0 else {"x": a, "f": g0}, opts)
        r0 = sol0(x0=a0, lbx=lba, ubx=uba, lbg=0, ubg=0)
        g_median = float(r0["f"])
    else:
        g_median = float(ca.Function("g0", [], [g0])()["o0"])
    w = ca.vertcat(z, a)
    nlp = {"x": w, "f": 0.5 * ca.dot(z, z), "g": ca.vertcat(g, *eqs)}
    solver = ca.nlpsol("form", "ipopt", nlp, opts)
    start = np.concatenate([np.full(d, 0.1), a0])
    res = solver(x0=start, lbx=[-np.inf] * d + lba, ubx=[np.inf] * d + uba, lbg=0, ubg=0)
    stats = solver.stats()
    w_opt = np.asarray(res["x"]).ravel()
    violation = float(np.max(np.abs(np.asarray(res["g"]).ravel())))
    z_star = w_opt[:d]
    norm = float(np.linalg.norm(z_star))
    beta = norm if g_median > 0 else -norm
    x_fun = ca.Function("x_of_z", [z], [ca.vertcat(*[ca.DM(v) if isinstance(v, float) else v
                                                     for v in x.values()])])
    x_star = np.asarray(x_fun(z_star)).ravel()
    importance = ({n: float((z_star[i] / norm) ** 2) for i, n in enumerate(space.dimension_names)}
                  if norm > 0 else {})
    return FormResult(beta, float(scipy.stats.norm.cdf(-beta)), z_star,
                      dict(zip(x, x_star.tolist(), strict=True)), importance,
                      dict(zip(aux, w_opt[d:].tolist(), strict=True)),
                      int(stats.get("iter_count", -1)), str(stats.get("return_status")),
                      violation)
