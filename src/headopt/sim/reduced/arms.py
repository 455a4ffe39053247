"""The reduced model's quasi-static arm tables: each arm's pose and clamp along the feed.

Each arm's clamp, rotation and the stem's diameter under it at stations of the upper
knives (:func:`headopt.head.linkage` on the trunk's outline, the head's mirror images
evaluated once); from them the feed limits (:func:`feed_limits`: the knives' friction,
the rollers' adhesion limit, static and with the roller arms self-energised by their
traction) and each knife's hold against the height of its edge (:func:`hold_tables`).
The reduced model's step loop reads them as tables along the feed
(:mod:`headopt.sim.reduced.run`), the closed-form stall of a stem at its branches.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from headopt.head.linkage import (
    arm_angles_for_tip_y,
    opening_sign,
    stack_arms,
    static_clamps_and_gains,
    static_cut_holds,
)
from headopt.sim.core.adhesion import adhesion_near
from headopt.sim.core.cutting import EDGE_RADIUS
from headopt.sim.core.scene import SameObject, Scene

__all__ = ["FeedLimits", "feed_limits", "hold_tables"]


def _mirror_key(arm, roller_radius: float) -> tuple:
    """The arm's linkage with y mirrored to its +y side.

    Arms with equal keys are mirror images: the clamp is the same, the rotation opposite.
    """
    def m(p):
        return (float(p[0]), float(p[1]) * arm.side)

    c = arm.cylinder
    return (arm.kind, m(arm.pivot), m(arm.tip), m(c.frame_anchor), m(c.arm_anchor),
            float(c.force), max(arm.open_limit, arm.close_limit),
            roller_radius if arm.kind == "roller" else 0.0)


class _DistinctArms(NamedTuple):
    """A head's arms with the mirror images shared: the distinct ones as columns."""

    stack: Any  #: :func:`~headopt.head.linkage.stack_arms` of the distinct arms
    lead: np.ndarray  #: each one's tip ahead of the first knife [m] (a column)
    contact: np.ndarray  #: its contact radius: the roller's, 0 for a knife [m] (a column)
    limit: np.ndarray  #: its largest rotation either way [rad] (a column)
    row: tuple  #: each arm of the head: the row of its distinct arm
    mirrored: tuple  #: each arm of the head: the mirror image of that row's arm


@functools.lru_cache(maxsize=64)
def _distinct_arms(head: SameObject, roller_radius: float) -> _DistinctArms:
    """The :class:`_DistinctArms` of a head (made once per head and roller radius)."""
    arms = head.obj.arms
    x_first = head.obj.knives[0].tip[0]
    rows: dict[tuple, int] = {}
    unique = []
    for a in arms:
        key = _mirror_key(a, roller_radius)
        if key not in rows:
            rows[key] = len(unique)
            unique.append(a)
    row = tuple(rows[_mirror_key(a, roller_radius)] for a in arms)
    return _DistinctArms(
        stack_arms(unique), np.array([[a.tip[0] - x_first] for a in unique]),
        np.array([[roller_radius if a.kind == "roller" else 0.0] for a in unique]),
        np.array([[max(a.open_limit, a.close_limit)] for a in unique]), row,
        tuple(a.side != unique[k].side for a, k in zip(arms, row, strict=True)))


def _pose_tables(scene: Scene, s_grid: np.ndarray):
    """Clamp force and arm angle of every arm at each station of the trunk (quasi-static).

    The trunk's axis is straight in this model, so an arm that is the mirror image of
    another one at the same station sees the same stem: its clamp is the same and its
    rotation the opposite (the tests check this against the scalar linkage route arm by
    arm). The distinct arms are evaluated at once, one row each
    (:func:`headopt.head.linkage.stack_arms`): :func:`_pose_tables_many` of one scene.
    """
    return _pose_tables_many([scene], [s_grid])[0]


