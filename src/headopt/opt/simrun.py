"""Designs run in the simulator on common scenario trees (verify and the design step).

:func:`design_head` turns a design of the head design problem into a simulator head;
:class:`TreeSet` names a population of as-harvested trees by its seed; and
:func:`simulate_designs` runs every design on every tree of one population through
:func:`headopt.uq.evaluate` (joblib; a task is one planar run, or a few reduced ones run
side by side by :func:`headopt.sim.batch.simulate_many`, each stored as it finishes when a
results store is given), so the numbers are the same whatever the worker count, and every
design sees the same trees (common random numbers).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from headopt.head.design import DESIGN_VALUES, apply_design
from headopt.head.model import load_head
from headopt.opt.head_model import HeadDesignModel
from headopt.opt.problem import DesignProblem
from headopt.params import UnknownNameError
from headopt.sim.names import OUTCOME_KPI, STALL_OUTCOMES, UNFED_LENGTH
from headopt.trees import generate_population
from headopt.uq.execution import FAILURE_KEY, PointModel, VectorModel, evaluate, failure_reason
from headopt.uq.inputs import InputSpace
from headopt.uq.samplers import SampleSet

__all__ = ["SIM_KPIS", "WOOD_PARAMETERS", "sim_parameters", "design_head",
           "head_design_values", "TreeSet", "simulate_designs", "simulate_one"]

#: simulator KPIs recorded per tree (``stall_probability``: 1 if the tree stalls, else 0,
#: "stalls" in the sense of the run's stall outcome (:data:`headopt.sim.names.
#: STALL_OUTCOMES`: the first attack failed, or the head cannot process the stem);
#: ``delimbing_time_per_metre_s_m``: the run's delimbing time over the length it fed, the
#: rate a design comparison needs where stalls end runs early: a stem's
#: ``delimbing_time_s`` is shorter for a head that stalls on it, since its feed stops)
SIM_KPIS = ("stall_probability", "stalls", "energy_per_metre_kJ_m", "delimbing_time_s",
            "delimbing_time_per_metre_s_m", "branches_uncut", "peak_roller_torque_Nm")

#: the per-metre KPIs of :data:`SIM_KPIS`: undefined (NaN) where the head fed the stem
#: less than :data:`headopt.sim.names.UNFED_LENGTH`; the designs' means are over the
#: stems that define them
PER_METRE_SIM_KPIS = ("energy_per_metre_kJ_m", "delimbing_time_per_metre_s_m")

#: a branchless stem is fed its length less this [m] (see :func:`simulate_one`)
BRANCHLESS_END = 0.3



#: the wood and cutting parameters the simulator takes from a design problem
WOOD_PARAMETERS = ("stress_perpendicular", "stress_parallel", "cutting_coefficient_x",
                   "cutting_coefficient_z", "cutting_coefficient_edge")


def sim_parameters(problem: DesignProblem) -> dict[str, float]:
    """The wood and cutting parameters the simulator takes from a design problem [SI]."""
    return {k: problem.parameters[k] for k in WOOD_PARAMETERS}


#: design values the head design problem gives the head besides its variables: the
#: problem parameters of the same names that define its roller and knife
_PROBLEM_HEAD_PARAMETERS = ("roller_width", "roller_phase", "clearance_angle",
                            "implantation_angle", "knife_width", "knife_length")


def head_design_values(problem: DesignProblem, design: Mapping[str, float]) -> dict[str, float]:
    """A design of the head design problem as the head's design values [SI].

    The design's variables that are design values of
    :data:`headopt.head.design.DESIGN_VALUES` (spikes, rows, pattern, roller diameter,
    knife; an actuator variable of the same name, such as ``motor_max_torque``, passes
    as it is), with the problem parameters that complete its roller and knife (roller width
    and phase, clearance and implantation angles, knife width and length). The problem's
    ``clamp_pressure`` acts through the problem's own lumped clamp (``clamp_piston_area``
    x ``clamp_lever_ratio``), not through the head's linkage: it enters the head as the
    clamp force it gives (``clamp_force``), which the head's roller cylinders are set to
    press at the reference trunk.
    """
    model = HeadDesignModel()
    d = {k: float(v) for k, v in design.items()}
    values = {k: v for k, v in d.items() if k in DESIGN_VALUES and k != "clamp_pressure"}
    values.update({k: float(problem.parameters[k]) for k in _PROBLEM_HEAD_PARAMETERS
                   if k in problem.parameters and k not in values})
    if "clamp_pressure" in d:
        values["clamp_force"] = float(model.clamp_force(d, problem.parameters))
    return values


def design_head(problem: DesignProblem, design: Mapping[str, float],
                base: str = "kesla25rh_like"):
    """A simulator head carrying a design's roller, knife and clamp force.

    Parameters
    ----------
    problem : DesignProblem
        The head design problem (fixed parameters).
    design : dict
        The design [SI].
    base : str
        Name of the head under ``headopt/data/heads`` whose frame and linkage are used.

    Returns
    -------
    headopt.head.model.HarvesterHead
        :func:`headopt.head.design.apply_design` of :func:`head_design_values` on the
        base head: its ``roller_geometry`` and ``knife_geometry`` return the design's.
    """
    return apply_design(load_head(base), head_design_values(problem, design))


@dataclass(frozen=True)
class TreeSet:
    """A population of as-harvested scenario trees, defined by its seed.

    Attributes
    ----------
    species : str
        Species preset.
    n : int
        Number of trees [-].
    seed : int
        Root seed of ``generate_population``.
    levels : int
        Stem levels grown (2: trunk and first-order branches).
    harvest : bool
        As-harvested merchantable stems (``Tree.as_harvested``).
    """

    species: str = "oak"
    n: int = 64
    seed: int = 20261213
    levels: int = 2
    harvest: bool = True

    def trees(self) -> list:
        """The trees (cached per process: every candidate sees the same objects)."""
        return _population(self.species, self.n, self.seed, self.levels, self.harvest)

    def trunks(self) -> tuple:
        """The trees as the simulator's trunks (``as_trunk``), cached like the trees.

        Projecting a tree on its plane takes about 7 ms, an eighth of a reduced run; a
        study runs each tree for many designs, and every design gets the same trunk.
        """
        return _trunks(self.species, self.n, self.seed, self.levels, self.harvest)

    def describe(self) -> dict[str, Any]:
        """JSON-able description."""
        return {"species": self.species, "n": self.n, "seed": self.seed,
                "levels": self.levels, "harvest": self.harvest}


@functools.lru_cache(maxsize=8)
def _population(species: str, n: int, seed: int, levels: int, harvest: bool) -> list:
    return generate_population(species, n, seed, levels=levels, harvest=harvest)


@functools.lru_cache(maxsize=8)
def _trunks(species: str, n: int, seed: int, levels: int, harvest: bool) -> tuple:
    from headopt.sim.api import as_trunk  # the simulator loads with the first run

    return tuple(as_trunk(t) for t in _population(species, n, seed, levels, harvest))


#: designed heads of this process, by (problem parameters, design, base); a worker
#: builds each candidate's head once for its N trees.
_HEADS: dict[tuple, Any] = {}


def _head(problem: DesignProblem, design: Mapping[str, float], base: str):
    key = (tuple(sorted(problem.parameters.items())), tuple(sorted(design.items())), base)
    if key not in _HEADS:
        if len(_HEADS) > 64:
            _HEADS.clear()
        _HEADS[key] = design_head(problem, design, base)
    return _HEADS[key]


def simulate_one(problem: DesignProblem, design: Mapping[str, float], tree: Any, *,
                 fidelity: str = "reduced", feed_speed: float = 4.0,
                 base: str = "kesla25rh_like", drive: str = "torque_limited",
                 dt: float | None = None, wood: Mapping[str, float] | None = None):
    """One design on one tree: the :class:`headopt.sim.SimulationResult`.

    A stem without branches is fed its length less :data:`BRANCHLESS_END` (the
    simulator's own end, the knives past the last branch, would end its run after the
    first 0.1 m of acceleration, and its energy per metre would be the trunk's kinetic
    energy over 0.1 m); a stem with branches ends by the simulator's rule. ``dt`` is the
    time step [s] (None: the simulator's default). ``wood`` replaces some of the
    problem's wood and cutting parameters (:func:`sim_parameters` names, SI) for this
    stem: one draw of the wood's spread.
    """
    # pymunk/numba kernels: loaded with the first run, not with headopt.opt
    from headopt.sim import simulate

    head, trunk, params, settings = _run_setup(problem, design, tree, base, dt, wood)
    return simulate(head, trunk, feed_speed=feed_speed, fidelity=fidelity, drive=drive,
                    params=params, settings=settings)


def _run_setup(problem: DesignProblem, design: Mapping[str, float], tree: Any, base: str,
               dt: float | None, wood: Mapping[str, float] | None):
    """``(head, trunk, params, settings)`` of one run of :func:`simulate_one`."""
    from headopt.sim.api import as_trunk
    from headopt.sim.result import Settings

    trunk = as_trunk(tree)
    step = {} if dt is None else {"dt": float(dt)}
    settings = Settings(**step)
    if not len(trunk.branches):
        settings = Settings(feed_length=max(trunk.length - BRANCHLESS_END, 0.5), **step)
    params = sim_parameters(problem)
    unknown = sorted(set(wood or {}) - set(params))
    if unknown:
        raise UnknownNameError("wood parameter", unknown[0], sorted(params))
    params.update({k: float(v) for k, v in (wood or {}).items()})
    return _head(problem, dict(design), base), trunk, params, settings


def _simulate_point(inputs: Mapping[str, float], *, problem: DesignProblem, trees: TreeSet,
                    fidelity: str, feed_speed: float, base: str, drive: str,
                    dt: float | None = None,
                    stall_outcome: str = "cannot_process") -> dict[str, float]:
    """One (candidate, tree) sample: the simulator's KPIs of that tree."""
    design, tree, wood = _sample(inputs, problem, trees)
    res = simulate_one(problem, design, tree, fidelity=fidelity, feed_speed=feed_speed,
                       base=base, drive=drive, dt=dt, wood=wood)
    return _sample_kpis(res, stall_outcome)


def _sample(inputs: Mapping[str, Any], problem: DesignProblem, trees: TreeSet):
    """The design, the trunk and the wood draw of one (candidate, tree) sample."""
    design = {v.name: float(inputs[v.name]) for v in problem.variables.values()}
    wood = {k: float(inputs[k]) for k in WOOD_PARAMETERS if k in inputs}
    return design, trees.trunks()[int(inputs["tree_index"])], wood


def _simulate_chunk(inputs: Mapping[str, np.ndarray], *, problem: DesignProblem,
                    trees: TreeSet, feed_speed: float, base: str, drive: str,
                    dt: float | None = None,
                    stall_outcome: str = "cannot_process") -> dict[str, Any]:
    """A chunk of (candidate, tree) samples through the reduced model at once.

    :func:`headopt.sim.batch.simulate_many` on the runs of the same settings (a branchless
    stem has its own feed length); each sample's KPIs are those of
    :func:`_simulate_point`, a failed one's reason under ``FAILURE_KEY``.
    """
    from headopt.sim.batch import simulate_many  # the simulator loads with the first run

    n = len(inputs["tree_index"])
    out: dict[str, Any] = {k: np.full(n, np.nan) for k in SIM_KPIS}
    reasons: list[str | None] = [None] * n
    groups: dict[Any, list] = {}
    for i in range(n):
        try:
            design, trunk, wood = _sample({k: v[i] for k, v in inputs.items()}, problem,
                                          trees)
            head, trunk, params, settings = _run_setup(problem, design, trunk, base, dt, wood)
        except Exception as exc:  # noqa: BLE001 - a failed sample, not a failed chunk
            reasons[i] = failure_reason(exc)
            continue
        groups.setdefault(settings, []).append((i, head, trunk, params))
    for settings, runs in groups.items():
        results = simulate_many([r[1] for r in runs], [r[2] for r in runs],
                                feed_speed=feed_speed, drive=drive,
                                params=[r[3] for r in runs], settings=settings)
        for (i, *_), res in zip(runs, results, strict=True):
            try:
                kpis = _sample_kpis(res, stall_outcome)
            except Exception as exc:  # noqa: BLE001 - as the point route records it
                reasons[i] = failure_reason(exc)
                continue
            for k, v in kpis.items():
                out[k][i] = v
    out[FAILURE_KEY] = reasons
    return out


def _sample_kpis(res: Any, stall_outcome: str) -> dict[str, float]:
    """The :data:`SIM_KPIS` of one run (a failed run raises with its reason)."""
    if not res.ok:
        raise RuntimeError(f"simulation failed: {res.failure_reason}")
    out = {k: float(res.kpis[k]) for k in SIM_KPIS
           if k not in ("stall_probability", "delimbing_time_per_metre_s_m")}
    out["stall_probability"] = float(res.kpis[OUTCOME_KPI[stall_outcome]] > 0.5)
    fed = res.kpis["mean_speed_m_s"] * res.kpis["delimbing_time_s"]
    out["delimbing_time_per_metre_s_m"] = (float(res.kpis["delimbing_time_s"] / fed)
                                           if fed >= UNFED_LENGTH else math.nan)
    return out


def design_chunk(n_trees: int, n_designs: int, workers: int) -> int:
    """Reduced-model runs per worker task of :func:`simulate_designs` [-].

    A design's runs are not split between tasks unless there are fewer designs than
    workers: each task builds the tables of its design's head (its roller's c_adh table,
    its knives' cutting tables: ~0.15 s a design), and a design whose runs went to both
    workers had them built twice (measured: 20-28 % of the workers' CPU on 10 candidates
    of 32 stems). With fewer designs than workers each design's runs are split evenly.
    A task of 32 stems is ~0.5 s of work, so an interrupt still loses little.
    """
    per_design = max(1, -(-max(int(workers), 1) // max(int(n_designs), 1)))
    return max(1, -(-int(n_trees) // per_design))


def simulate_designs(problem: DesignProblem, designs: Sequence[Mapping[str, float]],
                     trees: TreeSet, *, fidelity: str = "reduced", feed_speed: float = 4.0,
                     workers: int = 1, base: str = "kesla25rh_like",
                     drive: str = "torque_limited", dt: float | None = None,
                     store: str | os.PathLike | None = None,
                     counts: dict[str, int] | None = None, progress: Any = None,
                     stall_outcome: str = "cannot_process",
                     wood: Mapping[str, Sequence[float]] | None = None,
                     used: dict[str, np.ndarray] | None = None
                     ) -> tuple[np.ndarray, list[str | None]]:
    """KPIs of every design on every tree of ``trees`` (the same trees for all).

    Parameters
    ----------
    problem : DesignProblem
        The head design problem.
    designs : sequence of dict
        Complete designs [SI].
    trees : TreeSet
        The scenario trees (common random numbers).
    fidelity : {"reduced", "planar"}
        Simulator fidelity.
    feed_speed : float
        Commanded feed speed [m/s].
    workers : int
        joblib worker processes (results do not depend on it).
    base : str
        Simulator head whose frame and linkage carry the design.
    drive : str
        Roller drive of the simulator.
    dt : float, optional
        Time step [s] (None: the simulator's default).
    store : path, optional
        Results store (:class:`headopt.uq.ResultStore`): each (design, tree) run is
        stored as it finishes, keyed by the design, the tree and everything above, and a
        run already stored is read, not simulated again.
    counts : dict, optional
        Its ``"evaluated"`` and ``"reused"`` entries are increased by the runs simulated
        and the runs read from ``store``.
    progress : headopt.progress.Reporter or bool, optional
        Show the runs' progress (:class:`headopt.uq.ExecutionOptions`); default none.
    stall_outcome : {"cannot_process", "first_attack"}
        What ``stall_probability`` counts (:data:`headopt.sim.names.STALL_OUTCOMES`):
        stems the head cannot process after its re-attacks (default), or stems whose
        first attack stalled.
    wood : mapping, optional
        Per-tree wood and cutting parameters (:data:`WOOD_PARAMETERS` names -> one value
        per tree, SI): tree ``i`` runs with the ``i``-th values in every design (the
        same draws for all designs); default the problem's nominal values.
    used : dict, optional
        Filled with the wood parameters the runs took, name -> array of shape
        ``(n_designs, n_trees)`` (read back from the evaluated samples).

    Returns
    -------
    kpis : ndarray, shape (n_designs, n_trees, len(SIM_KPIS))
        NaN where a run failed.
    reasons : list
        Failure reason per (design, tree) sample in row-major order (None if fine).
    """
    if stall_outcome not in OUTCOME_KPI:
        raise UnknownNameError("stall_outcome", stall_outcome, STALL_OUTCOMES)
    names = [v.name for v in problem.variables.values()]
    nd, nt = len(designs), trees.n
    values = {k: np.repeat([float(d[k]) for d in designs], nt) for k in names}
    values["tree_index"] = np.tile(np.arange(nt, dtype=float), nd)
    for k, v in (wood or {}).items():
        if k not in WOOD_PARAMETERS:
            raise UnknownNameError("wood parameter", k, WOOD_PARAMETERS)
        v = np.asarray(v, dtype=float)
        if v.shape != (nt,):
            raise ValueError(f"wood parameter {k!r}: {v.size} values for {nt} trees")
        values[k] = np.tile(v, nd)
    samples = SampleSet(InputSpace([]), "mc", trees.seed, np.zeros((nd * nt, 0)), values,
                        {"design": "candidates x scenario trees (common random numbers)"})
    described = {"trees": trees.describe(), "fidelity": fidelity, "feed_speed": feed_speed,
                 "base": base, "drive": drive, "problem": problem.name, "dt_s": dt,
                 "stall_outcome": stall_outcome,
                 "problem_parameters": dict(problem.parameters)}
    options = {"problem": problem, "trees": trees, "feed_speed": feed_speed, "base": base,
               "drive": drive, "dt": dt, "stall_outcome": stall_outcome}
    name = "headopt.opt.simulated.simulate_designs"
    if fidelity == "reduced":
        # a chunk's stems side by side (one compiled loop, tables built together); each
        # sample's numbers those of its own run
        model = VectorModel(functools.partial(_simulate_chunk, **options), SIM_KPIS,
                            name=name, parameters=described, undefined=PER_METRE_SIM_KPIS)
    else:
        model = PointModel(functools.partial(_simulate_point, fidelity=fidelity, **options),
                           SIM_KPIS, name=name, parameters=described,
                           undefined=PER_METRE_SIM_KPIS)
    # a task is one run on the planar model (~1 s each), so an interrupt loses seconds of
    # work; results do not depend on the chunking
    chunk = 1 if fidelity == "planar" else design_chunk(nt, nd, workers)
    res = evaluate(model, samples, workers=workers, chunk_size=chunk, store=store,
                   progress=progress)
    if counts is not None:
        for key in ("evaluated", "reused"):
            counts[key] = counts.get(key, 0) + int(res.metadata["counts"][key])
    frame = res.frame
    if used is not None:
        for k in WOOD_PARAMETERS:
            if k in frame:
                used[k] = frame[k].to_numpy(dtype=float).reshape(nd, nt)
    out = frame[list(SIM_KPIS)].to_numpy(dtype=float).reshape(nd, nt, len(SIM_KPIS))
    return out, list(frame["reason"])


