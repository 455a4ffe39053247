"""What the explorer computes: the laws' views of a design and its runs on a population.

Every number comes from the library: c_adh from the feeding law
(:func:`headopt.laws.feeding.adhesion_coefficient_batch`, as the c_adh map tabulates it),
the nominal clamp from the head's linkage (:func:`headopt.head.linkage.static_clamp`, as
the simulator sets up its scene), F(p) from :func:`headopt.laws.delimbing.cutting_force`,
the feed capacity and the branches' peak forces from :mod:`headopt.head.performance`, the
runs from :func:`headopt.sim.simulate` (reduced model), the shares and intervals from
:func:`headopt.report.outcomes.stall_outcomes`, and the planar check's paired comparison from
:func:`headopt.opt.verify.paired_comparison`. Nothing here re-derives a law.

Shares of a population (per stem, on the reduced model, each stem fed with its head's
re-attack policy, :meth:`headopt.sim.result.StallPolicy.of_head`, as a study feeds it):
the simulator's outcome KPIs ``first_attack_stall`` (the first attack
stalled) and ``cannot_process`` (the head did not feed the stem to its end)
(:data:`headopt.sim.names.OUTCOME_KPI_NAMES`), their shares and 95 % Wilson intervals by
:func:`headopt.report.outcomes.stall_outcomes`, the records a simulation study reports.

Trees are grown once per (species, count, seed) and kept in memory (:func:`population`).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from headopt.head.linkage import static_clamp
from headopt.head.model import HarvesterHead
from headopt.head.performance import (
    branch_peak_force,
    effective_roller_radius,
    feed_capacity,
)
from headopt.laws.delimbing import CuttingCoefficients, branch_section_axes, cutting_force
from headopt.laws.feeding import adhesion_coefficient_batch
from headopt.params import load_parameter_set
from headopt.report.outcomes import stall_outcomes
from headopt.sim.names import OUTCOME_KPI

__all__ = ["MATERIAL", "TRUNK_DIAMETERS", "Population", "population", "LawsView", "laws_view",
           "motor_torque_limit", "branch_peaks", "PopulationRun", "run_population",
           "PlanarCheck", "planar_check", "design_branch", "PLANAR_DT", "summary_rows",
           "non_dominated"]

#: the wood and cutting parameters of every view (the paper's mean stresses, Table 2 k's)
MATERIAL = "paper_reference"
#: trunk diameters of the c_adh view (the paper's Fig. 11 range) [m]
TRUNK_DIAMETERS = np.linspace(0.10, 0.60, 51)
#: the planar model's step on bucked stems (its stall outcome converges there; see
#: docs/simulator.md, "Bucking") [s]
PLANAR_DT = 0.25e-3
#: penetrations of the F(p) view, as fractions of Φ//
_P_FRACTIONS = np.linspace(0.0, 1.0, 121)


@functools.lru_cache(maxsize=4)
def _material() -> dict[str, float]:
    return dict(load_parameter_set(MATERIAL))


@functools.lru_cache(maxsize=4)
def _coefficients() -> CuttingCoefficients:
    return CuttingCoefficients.from_params(_material())


@dataclass(frozen=True, eq=False)
class Population:
    """As-harvested stems of a species preset, grown once (:func:`population`).

    ``trunks`` are the simulator's trunk profiles of ``trees`` (same order);
    ``branch_diameter`` and ``branch_angle`` hold every branch of every stem [m, rad],
    ``branch_stem`` the stem each belongs to.
    """

    species: str
    count: int
    seed: int
    trees: tuple
    trunks: tuple
    branch_diameter: np.ndarray
    branch_angle: np.ndarray
    branch_stem: np.ndarray
    grow_time_s: float


@functools.lru_cache(maxsize=8)
def population(species: str, count: int, seed: int) -> Population:
    """The ``count`` as-harvested stems of ``species`` from root seed ``seed`` (cached).

    The trees of a simulation study with ``trees: {species, count, seed, levels: 2,
    harvest: true}``: :func:`headopt.trees.generate_population` with the preset's
    harvest rule.
    """
    from headopt.sim.api import as_trunk
    from headopt.trees import generate_population

    t0 = time.perf_counter()
    trees = tuple(generate_population(species, int(count), int(seed), levels=2, harvest=True))
    trunks = tuple(as_trunk(t) for t in trees)
    d = [b.diameter for tr in trunks for b in tr.branches]
    a = [b.insertion_angle for tr in trunks for b in tr.branches]
    stem = [i for i, tr in enumerate(trunks) for _ in tr.branches]
    return Population(species, int(count), int(seed), trees, trunks,
                      np.asarray(d, dtype=float), np.asarray(a, dtype=float),
                      np.asarray(stem, dtype=int), time.perf_counter() - t0)


def design_branch(species: str, quantile: float = 0.99) -> tuple[float, float]:
    """The design branch of a species: its diameter quantile at the most oblique angle.

    As the head design problem takes it (:meth:`headopt.opt.head_model.HeadDesignModel.
    population_parameters` on :func:`headopt.trees.branch_population`) [m, rad].
    """
    from headopt.opt.head_model import HeadDesignModel
    from headopt.trees import branch_population

    p = HeadDesignModel.population_parameters(branch_population(species), quantile)
    return p["design_branch_diameter"], p["design_branch_angle"]


def motor_torque_limit(head: HarvesterHead, drive: str) -> float:
    """The torque a roller motor can give under ``drive`` [N·m] (inf: ideal control)."""
    if drive == "ideal":
        return math.inf
    if drive == "hydraulic" and head.drive.hydraulic is not None:
        return float(head.drive.hydraulic.max_torque)
    return float(head.drive.max_torque_per_roller)


@dataclass(frozen=True)
class LawsView:
    """The laws' answer for one head (SI): grip, feed capacity and the design branch's cut.

    ``clamp_force`` is the nominal roller clamp at the reference pose (the simulator's
    ``nominal_roller_clamp``); ``c_adh`` the curve over :data:`TRUNK_DIAMETERS` at that
    clamp; the ``*_ref`` values at the head's reference trunk diameter; ``capacity`` the
    feed force of all rollers ``n × min(F_e,max, T/r_drive)``; ``penetration`` and
    ``force`` the design branch's F(p), ``peak_force`` its maximum.
    """

    clamp_force: float
    diameters: np.ndarray
    c_adh: np.ndarray
    body_contact: np.ndarray
    reference_diameter: float
    c_adh_ref: float
    depth_ref: float
    max_feed_force: float
    drive_radius: float
    torque_limit: float
    rollers: int
    capacity: float
    grip_capacity: float
    penetration: np.ndarray
    force: np.ndarray
    peak_force: float
    wall_time_s: float = 0.0


def laws_view(head: HarvesterHead, *, drive: str, branch_diameter: float,
              branch_angle: float) -> LawsView:
    """The laws' view of ``head`` (c_adh curve, feed capacity, the design branch's F(p)).

    Parameters
    ----------
    head : HarvesterHead
    drive : str
        Drive of the runs (sets the motor torque limit, :func:`motor_torque_limit`).
    branch_diameter, branch_angle : float
        The design branch [m, rad].
    """
    t0 = time.perf_counter()
    m = _material()
    s_perp, s_par = m["stress_perpendicular"], m["stress_parallel"]
    roller = head.roller_geometry()
    rarm = head.rollers[0]
    clamp = float(static_clamp(rarm, 0.0, roller.tip_radius))
    d_ref = float(head.reference_trunk_diameter)
    diameters = np.append(TRUNK_DIAMETERS, d_ref)
    batch = adhesion_coefficient_batch(clamp, diameters, roller, s_perp, s_par,
                                       on_overload="saturate")
    c = np.asarray(batch.adhesion_coefficient, dtype=float)
    h0 = float(batch.reference_depth[-1])
    fe = float(batch.max_feed_force[-1])
    radius = float(effective_roller_radius(h0, roller))
    torque = motor_torque_limit(head, drive)
    n = len(head.rollers)
    per_roller = float(feed_capacity(fe, torque, radius))
    knife = head.knife_geometry(head.knives[0].component)
    a_par, a_perp = branch_section_axes(branch_diameter, branch_angle)
    p = _P_FRACTIONS * float(a_par)
    force = np.asarray(cutting_force(p, a_par, a_perp, knife, _coefficients()), dtype=float)
    peak = float(branch_peak_force(branch_diameter, branch_angle, knife, _coefficients()))
    return LawsView(clamp, TRUNK_DIAMETERS, c[:-1],
                    np.asarray(batch.body_contact, dtype=bool)[:-1], d_ref, float(c[-1]),
                    h0, fe, radius, torque, n, n * per_roller, n * fe, p, force, peak,
                    time.perf_counter() - t0)


def branch_peaks(pop: Population, head: HarvesterHead) -> np.ndarray:
    """Peak cutting force of every branch of the population with ``head``'s knife [N]."""
    knife = head.knife_geometry(head.knives[0].component)
    return _branch_peaks(pop, knife)