def _pose_tables_many(scenes: list[Scene], grids: list[np.ndarray]) -> list[dict]:
    """:func:`_pose_tables` of many scenes at their stations (1-D arrays) [m].

    The scenes of one head are evaluated together, their stations side by side in one
    linkage evaluation, each with its own contact radius (elementwise: each table is the
    one its scene alone gives).
    """
    groups: dict[SameObject, list[int]] = {}
    for k, scene in enumerate(scenes):
        groups.setdefault(SameObject(scene.head), []).append(k)
    out: list[dict] = [{} for _ in scenes]
    for head, members in groups.items():
        # the distinct arms do not depend on the contact radius (every roller has it);
        # each scene's radius is its columns' contact (a UQ sample's wood sets its own)
        arms = _distinct_arms(head, scenes[members[0]].roller_radius)
        stack, lim = arms.stack, arms.limit
        radii = {scenes[k].roller_radius for k in members}
        if len(radii) == 1:
            contact = arms.contact
        else:
            roller_rows = arms.contact != 0.0
            contact = np.concatenate(
                [np.broadcast_to(np.where(roller_rows, scenes[k].roller_radius, 0.0),
                                 (roller_rows.shape[0], len(grids[k]))) for k in members],
                axis=1)
        # the stem under each arm
        r = np.concatenate([scenes[k].trunk.radius_at(grids[k][None, :] - arms.lead)
                            for k in members], axis=1)
        ang = arm_angles_for_tip_y(stack, stack.side * (r + contact))
        out_of_reach = np.isnan(ang)
        inside = np.abs(np.where(out_of_reach, 10.0, ang)) <= lim
        ang_c = np.minimum(np.maximum(np.where(out_of_reach, 0.0, ang), -lim), lim)  # clip
        clamp, gain = static_clamps_and_gains(stack, ang_c, contact)  # one balance
        clamp = np.where(inside, np.maximum(clamp, 0.0), 0.0)
        d = 2.0 * r
        ends = np.cumsum([len(grids[k]) for k in members]).tolist()
        for k, start, end in zip(members, [0, *ends[:-1]], ends, strict=True):
            c, a, dk = clamp[:, start:end], ang_c[:, start:end], d[:, start:end]
            gk = gain[:, start:end]
            out[k] = {arm.name: (c[j], -a[j] if mirrored else a[j], dk[j], gk[j])
                      for arm, j, mirrored in zip(head.obj.arms, arms.row, arms.mirrored,
                                                  strict=True)}
    return out


class FeedLimits(NamedTuple):
    """The quasi-static feed limits at stations of the upper knives (arrays, SI)."""

    poses: dict  #: arm name -> (clamp [N], rotation [rad], stem diameter under it [m],
    #: the clamp's growth with a roller's traction, :func:`~headopt.head.linkage.
    #: static_traction_gains` [-])
    adhesion_coefficient: np.ndarray  #: the rollers' c_adh [-]
    friction: np.ndarray  #: the knives' Coulomb friction mu * sum N_k [N]
    adhesion: np.ndarray  #: the adhesion limit per roller c_adh * N_r [N] (N_r the cylinder's)
    #: the adhesion limit per roller with the arm self-energised by its traction, pulling
    #: (the feed's) and pushing back [N] (:func:`_energised`)
    adhesion_forward: np.ndarray
    adhesion_back: np.ndarray


def feed_limits(scene: Scene, stations) -> FeedLimits:
    """Knife friction and adhesion limit per roller with the upper knives at ``stations``.

    The reduced model's quasi-static tables along the feed (each arm's clamp from its
    linkage at the stem under it, :func:`_pose_tables`; c_adh from the scene's table at
    the first roller's clamp and diameter; the limits with the roller arms self-energised
    by their traction, :func:`_energised`); the closed-form stall of a stem
    (:mod:`headopt.opt.stem_stall`) reads the same values at its branches.

    Parameters
    ----------
    scene : Scene
    stations : array_like
        Stations of the upper knives [m from the butt].
    """
    return _feed_limits_many([scene], [np.asarray(stations, dtype=float)])[0]


def _feed_limits_many(scenes: list[Scene], grids: list[np.ndarray]) -> list[FeedLimits]:
    """:func:`feed_limits` of many scenes, each at its stations (1-D arrays) [m].

    The poses of one head together (:func:`_pose_tables_many`), c_adh of one table
    together (elementwise: each scene's limits are the ones it alone gives).
    """
    poses = _pose_tables_many(scenes, grids)
    groups: dict[SameObject, list[int]] = {}
    for k, scene in enumerate(scenes):
        groups.setdefault(SameObject(scene.adhesion), []).append(k)
    out: list[FeedLimits] = [None] * len(scenes)  # type: ignore[list-item]
    for table, members in groups.items():
        clamps, diameters = [], []
        for k in members:
            roller = scenes[k].head.rollers[0].name
            clamps.append(poses[k][roller][0])
            diameters.append(poses[k][roller][2])
        all_clamps = np.concatenate(clamps)
        all_diameters = np.concatenate(diameters)
        # c_adh and the self-energised limits of all of them in one pass (elementwise)
        gains = np.concatenate([poses[k][scenes[k].head.rollers[0].name][3]
                                for k in members])
        cadh_all, forward_all, back_all = _energised(table.obj, all_diameters, all_clamps,
                                                     gains)
        start = 0
        for k, roll_clamp in zip(members, clamps, strict=True):
            head = scenes[k].head
            end = start + len(roll_clamp)
            cadh = cadh_all[start:end]
            fric = head.knife_friction * sum(poses[k][a.name][0] for a in head.knives)
            adh = np.where(roll_clamp > 0, cadh * roll_clamp, 0.0)
            out[k] = FeedLimits(poses[k], cadh, fric, adh, forward_all[start:end],
                                back_all[start:end])
            start = end
    return out


#: The fixed-point iterations of :func:`_energised`, and the least 1 - c_adh·k it takes
#: (a roller arm that would lock itself: its clamp 1 / this times the cylinder's).
_ENERGISING_ITERATIONS, _ENERGISING_FLOOR = 4, 0.1


