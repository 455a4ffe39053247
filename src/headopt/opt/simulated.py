"""The simulated design step: a head improved on KPIs the simulator measures.

After the closed-form optimum (:func:`headopt.opt.solve`), the head is improved on
*simulated* KPIs of an as-harvested tree population: the probability that a stem
stalls the feed, the energy per metre and the delimbing time. Every candidate runs on
the **same** N scenario trees (common random numbers: one population,
``generate_population(species, N, seed, harvest=True)``), so two candidates differ only
by their design and the comparison is a paired one.

Optimiser: CMA-ES (the maintained ``cma`` package, 4.x). Why CMA-ES and not pymoo's
genetic algorithms: the step has one scalar objective over ~11 continuous, bounded
variables, each evaluation costs N simulations, and only the ranking of a generation
matters. CMA-ES is rank-based (so a weighted sum of KPIs of different units is safe up
to the weights), invariant to monotone rescalings, works in small populations
(4 + 3 ln n ≈ 11 here) and its ``bounds`` option handles the box. pymoo's strength is
multi-objective fronts, which this step does not need (the closed-form layer already
draws the Pareto front).

Constraints: the design problem's (closed-form) constraints are checked before a
candidate is simulated. A member that violates them is redrawn from the search
distribution (up to ``resample`` times, as ``cma``'s ``ask_and_eval`` resamples
infeasible solutions; the closed-form optimum sits on several active constraints, so
without it most members of a generation would be infeasible); one still infeasible is
not simulated and ranks below every feasible one by its scaled violation. The
simulated chance constraint P(stall) <= ``stall_limit`` is a penalty on the simulated
candidates (above the limit a candidate ranks below every candidate that meets it).

Budget: the first CMA-ES run and ``restarts`` more, each of at most ``generations``
generations, in the IPOP manner (each restart doubles the population and starts from
the best candidate so far). Acceptance: the best candidate is simulated again with the
start design on fresh stems (a population of another seed, recorded), and it replaces the
start only if the paired comparison there shows it better (:func:`retest_comparison`: the
per-stem objective difference's paired interval below zero, and the objective lower);
otherwise the start design is kept and the result says why. Fidelity: the search runs
where it is affordable (the reduced model), and the re-test may run in the verification's
(``retest_fidelity="planar"``): the reduced model ranks head designs as the planar
model does (Spearman 0.99 on the first-attack share, 0.97 on the cannot-process share
over 16 designs on 48 stems, ``bench/rank_agreement.py``, docs/optimisation.md), and the
re-test in the planar model checks the winner's own numbers before it is accepted.

Variables are mapped to [0, 1] by their bounds; integers stay at the start design's
values. Evaluation of a generation goes through :func:`headopt.uq.evaluate` (joblib,
a few of a candidate's N trees per task), so the numbers do not depend on the worker
count; CMA-ES's own draws come from ``seed``. With a results store every (candidate,
tree) run is stored as it finishes: a rerun replays the same generations (same seed,
same stored values) and simulates only what was not stored.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import cma
import numpy as np

from headopt.opt.models import get_model
from headopt.opt.problem import DesignProblem
from headopt.opt.result import constraint_reports
from headopt.opt.simrun import SIM_KPIS, TreeSet, simulate_designs
from headopt.progress import as_reporter
from headopt.uq.intervals import mcnemar_exact, paired_t_interval

__all__ = ["SimulatedDesignResult", "simulated_design", "retest_comparison",
           "design_violation", "OBJECTIVE_KPIS"]

#: KPIs a simulated objective may weight (means over the scenario trees).
OBJECTIVE_KPIS = ("stall_probability", "energy_per_metre_kJ_m", "delimbing_time_s",
                  "delimbing_time_per_metre_s_m", "branches_uncut")


def design_violation(problem: DesignProblem, design: Mapping[str, float]) -> float:
    """Sum of the scaled violations of the design problem's constraints (0: feasible)."""
    try:
        outputs = get_model(problem.model).numeric_outputs(design, problem.parameters)
    except (ValueError, ArithmeticError):
        return float("inf")
    total = 0.0
    for r in constraint_reports(problem, outputs):
        if not np.isfinite(r.value):
            return float("inf")
        if not r.satisfied:
            total += -r.margin
    return total