@functools.lru_cache(maxsize=32)
def _branch_peaks(pop: Population, knife) -> np.ndarray:
    if not pop.branch_diameter.size:
        return np.zeros(0)
    return np.asarray(branch_peak_force(pop.branch_diameter, pop.branch_angle, knife,
                                        _coefficients()), dtype=float)


@dataclass
class PopulationRun:
    """A head's reduced-model runs on a population: per-stem KPIs and the stall outcomes.

    ``kpis`` holds the KPIs of the runs that succeeded (one row per stem, the stem's
    index in ``stem``); ``outcomes`` their :func:`headopt.report.outcomes.stall_outcomes`
    record (95 % Wilson); ``results`` the runs (same order as the stems fed); ``failed``
    the stems whose run failed numerically (left out of the shares).
    """

    kpis: pd.DataFrame = field(repr=False)
    outcomes: dict[str, Any]
    results: list[Any] = field(repr=False)
    failed: list[int]
    wall_time_s: float

    @property
    def n(self) -> int:
        """Stems whose run succeeded."""
        return int(self.outcomes["n"])

    def share(self, outcome: str) -> float:
        """Share of stems with a stall outcome (``first_attack``, ``cannot_process``)."""
        return float(self.outcomes[outcome]["probability"])

    def interval(self, outcome: str) -> tuple[float, float]:
        """95 % Wilson interval of :meth:`share`."""
        rec = self.outcomes[outcome]
        return float(rec["lower"]), float(rec["upper"])

    def per_stem(self, outcome: str) -> np.ndarray:
        """The 0/1 KPI of a stall outcome per successful stem (:data:`OUTCOME_KPI`)."""
        return self.kpis[OUTCOME_KPI[outcome]].to_numpy(dtype=float)

    first_attack_share = property(lambda self: self.share("first_attack"),
                                  doc="Share of stems whose first attack stalled [-].")
    cannot_process_share = property(lambda self: self.share("cannot_process"),
                                    doc="Share of stems the head could not process [-].")
    first_attack_interval = property(lambda self: self.interval("first_attack"))
    cannot_process_interval = property(lambda self: self.interval("cannot_process"))

    @property
    def energy_per_metre(self) -> float:
        """Mean energy per metre fed over the successful stems [kJ/m]."""
        e = self.kpis["energy_per_metre_kJ_m"] if len(self.kpis) else pd.Series([], float)
        return float(e.mean()) if len(e) else math.nan