def _energised(adhesion, diameter, clamp, gain):
    """c_adh at the cylinders' clamps, and the self-energised adhesion limits per roller [N].

    The limits with the arm self-energised by its traction. Quasi-static: the clamp is
    N = N0 + k·T (N0 the cylinder's, k :func:`~headopt.head.linkage.
    static_traction_gains`) and at the limit the traction is T = ±c_adh(d, N)·N, so
    pulling N = N0 / (1 - c_adh·k) and pushing back N = N0 / (1 + c_adh·k) (fixed-point
    iterations on c_adh's dependence on N, as the planar model's arm dynamics set its
    clamp and its c_adh from the measured clamp). c_adh is the table's (``adhesion``, an
    :class:`~headopt.head.performance.AdhesionTable`) at each diameter and clamp, at
    least 1 N. Returns c_adh at the cylinders' clamps, the limits pulling and pushing
    back (each of ``clamp``'s shape).
    """
    return _energised_rows(adhesion.diameters, adhesion.clamp_forces,
                           np.ascontiguousarray(adhesion.values), diameter, clamp, gain,
                           _ENERGISING_ITERATIONS, _ENERGISING_FLOOR)


@njit(cache=True)
def _energised_rows(ad_d, ad_f, ad_c, diameter, clamp, gain, iterations, floor):
    """:func:`_energised` compiled, station by station (one call for a scene's stations).

    Each value by the same arithmetic in the same order as the table's own reading
    (:func:`headopt.sim.core.adhesion.adhesion_at`; its cells searched from the last
    reading's, :func:`~headopt.sim.core.adhesion.adhesion_near`); ``max`` written so
    that a NaN passes, as ``np.maximum``'s.
    """
    n = clamp.shape[0]
    c_static = np.empty(n)
    forward = np.empty(n)
    back = np.empty(n)
    i_d = j_f = 0  # the cells of the last reading: the next station's are near them
    for e in range(n):
        d, n0, k = diameter[e], clamp[e], gain[e]
        at_least = n0 if not n0 < 1.0 else 1.0
        c0, i_d, j_f = adhesion_near(ad_d, ad_f, ad_c, d, at_least, i_d, j_f)
        c_static[e] = c0
        for side in range(2):
            sense = -1.0 if side == 0 else 1.0  # pulling: 1 - c k; pushing back: 1 + c k
            normal = n0
            j = j_f
            for it in range(iterations):
                if it == 0:
                    c = c0
                else:
                    c, _, j = adhesion_near(ad_d, ad_f, ad_c, d,
                                            normal if not normal < 1.0 else 1.0, i_d, j)
                den = 1.0 + sense * c * k
                normal = n0 / (den if not den < floor else floor)
            limit = 0.0
            if n0 > 0:
                limit = adhesion_near(ad_d, ad_f, ad_c, d, normal if not normal < 1.0 else 1.0,
                                      i_d, j)[0] * normal
            if side == 0:
                forward[e] = limit
            else:
                back[e] = limit
    return c_static, forward, back


#: The spacing of the knives' hold tables in the height of the edge off the axis [m], their
#: top [m] and the value standing for a hold without bound (an arm on its opening stop, or
#: one the cutting force closes) [N].
_HOLD_DY, _HOLD_TOP, _HOLD_BOUNDLESS = 1e-3, 0.6, 1e12


def hold_tables(head) -> np.ndarray:
    """The cutting force each knife holds on the stem against its edge's height [N].

    Rows: the head's knives; columns: the edge's height off the trunk's axis, 0 to
    :data:`_HOLD_TOP` in steps of :data:`_HOLD_DY` (the arm's tip, the edge circle's
    centre, :data:`~headopt.sim.core.cutting.EDGE_RADIUS` higher). The moment balance of
    :func:`headopt.head.linkage.static_cut_holds` at the pose that puts the edge there;
    beyond the opening stop (or out of reach) the stop holds it
    (:data:`_HOLD_BOUNDLESS`), below the closing one the arm rests on that stop.
    """
    return _hold_tables(SameObject(head))


@functools.lru_cache(maxsize=64)
def _hold_tables(head: SameObject) -> np.ndarray:
    knives = head.obj.knives
    y = np.arange(0.0, _HOLD_TOP + 0.5 * _HOLD_DY, _HOLD_DY)
    if not knives:
        return np.zeros((0, y.size))
    stack = stack_arms(knives)
    sign = np.array([[opening_sign(a)] for a in knives])
    open_lim = np.array([[a.open_limit] for a in knives])
    close_lim = np.array([[a.close_limit] for a in knives])
    ang = arm_angles_for_tip_y(stack, stack.side * (y[None, :] + EDGE_RADIUS))
    opening = np.where(np.isnan(ang), np.inf, ang * sign)  # out of reach: opened beyond
    beyond = opening > open_lim
    ang_c = np.where(beyond, 0.0, np.maximum(opening, -close_lim) * sign)
    hold = np.where(beyond, np.inf, static_cut_holds(stack, ang_c))
    out = np.where(np.isfinite(hold), hold, _HOLD_BOUNDLESS)
    out.setflags(write=False)
    return out