@dataclass
class SimulatedDesignResult:
    """Outcome of :func:`simulated_design`.

    Attributes
    ----------
    design : dict
        The accepted design [SI]: the best feasible candidate found, or the start design
        if none beat it or (with a re-test) it was not better on the fresh stems.
    start : dict
        The start design (the closed-form optimum) [SI].
    kpis, start_kpis : dict
        Mean simulated KPIs of the best and the start design on the scenario trees.
    objective, start_objective : float
        Scalarised objective (lower is better).
    history : list of dict
        Per generation: best objective, feasible count, sigma, evaluations.
    seed : int
        CMA-ES seed.
    trees : dict
        The scenario trees' description.
    evaluations : int
        Candidates simulated (each on every tree).
    skipped_infeasible : int
        Candidates rejected by the design constraints without simulating.
    wall_time_s : float
    stop : dict
        CMA-ES termination reasons.
    settings : dict
    reused : int
        (candidate, tree) runs read from the results store instead of simulated.
    candidate, candidate_kpis : dict
        The best candidate of the search [SI] and its mean KPIs on the scenario trees.
    retest : dict or None
        The candidate against the start on fresh stems (:func:`retest_comparison`, with
        the fresh trees' description), None without a re-test.
    """

    design: dict[str, float]
    start: dict[str, float]
    kpis: dict[str, float]
    start_kpis: dict[str, float]
    objective: float
    start_objective: float
    history: list[dict[str, float]]
    seed: int
    trees: dict[str, Any]
    evaluations: int
    skipped_infeasible: int
    wall_time_s: float
    stop: dict[str, Any] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    reused: int = 0
    candidate: dict[str, float] = field(default_factory=dict)
    candidate_kpis: dict[str, float] = field(default_factory=dict)
    retest: dict[str, Any] | None = None

    @property
    def accepted(self) -> bool:
        """The search's candidate replaced the start design."""
        return self.design != self.start

    def summary(self) -> dict[str, Any]:
        """JSON-able summary for a report."""
        return {"design": self.design, "start": self.start, "kpis": self.kpis,
                "start_kpis": self.start_kpis, "objective": self.objective,
                "start_objective": self.start_objective, "seed": self.seed,
                "trees": self.trees, "evaluations": self.evaluations,
                "skipped_infeasible": self.skipped_infeasible,
                "wall_time_s": self.wall_time_s, "stop": self.stop,
                "settings": self.settings, "reused_from_store": self.reused,
                "candidate": self.candidate, "candidate_kpis": self.candidate_kpis,
                "retest": self.retest, "accepted": self.accepted,
                "optimiser": f"cma {cma.__version__} (CMA-ES)"}


def _means(k: np.ndarray) -> dict[str, float]:
    return {name: float(np.nanmean(k[:, j])) for j, name in enumerate(SIM_KPIS)}