def run_population(head: HarvesterHead, pop: Population, *, feed_speed: float, drive: str,
                   fidelity: str = "reduced", dt: float = 1e-3,
                   stems: Sequence[int] | None = None,
                   progress: Callable[[int, int], None] | None = None,
                   workers: int = 1) -> PopulationRun:
    """Feed every stem of ``pop`` (or the ``stems`` given) through ``head``.

    Each stem with the head's re-attack policy (the simulator's default).

    Parameters
    ----------
    head : HarvesterHead
    pop : Population
    feed_speed : float
        [m/s]
    drive : str
        A simulator drive.
    fidelity : {"reduced", "planar"}
    dt : float
        Time step [s].
    stems : sequence of int, optional
        Indices of the stems to feed (default all).
    progress : callable, optional
        ``progress(done, total)`` after each stem.
    workers : int
        Processes feeding the reduced model's stems (:func:`headopt.sim.simulate_many`;
        the numbers do not depend on it).
    """
    from headopt.sim import simulate, simulate_many

    t0 = time.perf_counter()
    index = list(range(len(pop.trunks))) if stems is None else list(stems)
    results, rows, failed = [], [], []
    # the reduced model feeds a chunk of stems at once (each one's result its own run's)
    chunk = _BATCH_STEMS * max(int(workers), 1) if fidelity == "reduced" else 1
    for start in range(0, len(index), chunk):
        part = index[start:start + chunk]
        trunks = [pop.trunks[i] for i in part]
        if fidelity == "reduced":
            done = simulate_many(head, trunks, feed_speed=feed_speed, drive=drive, dt=dt,
                                 params=MATERIAL, workers=workers)
        else:
            done = [simulate(head, t, feed_speed=feed_speed, fidelity=fidelity, drive=drive,
                             dt=dt, params=MATERIAL) for t in trunks]
        for i, res in zip(part, done, strict=True):
            results.append(res)
            if res.ok:
                rows.append({"stem": i, **res.kpis})
            else:
                failed.append(i)
        if progress is not None:
            progress(start + len(part), len(index))
    kpis = pd.DataFrame(rows)
    return PopulationRun(kpis, stall_outcomes(kpis), results, failed,
                         time.perf_counter() - t0)


#: Stems the reduced model feeds at once in :func:`run_population`, per worker (the
#: progress is reported after each such chunk).
_BATCH_STEMS = 16


@dataclass
class PlanarCheck:
    """The planar model's paired comparison of a design against its reference.

    ``table``: rows of :func:`headopt.opt.verify.paired_comparison` (design as
    ``optimised``); ``confirmed`` and ``reason`` its verdict: the design's stall share
    shown <= 0.05 (one-sided Clopper-Pearson bound) and none of ``targets`` worse.
    """

    table: list[dict[str, Any]]
    confirmed: bool
    reason: str
    stems: int
    targets: tuple[str, ...]
    wall_time_s: float


