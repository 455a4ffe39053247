"""The closed-form stall of a stem: its branches' risks combined, with the stem's momentum.

The closed form per branch (:func:`headopt.head.performance.stall_margin`) asks whether the
rollers can push a branch's peak cutting force quasi-statically. A stem the head feeds
carries momentum through its branches, and after each bucking stop or re-attack it
meets them slowly: so the simulator's outcomes (``first_attack_stall``,
``cannot_process``, :func:`headopt.sim.result.outcome_kpis`) are per stem and dynamic.
This module states the same question in closed form, per stem, from the same laws:

1. The stem is fed as :func:`headopt.sim.simulate` feeds it: held with its top and crown
   (:meth:`headopt.sim.trunk.TrunkProfile.held`), log by log (each log's piece
   :meth:`~headopt.sim.trunk.TrunkProfile.above` the last cross-cut, its start and end
   and the ground's drag from :func:`headopt.sim.core.scene.build_scene`), each log fed
   its full length.
2. At each branch (the near edge of its section reaching the first knife of its side) the
   rollers push ``n·min(c_adh·N_r, T_max/r)`` (:func:`~headopt.head.performance.
   feed_capacity`; c_adh and N_r, with N_r the clamp of the roller arms self-energised by
   their traction, and the knives' friction ``μ ΣN_k``, are the reduced model's
   quasi-static values at that station, :func:`headopt.sim.reduced.run.feed_limits`'
   ``adhesion_forward``; r the drive radius of :func:`~headopt.head.performance.
   effective_roller_radius`); what is left after the knives' friction and the ground's
   drag is ``F_a``.
3. The cut needs the work ``W = ∫ max(F(p) − F_a, 0) dp`` beyond that push
   (:func:`~headopt.head.performance.cut_excess_work`). The stem brings the kinetic
   energy ``E_1`` of a ramp from the log's start to the branch, at the drive's slew rate
   ``V / ramp_time`` or the acceleration ``F_a / m`` the push allows, whichever is lower,
   capped at the feed speed and by the braking to the log mark
   (:func:`~headopt.head.performance.ramp_kinetic_energy`; m the held piece, plus the
   rollers' ``n J / r²`` where the motors limit the push, :func:`~headopt.head.
   performance.carried_mass`).
4. The first attack stalls where ``W > E_1``; each re-attack (the head's ``processing``
   block: back off 0.5 m, at most 3 new attacks per log, as the simulator's stall policy)
   brings the energy ``E_r`` of a ramp over the back-off distance to where the last one
   stopped, so a branch needs ``ceil((W − E_1)/E_r)`` new attacks
   (:func:`~headopt.head.performance.attacks_needed`).
5. A stem's first attack stalls (``first_attack_stall``) where any branch's does; the head
   cannot process it (``cannot_process``) where the new attacks its branches need in one
   log exceed the attempts allowed: the simulator's two outcomes, one for one.

What it leaves out (the simulator's dynamics): the grip's spring and slip, the speed a
stem regains between the branches of one log after a slow one (each branch is met at the
speed of its ramp from the log's start), two branches in the knives at once (each is
cut alone), and the speed a cut's first millimetres give back before its force exceeds
the push. The agreement with the simulator is measured, not assumed
(tests/unit/opt/test_stem_stall.py, docs/optimisation.md).

:func:`stem_stall` evaluates a head on stems; :func:`headopt.opt.robust` can sample the
wood per stem and read the same outcome.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from headopt.head import performance
from headopt.head.model import HarvesterHead
from headopt.laws.delimbing import branch_section_axes

__all__ = ["StemStall", "stem_stall", "ENERGY_SCALE"]

#: energy that scales the normalised momentum stall excess of a branch [J]
ENERGY_SCALE = 1.0e3


@dataclass
class StemStall:
    """Closed-form stall outcomes of stems (one entry per stem, same order).

    Attributes
    ----------
    first_attack_stall, cannot_process : ndarray
        1.0 where a branch's first attack stalls / where the head cannot process the stem
        after its re-attacks, 0.0 else, NaN where the stem cannot be fed (too short or
        too thick for the head).
    attempts : ndarray
        New attacks the stem needs (summed over its branches; ``inf`` where one would
        bring nothing) [-].
    excess : ndarray
        The largest normalised momentum stall excess ``(W − E_1)/ENERGY_SCALE`` of the
        stem's branches [-] (> 0: the first attack stalls; −inf for no branch).
    branches : list of dict
        Per branch cut: stem, log, branch, distance from the log's start ``d_m``, push
        left ``available_N``, excess work ``work_J``, ``first_J``, ``reattack_J``, new
        attacks ``attacks``, whether the motors limit the push ``motor_limited``. A log
        the push cannot start (see :func:`_start_stalls`) has one record with branch -1
        and ``attacks`` inf.
    """

    first_attack_stall: np.ndarray
    cannot_process: np.ndarray
    attempts: np.ndarray
    excess: np.ndarray
    branches: list = field(default_factory=list)

    def share(self, outcome: str) -> float:
        """Share of the fed stems with ``outcome``: ``first_attack_stall`` or ``cannot_process``."""
        x = np.asarray(getattr(self, outcome), dtype=float)
        x = x[np.isfinite(x)]
        return float(np.mean(x)) if x.size else math.nan


def stem_stall(head: HarvesterHead, trees: Sequence[Any], *, params: Mapping[str, float],
               feed_speed: float = 4.0, drive: str = "torque_limited",
               settings: Any = None, stall_policy: Any = None) -> StemStall:
    """The closed-form stall of each stem (see the module docstring).

    Parameters
    ----------
    head : HarvesterHead
        The head (a designed one: :func:`headopt.head.design.apply_design`).
    trees : sequence of Tree or TrunkProfile
        The stems, fed butt first.
    params : mapping
        Wood and cutting parameters, as :func:`headopt.sim.simulate` takes them [SI].
    feed_speed : float
        Commanded feed speed [m/s].
    drive : {"torque_limited", "ideal", "hydraulic"}
        Which torque limit applies (:attr:`headopt.sim.core.scene.Scene.max_torque`).
    settings : headopt.sim.result.Settings, optional
        The simulator's settings (``ramp_time``, ``end_margin``; default ones).
    stall_policy : headopt.sim.result.StallPolicy, optional
        Re-attack (default: the head's, :meth:`~headopt.sim.result.StallPolicy.of_head`).

    Returns
    -------
    StemStall
    """
    # the simulator's set-up (stem pieces, scenes, quasi-static limits): loaded on use,
    # not with headopt.opt (numba kernels sit behind it)
    from headopt.sim.api import as_trunk
    from headopt.sim.result import Settings, StallPolicy

    settings = settings or Settings()
    policy = stall_policy if stall_policy is not None else StallPolicy.of_head(head)
    first, cannot, tries, worst, rows = [], [], [], [], []
    for k, tree in enumerate(trees):
        try:
            per_log = _stem_branches(head, as_trunk(tree).held(), params, feed_speed, drive,
                                     settings, policy)
        except ValueError:  # a stem the head cannot feed at all (as the simulator says)
            first.append(math.nan)
            cannot.append(math.nan)
            tries.append(math.nan)
            worst.append(math.nan)
            continue
        n_b = [r["attacks"] for log in per_log for r in log]
        first.append(float(any(n > 0 for n in n_b)))
        cannot.append(float(any(sum(r["attacks"] for r in log) > policy.max_attempts
                                for log in per_log)))
        tries.append(float(sum(n_b)))
        worst.append(max(((r["work_J"] - r["first_J"]) / ENERGY_SCALE
                          for log in per_log for r in log), default=-math.inf))
        rows.extend(dict(r, stem=k) for log in per_log for r in log)
    return StemStall(np.array(first), np.array(cannot), np.array(tries), np.array(worst),
                     rows)


def _stem_branches(head, trunk, params, feed_speed, drive, settings, policy
                   ) -> list[list[dict[str, float]]]:
    """Per log of a held stem, the closed-form record of each branch it cuts."""
    from headopt.sim.core.scene import build_scene, knife_start

    ks = knife_start(head)
    log_length = trunk.meta.get("log_length_m")
    if log_length is None or not settings.bucking:
        log_length = math.inf
    sides = {a.side for a in head.knives}
    done: set[int] = set()
    logs: list[list[dict[str, float]]] = []
    cut = 0.0
    for _ in range(int(np.ceil(trunk.length / min(log_length, trunk.length))) + 2):
        ahead = [i for i, b in enumerate(trunk.branches)
                 if i not in done and (cut == 0.0 or b.position > cut + ks)]
        piece = trunk if cut == 0.0 else trunk.above(cut, [trunk.branches[i] for i in ahead])
        rest = float(trunk.s[-1]) - cut - ks
        final = rest <= log_length
        try:
            scene = build_scene(head, piece, feed_speed=feed_speed, drive=drive,
                                params=params, end_margin=settings.end_margin,
                                feed_length=rest if final else log_length)
        except ValueError:
            if cut == 0.0:
                raise
            break  # the rest is too short to feed: the simulator's stem ends there too
        span = scene.end_s - scene.start_s
        cuts = [(i, b) for i, b in zip(ahead, piece.branches, strict=True)
                if b.side in sides]
        a_par = np.zeros(len(cuts))
        if cuts:
            a_par = np.broadcast_to(branch_section_axes(
                np.array([b.diameter for _, b in cuts], dtype=float),
                np.array([b.insertion_angle for _, b in cuts], dtype=float))[0],
                (len(cuts),))
        near = np.array([b.position for _, b in cuts], dtype=float) - 0.5 * a_par
        inside = near - scene.start_s < span
        logs.append(_log_records(scene, [c for c, m in zip(cuts, inside, strict=True) if m],
                                 near[inside], len(logs), feed_speed, settings, policy))
        done |= {i for (i, _), m in zip(cuts, inside, strict=True) if m}
        if final:
            break
        cut = cut + scene.end_s - ks
        if cut >= trunk.s[-1]:
            break
    return logs


def _start_stalls(avail: float, mass: float, feed_speed: float, settings: Any) -> bool:
    """Whether the stall monitor stops a log's feed at its start, before any branch.

    The push left after the knives' friction and the ground's drag, ``avail`` [N],
    accelerates the carried ``mass`` [kg] from rest at ``min(V / ramp_time, avail / m)``
    up to the feed speed V; with no branch in a knife the simulator's monitor declares a
    stall where, over its window of ``stall_time`` after the command reaches V (at
    ``ramp_time``), the stem advances less than
    :data:`headopt.sim.core.control.STILL_FRACTION` of ``stall_speed_fraction · V ·
    stall_time``. A re-attack meets the same push from rest, so such a log cannot be
    processed.
    """
    from headopt.sim.core.control import STILL_FRACTION

    if avail <= 0.0:
        return True
    accel = min(feed_speed / settings.ramp_time, avail / mass)
    t_full = feed_speed / accel

    def fed(t: float) -> float:
        if t <= t_full:
            return 0.5 * accel * t * t
        return 0.5 * feed_speed * t_full + feed_speed * (t - t_full)

    t0 = settings.ramp_time
    advance = fed(t0 + settings.stall_time) - fed(t0)
    return advance < (STILL_FRACTION * settings.stall_speed_fraction * feed_speed
                      * settings.stall_time)


def _log_records(scene, cuts, near, log, feed_speed, settings, policy
                 ) -> list[dict[str, float]]:
    """The closed-form record of each branch one log's feed cuts (vectorised)."""
    from headopt.sim.reduced.run import feed_limits

    head = scene.head
    n = len(head.rollers)
    # the log's start and each branch: a log the push cannot move at its start (the
    # knives' friction and the ground's drag above it) stalls its first attack, with or
    # without a branch, and no re-attack moves it
    station = np.concatenate([[scene.start_s], np.maximum(near, scene.start_s)])
    lim = feed_limits(scene, station)
    t_max, r = scene.max_torque, scene.drive_radius
    grip = lim.adhesion_forward  # the roller arms self-energised by their traction
    push = n * performance.feed_capacity(grip, t_max, r)
    avail = push - lim.friction - scene.ground_drag
    mass = performance.carried_mass(scene.trunk.mass, head.drive.roller_inertia, r, n,
                                    grip, t_max)
    if _start_stalls(float(avail[0]), float(mass[0]), feed_speed, settings):
        return [{"log": log, "branch": -1, "d_m": 0.0, "available_N": float(avail[0]),
                 "work_J": math.inf, "first_J": 0.0, "reattack_J": 0.0,
                 "attacks": math.inf, "motor_limited": bool(t_max / r <= grip[0])}]
    if not cuts:
        return []
    station, grip, avail, mass = station[1:], grip[1:], avail[1:], mass[1:]
    accel = np.minimum(feed_speed / settings.ramp_time,
                       np.maximum(avail, 0.0) / mass)
    d = station - scene.start_s
    to_mark = scene.end_s - station  # the feed brakes to the log mark at the slew rate
    e1 = performance.ramp_kinetic_energy(mass, np.minimum(d, to_mark), feed_speed, accel)
    er = performance.ramp_kinetic_energy(mass, np.minimum(policy.back_distance, to_mark),
                                         feed_speed, accel)
    if policy.max_attempts <= 0:
        er = np.zeros_like(er)
    diam = np.array([b.diameter for _, b in cuts], dtype=float)
    angle = np.array([b.insertion_angle for _, b in cuts], dtype=float)
    first_knife = {}
    for a in head.knives:
        first_knife.setdefault(a.side, a)
    work = np.empty(len(cuts))
    for comp in {first_knife[b.side].component for _, b in cuts}:
        m = np.array([first_knife[b.side].component == comp for _, b in cuts])
        a_par, a_perp = branch_section_axes(diam[m], angle[m])
        work[m] = performance.cut_excess_work(a_par, a_perp, scene.knives[comp],
                                              scene.coefficients, avail[m])
    attacks = performance.attacks_needed(work, e1, er)
    limited = t_max / r <= grip
    return [{"log": log, "branch": int(i), "d_m": float(d[k]), "available_N": float(avail[k]),
             "work_J": float(work[k]), "first_J": float(e1[k]), "reattack_J": float(er[k]),
             "attacks": float(attacks[k]), "motor_limited": bool(limited[k])}
            for k, (i, _) in enumerate(cuts)]