def simulated_design(problem: DesignProblem, start: Mapping[str, float], trees: TreeSet, *,
                     weights: Mapping[str, float] | None = None, stall_limit: float = 0.05,
                     generations: int = 20, popsize: int | None = None, sigma0: float = 0.15,
                     seed: int = 20261213, workers: int = 1, fidelity: str = "reduced",
                     feed_speed: float = 4.0, base: str = "kesla25rh_like",
                     variables: Sequence[str] | None = None, resample: int = 30,
                     progress=None, store: str | os.PathLike | None = None,
                     stall_outcome: str = "cannot_process", restarts: int = 0,
                     retest: TreeSet | None = None, retest_fidelity: str | None = None,
                     retest_dt: float | None = None, dt: float | None = None,
                     conf_level: float = 0.95) -> SimulatedDesignResult:
    """Improve ``start`` on simulated KPIs with CMA-ES over common scenario trees.

    Objective (lower is better): ``sum_k w_k · mean_k(x) / mean_k(start)`` over the
    weighted KPIs (a KPI whose start mean is 0, e.g. P(stall) of a head that never
    stalls, is taken absolutely), plus a penalty ``10 + excess`` when the simulated
    P(stall) exceeds ``stall_limit``. Candidates violating the design problem's
    constraints are not simulated and score ``1000 + violation``.

    Budget: ``1 + restarts`` CMA-ES runs of at most ``generations`` generations each, in
    the IPOP manner (Auger & Hansen 2005): restart ``r`` doubles the population, starts
    from the best candidate so far with the initial step ``sigma0`` and its own seed
    ``seed + r``. Acceptance: with ``retest`` (fresh stems: a population of another
    seed), the best candidate and the start run on those stems (the same for both), and
    the candidate is accepted only if it is better there (:func:`retest_comparison`);
    otherwise the start design is returned, and the result says so.

    Parameters
    ----------
    problem : DesignProblem
        The head design problem (its constraints are the step's constraints).
    start : dict
        Start design [SI] (the closed-form optimum); integers stay at its values.
    trees : TreeSet
        The N scenario trees.
    weights : dict, optional
        KPI -> weight (default energy per metre 1, delimbing time 1, P(stall) 1).
    stall_limit : float
        Chance constraint on the simulated P(stall) [-].
    generations : int
        CMA-ES iterations per run.
    popsize : int, optional
        CMA-ES population of the first run (default 4 + 3 ln n).
    sigma0 : float
        Initial step in the unit box [-].
    seed : int
        CMA-ES seed of the first run (recorded; run r uses ``seed + r``).
    workers : int
        Worker processes of a generation's evaluation.
    fidelity, feed_speed, base
        As :func:`simulate_designs`.
    variables : sequence of str, optional
        Continuous variables searched (default all continuous ones).
    resample : int
        Draws from the search distribution tried per member that violates the design
        constraints (the least violating is kept), as ``cma``'s ``ask_and_eval`` does.
    progress : headopt.progress.Reporter or callable, optional
        Shown the generations (a reporter: as a counted step, with elapsed time and ETA;
        a callable: one line after each generation).
    store : path, optional
        Results store of the runs (see :func:`simulate_designs`).
    stall_outcome : {"cannot_process", "first_attack"}
        What P(stall) counts (see :func:`simulate_designs`).
    restarts : int
        CMA-ES restarts after the first run (IPOP) [-].
    retest : TreeSet, optional
        Fresh stems the winner must be better on before it is accepted.
    retest_fidelity, retest_dt : optional
        Simulator model and time step [s] of the re-test (default the search's): the
        planar model at 0.25 ms decides in the verification's fidelity where the reduced
        model's ranking of designs differs from the planar one's (docs/optimisation.md).
    dt : float, optional
        Time step of the search's runs [s] (None: the simulator's default).
    conf_level : float
        Confidence of the re-test's paired interval [-].

    Returns
    -------
    SimulatedDesignResult
    """
    t0 = time.perf_counter()
    weights = dict(weights or {"energy_per_metre_kJ_m": 1.0,
                               "delimbing_time_per_metre_s_m": 1.0,
                               "stall_probability": 1.0})
    for k in weights:
        if k not in OBJECTIVE_KPIS:
            raise ValueError(f"simulated objective KPI {k!r} is not one of {OBJECTIVE_KPIS}")
    if int(restarts) < 0:
        raise ValueError(f"restarts must be >= 0, got {restarts!r}")
    start = {k: float(v) for k, v in start.items()}
    free = list(variables) if variables else [v.name for v in problem.continuous]
    lo = np.array([problem.variables[k].lower for k in free])
    hi = np.array([problem.variables[k].upper for k in free])
    sim = {"fidelity": fidelity, "feed_speed": feed_speed, "base": base, "store": store,
           "stall_outcome": stall_outcome, "dt": dt}
    counts: dict[str, int] = {}
    start_k, _ = simulate_designs(problem, [start], trees, workers=1, counts=counts, **sim)
    start_means = _means(start_k[0])
    search = _Search(problem, trees, free, lo, hi, start, weights, start_means, stall_limit,
                     resample, workers, sim, counts)
    u0 = np.clip((np.array([start[k] for k in free]) - lo) / (hi - lo), 0.0, 1.0)
    stops: dict[str, Any] = {}
    pops = []
    with as_reporter(progress).task("CMA-ES generations",
                                    generations * (1 + int(restarts))) as step:
        for r in range(1 + int(restarts)):
            x0 = u0 if r == 0 or search.best_u is None else search.best_u
            opts = {"bounds": [0.0, 1.0], "seed": (int(seed) + r) % (2**31 - 1) + 1,
                    "maxiter": generations, "verbose": -9, "tolfun": 1e-4, "tolx": 1e-4}
            if popsize or r:
                opts["popsize"] = int(popsize or 4 + int(3 * np.log(len(free)))) * 2**r
            es = cma.CMAEvolutionStrategy(np.asarray(x0).tolist(), sigma0, opts)
            pops.append(es.popsize)
            search.run(es, r, step)
            stops[f"run {r}"] = {k: str(v) for k, v in es.stop().items()}
    best_f, candidate, cand_means = search.best
    settings = {"weights": weights, "stall_limit": stall_limit, "stall_outcome": stall_outcome,
                "generations": generations, "restarts": int(restarts), "popsize": pops[0],
                "popsizes": pops, "sigma0": sigma0, "variables": free, "fidelity": fidelity,
                "feed_speed": feed_speed, "workers": workers, "resampled": search.resampled,
                "dt_s": dt}
    design, check = candidate, None
    if retest is not None:
        fresh = dict(sim, fidelity=retest_fidelity or fidelity,
                     dt=retest_dt if retest_fidelity else dt)
        same = candidate == start
        # the start against itself (the search found nothing better): its runs once
        k, _ = simulate_designs(problem, [start] if same else [start, candidate], retest,
                                workers=workers, counts=counts, **fresh)
        check = retest_comparison(k[-1], k[0], weights, stall_limit, conf_level, same=same)
        check.update(trees=retest.describe(), fidelity=fresh["fidelity"], dt_s=fresh["dt"])
        design = candidate if check["accepted"] else dict(start)
    return SimulatedDesignResult(
        design, start, cand_means if design is candidate else start_means, start_means,
        float(best_f if design is candidate else search.score(start_means)),
        float(search.score(start_means)), search.history, int(seed) % (2**31 - 1) + 1,
        trees.describe(), search.evaluations, search.skipped, time.perf_counter() - t0,
        stops, settings, counts.get("reused", 0), candidate=candidate,
        candidate_kpis=cand_means, retest=check)