#: per-stem KPIs of the planar check and how each reads a run
_CHECK_KPIS: dict[str, Callable[[Any], float]] = {
    "stall_probability": lambda r: float(r.kpis[OUTCOME_KPI["cannot_process"]]),
    "energy_per_metre_kJ_m": lambda r: float(r.kpis["energy_per_metre_kJ_m"]),
    "delimbing_time_s": lambda r: float(r.kpis["delimbing_time_s"]),
    "peak_roller_torque_Nm": lambda r: float(r.kpis["peak_roller_torque_Nm"]),
}


def planar_check(design: HarvesterHead, reference: HarvesterHead, pop: Population, *,
                 stems: int, feed_speed: float, drive: str,
                 targets: Sequence[str] = ("stall_probability", "energy_per_metre_kJ_m"),
                 dt: float = PLANAR_DT,
                 progress: Callable[[int, int], None] | None = None) -> PlanarCheck:
    """Run both heads on the first ``stems`` stems with the planar model and pair them.

    Each stem is fed with its head's re-attack policy and ``stall_probability`` counts
    the stems the head cannot process (the verification's default,
    :func:`headopt.opt.verify.verify`); the KPIs of
    :data:`_CHECK_KPIS` are paired stem by stem (common random numbers) by
    :func:`headopt.opt.verify.paired_comparison`.
    """
    from headopt.opt.verify import paired_comparison

    t0 = time.perf_counter()
    k = min(int(stems), len(pop.trunks))
    runs = {}
    for j, (name, head) in enumerate((("design", design), ("reference", reference))):
        def step(done, total, j=j):
            if progress is not None:
                progress(j * total + done, 2 * total)
        runs[name] = run_population(head, pop, feed_speed=feed_speed, drive=drive,
                                    fidelity="planar", dt=dt,
                                    stems=range(k), progress=step).results
    per = {name: {kpi: [f(r) if r.ok else math.nan for r in res]
                  for kpi, f in _CHECK_KPIS.items()} for name, res in runs.items()}
    limit = motor_torque_limit(reference, drive)
    # fed to the first stall: a stem "stalls" when its first attack fails
    table, confirmed, reason = paired_comparison(
        per["design"], per["reference"], targets=list(targets), outcome="first_attack",
        limits={"peak_roller_torque_Nm": limit} if math.isfinite(limit) else None)
    return PlanarCheck(table, confirmed, reason, k, tuple(targets), time.perf_counter() - t0)


def summary_rows(design: LawsView, reference: LawsView,
                 runs: Mapping[str, PopulationRun | None]) -> list[dict[str, Any]]:
    """The design beside the reference: one row per quantity (display units)."""
    rows = [("c_adh at the reference trunk [-]", design.c_adh_ref, reference.c_adh_ref, 3),
            ("nominal roller clamp [kN]", design.clamp_force / 1e3,
             reference.clamp_force / 1e3, 1),
            ("spike depth h0 [mm]", design.depth_ref * 1e3, reference.depth_ref * 1e3, 2),
            ("feed capacity, grip [kN]", design.grip_capacity / 1e3,
             reference.grip_capacity / 1e3, 1),
            ("feed capacity, grip and motor [kN]", design.capacity / 1e3,
             reference.capacity / 1e3, 1),
            ("design branch peak force [kN]", design.peak_force / 1e3,
             reference.peak_force / 1e3, 1)]
    d, r = runs.get("design"), runs.get("reference")
    if d is not None and r is not None:
        rows += [("first-attack share [-]", d.first_attack_share, r.first_attack_share, 3),
                 ("cannot-process share [-]", d.cannot_process_share,
                  r.cannot_process_share, 3),
                 ("energy per metre [kJ/m]", d.energy_per_metre, r.energy_per_metre, 3)]
    return [{"quantity": q, "design": round(a, n), "reference": round(b, n)}
            for q, a, b, n in rows]


def non_dominated(points: Sequence[tuple[float, float]]) -> np.ndarray:
    """Which of ``points`` no other point dominates, both coordinates to be minimised.

    A point is dominated by another that is no worse in both coordinates and better in
    one; equal points do not dominate each other (both stay). A point with a NaN is
    never on the front.

    Returns
    -------
    numpy.ndarray of bool
        One per point.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    ok = np.all(np.isfinite(p), axis=1)
    no_worse = np.all(p[None, :, :] <= p[:, None, :], axis=2)  # [i, j]: j no worse than i
    better = np.any(p[None, :, :] < p[:, None, :], axis=2)
    dominated = np.any(no_worse & better & ok[None, :], axis=1)
    return ok & ~dominated