def _score(means: Mapping[str, float], ref: Mapping[str, float], weights: Mapping[str, float],
           stall_limit: float) -> float:
    """The step's objective of KPI means against the start's means ``ref`` (lower: better)."""
    f = 0.0
    for k, w in weights.items():
        f += w * (means[k] / ref[k] if ref[k] > 0 else means[k])
    excess = means["stall_probability"] - stall_limit
    if not np.isfinite(f):
        return 1e6
    return f + (10.0 + excess if excess > 1e-12 else 0.0)


def retest_comparison(candidate: np.ndarray, start: np.ndarray, weights: Mapping[str, float],
                      stall_limit: float, conf_level: float = 0.95, *,
                      same: bool = False) -> dict[str, Any]:
    """Whether a candidate beats the start on fresh stems (paired: the same stems).

    Parameters
    ----------
    candidate, start : ndarray, shape (n_trees, len(SIM_KPIS))
        Per-stem KPIs of both designs on the same fresh stems.
    weights, stall_limit
        The step's objective (:func:`simulated_design`).
    conf_level : float
        Confidence of the paired interval [-].
    same : bool
        The candidate is the start (nothing to accept).

    Returns
    -------
    dict
        Both designs' means and objectives on the fresh stems (the objective normalised
        by the start's fresh means), the per-stem objective difference (candidate − start,
        the weighted KPIs each over the start's fresh mean) with its paired Student-t
        interval, the exact McNemar p-value of the stall outcome, ``accepted`` (the
        interval's upper end below 0 and the fresh objective, stall-limit penalty
        included, lower) and ``reason``.
    """
    a, b = _means(candidate), _means(start)
    fa, fb = _score(a, b, weights, stall_limit), _score(b, b, weights, stall_limit)
    cols = {name: j for j, name in enumerate(SIM_KPIS)}
    diff = np.zeros(candidate.shape[0])
    for k, w in weights.items():
        ref = b[k] if b[k] > 0 else 1.0
        diff += w * (candidate[:, cols[k]] - start[:, cols[k]]) / ref
    m, lo, hi = paired_t_interval(diff, conf_level)
    s_c = candidate[:, cols["stall_probability"]]
    s_s = start[:, cols["stall_probability"]]
    p = mcnemar_exact(int(np.sum((s_s == 1) & (s_c == 0))), int(np.sum((s_c == 1) & (s_s == 0))))
    better = bool(np.isfinite(hi) and hi < 0 and fa < fb) and not same
    reason = ("the search found nothing better than the start" if same else
              f"on {candidate.shape[0]} fresh stems the objective moves {m:+.4g} per stem "
              f"({conf_level:.0%} paired interval [{lo:.4g}, {hi:.4g}]; objective "
              f"{fa:.4g} against the start's {fb:.4g}): "
              + ("better, accepted" if better else "not shown better, the start is kept"))
    return {"candidate_kpis": a, "start_kpis": b, "candidate_objective": fa,
            "start_objective": fb, "difference_mean": m, "ci_low": lo, "ci_high": hi,
            "conf_level": conf_level, "stall_mcnemar_p": p, "accepted": better,
            "reason": reason}


class _Search:
    """The CMA-ES runs' shared state: the best candidate, the counts, the history."""

    def __init__(self, problem, trees, free, lo, hi, start, weights, start_means,
                 stall_limit, resample, workers, sim, counts) -> None:
        self.problem, self.sim_trees = problem, trees
        self.free, self.lo, self.hi = free, lo, hi
        self.start, self.weights, self.ref = start, weights, start_means
        self.stall_limit, self.resample, self.workers = stall_limit, resample, workers
        self.sim, self.counts = sim, counts
        self.best = (self.score(start_means), dict(start), start_means)
        self.best_u = None
        self.history: list[dict[str, float]] = []
        self.evaluations = self.skipped = self.resampled = 0

    def score(self, means: Mapping[str, float]) -> float:
        """The objective of KPI means (:func:`_score` against the start's)."""
        return _score(means, self.ref, self.weights, self.stall_limit)

    def design_of(self, u) -> dict[str, float]:
        """The design at a point of the unit box."""
        d = dict(self.start)
        x = self.lo + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * (self.hi - self.lo)
        d.update({k: float(v) for k, v in zip(self.free, x, strict=True)})
        return d

    def _members(self, es):
        """A generation, infeasible members resampled (``cma``'s ``ask_and_eval`` rule)."""
        us = es.ask()
        viol = [design_violation(self.problem, self.design_of(u)) for u in us]
        for i in range(len(us)):
            for _ in range(self.resample):
                if viol[i] <= 0:
                    break
                self.resampled += 1
                u = es.ask(1)[0]
                v = design_violation(self.problem, self.design_of(u))
                if v < viol[i]:
                    us[i], viol[i] = u, v
        return us, viol

    def run(self, es, run: int, step) -> None:
        """One CMA-ES run to its stop, generation by generation."""
        while not es.stop():
            us, viol = self._members(es)
            cands = [self.design_of(u) for u in us]
            feasible = [i for i, v in enumerate(viol) if v <= 0]
            f = [1e3 + (v if np.isfinite(v) else 1e3) for v in viol]
            self.skipped += len(cands) - len(feasible)
            if feasible:
                k, _ = simulate_designs(self.problem, [cands[i] for i in feasible],
                                        self.sim_trees, workers=self.workers,
                                        counts=self.counts, **self.sim)
                self.evaluations += len(feasible)
                for row, i in enumerate(feasible):
                    means = _means(k[row])
                    f[i] = self.score(means)
                    if f[i] < self.best[0]:
                        self.best = (f[i], cands[i], means)
                        self.best_u = np.asarray(us[i], dtype=float)
            es.tell(us, f)
            self.history.append({"generation": len(self.history) + 1, "run": run,
                                 "best_objective": float(min(f)),
                                 "best_so_far": float(self.best[0]),
                                 "feasible": len(feasible), "candidates": len(cands),
                                 "sigma": float(es.sigma), "evaluations": self.evaluations})
            step.advance(note=f"simulated design: run {run}, generation {len(self.history)}, "
                         f"best {self.best[0]:.4g} (start {self.score(self.ref):.4g})")
