"""Planar multibody model of the head feeding and delimbing a trunk (pymunk).

:func:`run_planar` sets up a run, runs the compiled step loop and builds the result. The
model's parts are rooms of their own:

* :mod:`headopt.sim.planar.space`: the bodies, joints, drives, contact shapes and the
  trunk's outline window (:func:`build_space`);
* :mod:`headopt.sim.planar.kernel`: the compiled step loop (speed command, cutting law
  at the knife edges, Chipmunk's step, the records, the samples, health checks, stall
  monitor and operator policy) and its named records;
* :mod:`headopt.sim.planar.books`: the step records and the energy books;
* :mod:`headopt.sim.planar.measures`: the per-arm output columns and the detectors'
  flags; :mod:`headopt.sim.core.detectors`: the flags' episodes (slip, locking, biting);
* :mod:`headopt.sim.core.events`: the event table.

Contacts: roller circles and knife-edge circles collide with the trunk outline only. A
roller's friction is the equivalent adhesion coefficient c_adh of the feeding law for
the local trunk diameter and the roller's measured clamp force. Knife edges rub with the
head's ``knife_friction``. Branches are not bodies: as a knife edge passes a branch
section its penetration ``p`` drives the cutting law, applied at the edge against the
feed on the trunk and as reaction on the knife, until ``p = Φ//``.
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np
import pandas as pd
import pymunk

from headopt.head.linkage import opening_sign, static_clamps
from headopt.laws.delimbing import branch_section_axes
from headopt.params import UnknownNameError
from headopt.sim.core import detectors
from headopt.sim.core.carry import carried_cuts, cut_in_progress
from headopt.sim.core.events import (
    UNFED_STALL_TEXT,
    EventLog,
    again_text,
    reached_text,
    stub_text,
)
from headopt.sim.core.grip import (
    GripLaw,
    edge_stiffness,
    effective_tip_mass,
    grip_law,
    grip_table,
    response_time,
)
from headopt.sim.core.hydraulics import B_PEAK, Circuit, hydraulic_books, new_circuit
from headopt.sim.core.records import new_items, new_record
from headopt.sim.core.scene import Scene
from headopt.sim.names import ROLLER_CONTACTS
from headopt.sim.planar import chipmunk, step_loop
from headopt.sim.planar import kernel as K
from headopt.sim.planar.books import CHUNK, StepRecorder
from headopt.sim.planar.measures import (
    ArmView,
    MeasureSettings,
    measure_arms,
    outline_lookup,
)
from headopt.sim.planar.space import (
    CYLINDER_STIFFNESS_FRACTION,
    EDGE_RADIUS,
    WINDOW_MARGIN,
    ArmState,
    SegmentWindow,
    build_space,
)
from headopt.sim.result import (
    Settings,
    SimulationResult,
    StallPolicy,
    column_index,
    failed_result,
    hydraulic_kpis,
    run_kpis,
    stub_kpis,
)

__all__ = ["run_planar", "build_space", "CYLINDER_STIFFNESS_FRACTION"]

_CUT_RAMP = 0.001  # re-entry in a kerf: force ramps over 1 mm below the deepest point
#: Period of the compiled loop's health checks, in simulated time whatever the output
#: rate (the kinetic energy costs a call per body) [s].
_HEALTH_PERIOD = 0.01
#: Steps of records reduced at once (read at each run; the tests make it small).
_CHUNK = CHUNK
# older names of the rooms' classes (the tests reach them through this module)
_SegmentWindow, _StepRecorder, _ArmState = SegmentWindow, StepRecorder, ArmState


class _Branch(NamedTuple):
    index: int
    spec: Any  #: its :class:`~headopt.sim.trunk.BranchSpec`
    a_par: float  #: section axis along the stem Φ// [m]
    start: float  #: trunk station where the knife meets its section [m]


@functools.lru_cache(maxsize=256)
def _least_clamp(arm, roller_radius: float) -> float:
    """Lower bound of the clamp an arm's cylinder alone gives over its range [N].

    :func:`headopt.head.linkage.static_clamps` on a fine grid of the arm's rotation between
    its stops (and 0.05 rad beyond, for the stops' compliance), less 1 % and 1 N for the
    grid; minus infinity if the clamp changes sign, is singular or varies by more than
    10^3 in the range (then no pose is excluded from the over-centre test).
    """
    s = opening_sign(arm)
    lo = -arm.close_limit if s > 0 else -arm.open_limit
    hi = arm.open_limit if s > 0 else arm.close_limit
    grid = np.linspace(lo - 0.05, hi + 0.05, 4001)
    own = static_clamps(arm, grid, roller_radius)
    if not np.all(np.isfinite(own)) or own.min() <= 0.0 or own.max() > 1e3 * own.min():
        return -math.inf
    m = float(own.min())
    return m - 0.01 * m - 1.0


def _branches(scene: Scene, knives) -> list[_Branch]:
    """The trunk's branches with their section axes, their cutting tables prepared.

    One vectorised evaluation of the law for all branches; tables for every knife
    component.
    """
    specs = scene.trunk.branches
    branches = []
    if specs:
        a_pars, _ = branch_section_axes(np.array([b.diameter for b in specs]),
                                        np.array([b.insertion_angle for b in specs]))
        branches = [_Branch(i, b, float(a), b.position - 0.5 * float(a)) for i, (b, a) in
                    enumerate(zip(specs, np.atleast_1d(a_pars).tolist(), strict=True))]
    scene.prepare_tables([(b.index, comp) for b in branches
                          for comp in sorted({a.component for a in knives})])
    return branches


def _online_columns(arms, subframes) -> tuple[list[str], dict[str, int]]:
    """The columns the compiled loop writes at each sample, and each arm's first one."""
    names = ["time_s", "trunk_position_m", "trunk_speed_m_s", "command_speed_m_s",
             "trunk_x_m", "trunk_y_m", "trunk_angle_rad"]
    first = {}
    for a in arms:
        first[a.name] = len(names)
        names += [f"c_adh_{a.name}"] if a.kind == "roller" else [f"force_{a.name}_N",
                                                                 f"penetration_{a.name}_m"]
    names += [f"angle_{sf.name}_rad" for sf, _, _ in subframes]
    return names, first


def _column_order(arms, subframes) -> list[str]:
    """The time series' columns, in their documented order."""
    names = ["time_s", "trunk_position_m", "trunk_speed_m_s", "command_speed_m_s",
             "trunk_x_m", "trunk_y_m", "trunk_angle_rad", "total_power_kW", "slipping"]
    for a in arms:
        if a.kind == "knife":
            names += [f"force_{a.name}_N", f"penetration_{a.name}_m"]
        else:
            names += [f"torque_{a.name}_Nm", f"power_{a.name}_kW", f"slip_{a.name}_m_s",
                      f"c_adh_{a.name}", f"traction_{a.name}_N", f"omega_{a.name}_rad_s"]
        names += [f"clamp_{a.name}_N", f"angle_{a.name}_rad"]
    return names + [f"angle_{sf.name}_rad" for sf, _, _ in subframes]


def _arm_views(arms, rec: StepRecorder, settings: Settings, R: float,
               first_column: dict[str, int]) -> list[ArmView]:
    index = rec.index
    rollers = [a for a in arms if a.kind == "roller"]
    views = []
    for a in arms:
        is_roller = a.kind == "roller"
        on_static = a.parent.body_type == pymunk.Body.STATIC
        pivot_world = tuple(a.parent.local_to_world(a.pivot_local)) if on_static else None
        parent = index.get(a.parent.id, -1) if pivot_world is None else -1
        floor = max(1.0, settings.lock_factor * max(_least_clamp(a.arm, R if is_roller
                                                                 else 0.0), 1.0))
        views.append(ArmView(
            a.name, a.kind, a.side, a.component, a.order, a.arm, index[a.body.id],
            index[a.roller.id if is_roller else a.body.id], parent, pivot_world,
            (a.pivot_local.x, a.pivot_local.y), (a.tip_local.x, a.tip_local.y), a.open_sign,
            floor, first_column[a.name], rollers.index(a) if is_roller else -1))
    return views


def _start_rollers(scene: Scene, rollers, knives, outline) -> list[float]:
    """Each roller's c_adh at the start, set as its contact's friction.

    At the nominal clamp and the local diameter under the roller.
    """
    s0, h, off, rad = outline
    c_adh = []
    for a in rollers:
        s = scene.start_s - a.arm.tip[0] + knives[0].arm.tip[0] if knives else scene.start_s
        c = scene.adhesion(2.0 * K.outline_at(s, s0, h, off, rad)[1],
                           scene.nominal_roller_clamp)
        if a.shape is not None:
            a.shape.friction = c
        c_adh.append(c)
    return c_adh


def _series(m1: float, m2: float) -> float:
    """Two masses in series (the reduced mass) [kg]."""
    return m1 * m2 / (m1 + m2)


def _circuit(scene: Scene) -> Circuit:
    """The rollers' oil supply at rest (:mod:`headopt.sim.core.hydraulics`).

    The compiled loop takes a circuit for every drive (one signature) but reads it only
    when the drive is hydraulic; for the others it is a neutral one.
    """
    return new_circuit(scene.hydraulic, len(scene.head.rollers))


def _grip_law(scene: Scene, settings: Settings, a, c_adh: float) -> GripLaw:
    """A roller's grip-law constants (:func:`headopt.sim.core.grip.grip_law`)."""
    arm = a.arm
    tip_mass = effective_tip_mass(arm.mass, arm.inertia, arm.pivot, arm.tip, a.roller.mass)
    return grip_law(scene.roller, tip_mass=tip_mass, trunk_mass=scene.trunk.mass,
                    roller_inertia=scene.head.drive.roller_inertia,
                    contact_radius=scene.roller_radius,
                    nominal_clamp=scene.nominal_roller_clamp, nominal_c_adh=c_adh,
                    normal_damping_ratio=settings.normal_damping_ratio,
                    tangential_damping_ratio=settings.tangential_damping_ratio,
                    stick_displacement=settings.stick_displacement)


class _KernelInputs(NamedTuple):
    """Everything :func:`headopt.sim.planar.step_loop.advance` takes, by name."""

    fp: np.ndarray
    config: np.ndarray
    state: np.ndarray
    window: np.ndarray
    cur: np.ndarray
    knives: np.ndarray
    rollers: np.ndarray
    branches: np.ndarray
    cutting: K.Cutting
    outline: K.Outline
    adhesion: K.Adhesion
    segments: K.Segments
    bodies: K.Bodies
    records: K.Records
    output: K.Output
    grip: K.Grip
    hyd: Circuit


def _config(scene, settings, stall_policy, rec, window, knives, n_col, n_steps_max,
            n_window) -> np.ndarray:
    V = scene.feed_speed
    policy = stall_policy is not None
    return new_record(
        K.CONFIG, dt=settings.dt, feed_speed=V, roller_radius=scene.roller_radius,
        accel=V / settings.ramp_time, slow_speed=settings.stall_speed_fraction * V,
        stall_time=settings.stall_time,
        slip_tol=max(settings.slip_speed_fraction * V, settings.slip_speed_floor),
        max_penetration=settings.max_penetration, max_angle=settings.max_trunk_angle,
        kinetic_limit=_kinetic_limit(scene), start_s=scene.start_s, end_s=scene.end_s,
        back_distance=stall_policy.back_distance if policy else 0.0,
        back_fraction=stall_policy.back_speed_fraction if policy else 0.0,
        window_margin=WINDOW_MARGIN, edge_radius=EDGE_RADIUS, cut_ramp=_CUT_RAMP,
        chunk=rec.chunk, steps_per_sample=settings.steps_per_sample,
        health_steps=max(1, int(round(_HEALTH_PERIOD / settings.dt))),
        tail_steps=rec.tail_steps,
        n_steps_max=n_steps_max, n_window=n_window, first_knife=0 if knives else -1,
        policy=policy, max_attempts=stall_policy.max_attempts if policy else 0,
        space=window.state["space"], trunk=window.state["trunk"], trunk_record=rec.i_trunk,
        n_bodies=rec.n, arbiter_floats=chipmunk.address(rec.af),
        arbiter_ints=chipmunk.address(rec.ai), arbiter_data=chipmunk.address(rec.adata),
        n_columns=n_col, grip=int(rec.grip), hydraulic=int(scene.drive == "hydraulic"),
        s_perp=scene.stress_perpendicular,
        trunk_cog_x=-scene.trunk.centre_of_mass[0], trunk_cog_y=scene.trunk.centre_of_mass[1],
        max_depth=float(scene.roller.spike_height) + settings.max_penetration,
        edge_zeta=settings.edge_damping_ratio, edge_v_reg=settings.edge_friction_speed,
        knife_mu=scene.head.knife_friction, ground_drag=scene.ground_drag,
        ground_v_reg=settings.edge_friction_speed, brake=int(scene.brake),
        mark_tolerance=scene.mark_tolerance)


def _kinetic_limit(scene: Scene) -> float:
    """Kinetic energy beyond which a run without input has blown up [J]."""
    return 50.0 * (0.5 * scene.trunk.mass * (2.0 * scene.feed_speed) ** 2 + 1e4)


def _cutting(scene: Scene, branches: list[_Branch], comps: list[str], knives: list[str]):
    """The branch records, the side lists and the cutting tables of the compiled loop.

    ``knives``: the knives' names in the loop's order. A cut carried over a bucking stop
    (:func:`headopt.sim.core.carry.carried_cuts`) starts with its knife in the branch: its
    penetration to seat, its deepest and its peak so far (step_loop's ``_seat``).
    """
    nb = len(branches)
    items = new_items(K.BRANCH, nb)
    carried = carried_cuts(scene.trunk)
    for b in branches:
        items[b.index] = (b.start, b.a_par, b.spec.diameter, 0.0, 0.0, math.nan, math.nan,
                          math.nan, 1.0 / math.tan(b.spec.insertion_angle), math.nan,
                          math.nan, 0, -1, 0)
        cut = carried.get(b.index)
        if cut is not None:
            item = items[b.index]
            item["carry"], item["p_max"] = cut["p_m"], cut["p_max_m"]
            item["peak"], item["knife"] = cut["peak_N"], knives.index(cut["knife"])
    by_side = np.zeros((2, max(nb, 1)), dtype=np.int64)
    n_by_side = np.zeros(2, dtype=np.int64)
    for q, side in enumerate((1.0, -1.0)):
        on_side = sorted((b for b in branches
                          if (b.spec.side > 0 if side > 0 else b.spec.side < 0)),
                         key=lambda b: b.start)
        n_by_side[q] = len(on_side)
        by_side[q, :n_by_side[q]] = [b.index for b in on_side]
    table_row = np.zeros((nb, max(len(comps), 1)), dtype=np.int64)
    rows, axes = [], []
    for b in branches:
        for c, comp in enumerate(comps):
            tab = scene.table(b.index, comp)
            table_row[b.index, c] = len(rows)
            rows.append(tab.values_array)
            axes.append(tab.axis_parallel)
    tables = np.array(rows, dtype=np.float64).reshape(len(rows), -1) if rows \
        else np.zeros((1, 2))
    return items, K.Cutting(by_side, n_by_side, tables,
                            np.array(axes or [1.0], dtype=np.float64), table_row)


def _kernel_inputs(scene, settings, stall_policy, built, rec, knives, rollers, c_adh,
                   branches, first_column, n_col) -> _KernelInputs:
    space, window = built["space"], built["window"]
    subframes = built["subframes"]
    _, off_g, r_g = built["outline"]
    k_sample = settings.steps_per_sample
    max_time = settings.max_time or (3.0 * (scene.end_s - scene.start_s) / scene.feed_speed
                                     + 5.0)
    n_steps_max = int(math.ceil(max_time / settings.dt))
    n_window = max(1, int(round(settings.stall_time / settings.dt)))  # steps
    config = _config(scene, settings, stall_policy, rec, window, knives, n_col, n_steps_max,
                     n_window)
    state = new_record(K.STATE, v_cmd=0.0, target=scene.feed_speed, s_upper=scene.start_s)
    rec.attach(state)
    comps = sorted({a.component for a in knives})
    knife_items = new_items(K.KNIFE, len(knives))
    for k, a in enumerate(knives):
        knife_items[k] = (a.side, a.tip_local.x, a.tip_local.y, 0.0, 0.0,
                          edge_stiffness(scene.knives[a.component], scene.stress_perpendicular),
                          _series(effective_tip_mass(a.arm.mass, a.arm.inertia, a.arm.pivot,
                                                     a.arm.tip, 0.0), scene.trunk.mass), -1.0,
                          0.0, math.nan, math.nan, math.nan, math.nan, math.nan,
                          rec.index[a.body.id],
                          chipmunk.address(a.body._body), 1, 0,
                          comps.index(a.component), 0 if a.side > 0 else 1, a.order,
                          first_column[a.name])
    roller_items = new_items(K.ROLLER, len(rollers))
    for j, a in enumerate(rollers):
        law = _grip_law(scene, settings, a, c_adh[j])
        roller_items[j] = (a.side, c_adh[j], law.tip_radius, law.normal_mass,
                           law.normal_damping_ratio, law.tangential_stiffness,
                           law.tangential_damping, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                           math.nan, math.nan, rec.index[a.roller.id],
                           chipmunk.address(a.shape._shape) if a.shape is not None else 0,
                           chipmunk.address(a.motor._constraint), a.roller.id,
                           first_column[a.name], chipmunk.address(a.roller._body),
                           chipmunk.address(a.body._body), rec.index[a.body.id])
    branch_items, cutting = _cutting(scene, branches, comps, [a.name for a in knives])
    adh = scene.adhesion
    adhesion = K.Adhesion(np.asarray(adh.diameters, dtype=np.float64),
                          np.asarray(adh.clamp_forces, dtype=np.float64),
                          np.ascontiguousarray(adh.values, dtype=np.float64))
    bodies = K.Bodies(np.array([rec.index[sb.id] for _, sb, _ in subframes], dtype=np.int64),
                      np.array([sp.damping for _, _, sp in subframes], dtype=np.float64),
                      np.array([chipmunk.address(b._body) for b in space.bodies],
                               dtype=np.int64),
                      _stops(settings, built["arms"], rec), rec.body_pointers)
    n_rows = n_steps_max // k_sample + 2
    output = K.Output(np.zeros((n_rows, n_col)),
                      np.full(n_window, scene.start_s),
                      new_items(K.SEVERED, len(branches) * _meetings(stall_policy) + 1),
                      np.zeros((n_rows, len(rollers) + 1, 2)))
    rec.knife_rows = [(rec.index[a.body.id], a.order) for a in knives]
    records = K.Records(rec.ends, rec.motor_j, rec.cut_f, rec.cut_p, rec.sample_k,
                        rec.roller_f, rec.knife_f, rec.contact, rec.hyd_power, rec.stop_t,
                        rec.states)
    table = grip_table(scene.roller, settings.drum_stiffness_factor)
    grip = K.Grip(table.diameters, table.area, table.volume,
                  np.array([table.h_step, table.drum_slope, table.spike_height]))
    outline = K.Outline(np.asarray(off_g, dtype=np.float64), np.asarray(r_g, dtype=np.float64))
    return _KernelInputs(window.fp, config, state, window.window, rec.last[0].copy(),
                         knife_items, roller_items, branch_items, cutting, outline, adhesion,
                         window.segments, bodies, records, output, grip, _circuit(scene))


def _stops(settings: Settings, arms, rec: StepRecorder) -> np.ndarray:
    """The arms' compliant stops (grip law; none with the rigid contacts' limit joints).

    Stiffness ``stop_stiffness`` at the tip about the pivot (k·L²), damping
    ``stop_damping_ratio`` on the arm's inertia about its pivot (its roller's with it).
    """
    if not rec.grip:
        return new_items(K.STOP, 0)
    items = new_items(K.STOP, len(arms))
    for j, a in enumerate(arms):
        L2 = (a.arm.tip[0] - a.arm.pivot[0]) ** 2 + (a.arm.tip[1] - a.arm.pivot[1]) ** 2
        k = settings.stop_stiffness * L2
        c = 2.0 * settings.stop_damping_ratio * math.sqrt(k * a.stop_inertia)
        dynamic = a.parent.body_type == pymunk.Body.DYNAMIC
        items[j] = (a.lo, a.hi, k, c, a.stop_inertia, math.nan, 0.0, rec.index[a.body.id],
                    chipmunk.address(a.body._body),
                    rec.index[a.parent.id] if dynamic else -1,
                    chipmunk.address(a.parent._body) if dynamic else 0)
    rec.stop_k[:] = items["k"]
    return items


class _Outcome(NamedTuple):
    reason: str  #: "delimbed", "stalled" or "time limit"
    failure: str | None
    stalled: bool
    branch_rows: dict  #: (branch index, meeting) -> its row in the event log
    stubs: dict  #: branch index -> the stub its cut left [m] (the branches cut)


def _in_progress(items: np.ndarray, knives, over: float = 0.0) -> list[dict[str, Any]]:
    """The cuts the run ended with a knife in (:func:`headopt.sim.core.carry.cut_in_progress`).

    A branch its knife is in and has neither cut through nor let pass; its penetration
    and the edge's lift at the last step (a carried cut not met yet: its own), taken back
    by ``over``, the last step's overshoot of the mark (``run_planar``): the edge was that
    much less deep when the feed reached the mark (its deepest point too, where the cut
    was deepening).
    """
    cuts = []
    for i, it in enumerate(items):
        if int(it["knife"]) >= 0 and not int(it["severed"]):
            p, p_max = float(it["p"]), float(it["p_max"])
            if it["carry"] == it["carry"]:
                p = float(it["carry"])
            elif over > 0.0:
                p, p_max = max(p - over, 0.0), (max(p_max - over, 0.0) if p_max <= p else p_max)
            cuts.append(cut_in_progress(i, knives[int(it["knife"])].name, p, p_max, float(
                it["lift"]) if it["lift"] == it["lift"] else 0.0, float(it["peak"])))
    return cuts


def _arbiter_deeper(rec: StepRecorder, limit: float) -> bool:
    """Whether a Chipmunk contact of the last step is deeper than ``limit``."""
    try:
        rec.penetrating_arm(limit)
    except ValueError:
        return False
    return True


def _failure_text(settings: Settings, cfg, st, rec: StepRecorder, t: float) -> str:
    why = int(st["failure"])
    if why == K.FAIL_NONFINITE:
        return f"numerical blow-up: non-finite trunk state at t = {t:.4f} s"
    if why == K.FAIL_ANGLE:
        return (f"numerical blow-up: trunk rotated {st['report_value']:.3f} rad (> "
                f"{settings.max_trunk_angle} rad) at t = {t:.4f} s")
    if why == K.FAIL_PENETRATION:
        max_pen = settings.max_penetration
        if rec.grip and float(cfg["max_depth"]) > 0 and not _arbiter_deeper(rec, max_pen):
            return (f"numerical blow-up: a roller's spikes penetrate the stem beyond "
                    f"{cfg['max_depth'] * 1e3:.0f} mm (spike height + {max_pen * 1e3:.0f} "
                    f"mm) at t = {t:.4f} s")
        name, dist = rec.penetrating_arm(max_pen)
        return (f"numerical blow-up: {name} penetrates the stem by "
                f"{-dist * 1e3:.1f} mm (> {max_pen * 1e3:.0f} mm) at t = {t:.4f} s")
    return (f"numerical blow-up: kinetic energy {st['report_value']:.3g} J grew "
            f"beyond {cfg['kinetic_limit']:.3g} J without input at t = {t:.4f} s")


def _log_stall(log: EventLog, ki: _KernelInputs, knives, branches, t: float) -> None:
    items = ki.branches
    engaged = [b for b in branches if items[b.index]["knife"] >= 0
               and not items[b.index]["severed"]]
    start = float(ki.state[0]["report_time"])
    if not engaged:  # a stem the rollers cannot move
        log.add("stall", "", -1, start, t, 0.0, math.nan, UNFED_STALL_TEXT, key=(t, 1, 0))
        return
    detail = ", ".join(f"branch {b.index} at p = {items[b.index]['p_max'] * 1e3:.0f}/"
                       f"{b.a_par * 1e3:.0f} mm" for b in engaged)
    log.add("stall", knives[int(items[engaged[0].index]["knife"])].name, engaged[0].index,
            start, t, max(float(items[b.index]["peak"]) for b in engaged), math.nan, detail,
            key=(t, 1, 0))


def _meetings(stall_policy: StallPolicy | None) -> int:
    """How many times a knife may meet a branch: once, and again on each re-attack."""
    return 1 + (stall_policy.max_attempts if stall_policy is not None else 0)


def _uncut_text(p_max: float, b, meeting: int, lift: float = math.nan,
                started: bool = True) -> str:
    """How far a branch left uncut was cut, and how far off the stem its knife was lifted.

    A branch let pass and below its knife again after a back-off whose next meeting never
    began (the feed ended first) says so; its reach is in the row of the meeting it passed.
    """
    if meeting > 0 and not started:
        return "not met again after passing: the feed ended before its next meeting"
    return reached_text(p_max, b.a_par, lift) + again_text(meeting)


def _log_ends(log: EventLog, row, arms, branches, branch_rows: dict, stubs: dict) -> None:
    """Log a branch's meeting with a knife as it ended: cut through or let pass."""
    bi, m = int(row["branch"]), int(row["meeting"])
    knife, start, end = arms[int(row["knife_order"])].name, float(row["start"]), \
        float(row["end"])
    if int(row["kind"]) == 1:
        stubs[bi] = float(row["stub"])
        detail = (f"diameter {branches[bi].spec.diameter * 1e3:.0f} mm"
                  + stub_text(float(row["stub"])) + again_text(m))
        kind = "branch"
    else:
        detail = _uncut_text(float(row["p_max"]), branches[bi], m, float(row["stub"]))
        kind = "branch_passed"
    # its energy is filled in from the books
    branch_rows[bi, m] = log.add(kind, knife, bi, start, end, float(row["peak"]), math.nan,
                                 detail, key=(end, 2, 0))


def _run_loop(ki: _KernelInputs, rec: StepRecorder, log: EventLog, arms, knives, branches,
              settings: Settings, stall_policy) -> _Outcome:
    """Run the compiled loop to its end.

    Reduces the records of each chunk and logs the severed branches and the stalls as
    the loop reports them.
    """
    cfg, st = ki.config[0], ki.state[0]
    dt = float(cfg["dt"])
    branch_rows, stubs = {}, {}
    n_ev = 0
    reason, failure, stalled = "time limit", None, False
    while True:
        code = step_loop.advance(*ki)
        severed = ki.output.severed
        for e in range(n_ev, int(st["n_events"])):
            _log_ends(log, severed[e], arms, branches, branch_rows, stubs)
        n_ev = int(st["n_events"])
        t = int(st["step"]) * dt
        if code == K.DONE_CHUNK:
            rec.reduce()
            continue
        if code == K.DONE_FAIL:
            failure = _failure_text(settings, cfg, st, rec, t)
            break
        if code == K.DONE_STALL:
            _log_stall(log, ki, knives, branches, t)
            if st["stall_final"]:
                reason, stalled = "stalled", True
                break
            log.add("backoff", "operator", -1, t, math.nan, math.nan, math.nan,
                    f"attempt {int(st['attempts'])} of {stall_policy.max_attempts}",
                    key=(t, 1, 1))
            continue
        if code == K.DONE_END:
            reason = "delimbed"
        break
    rec.reduce()
    return _Outcome(reason, failure, stalled, branch_rows, stubs)


def _log_episodes(log: EventLog, measures, views: list[ArmView], times: np.ndarray,
                  t_sample: float, t_end: float, settings: Settings) -> None:
    """The detectors' episodes of every arm: roller slip, over-centre locking, biting."""
    for a in views:
        rank = 3 * a.order
        if a.kind == "roller":
            slip = detectors.released(times, measures.slipping[a.name], t_sample,
                                      settings.slip_release_time, t_end,
                                      measures.slip[a.name])
            log.add_episodes("slip", a.name, slip, times, t_end, rank,
                             lambda p: f"peak slip speed {p:.3f} m/s")
        lock = detectors.held(times, measures.closing[a.name], t_sample, settings.lock_time,
                              t_end, measures.normal[a.name])
        log.add_episodes("locking", a.name, lock, times, t_end, rank + 1,
                         lambda p: f"normal force up to {p:.0f} N driven by the feed load")
        if a.kind != "roller":
            bite = detectors.flagged(times, measures.biting[a.name], t_end)
            log.add_episodes("biting", a.name, bite, times, t_end, rank + 2,
                             lambda p: "stem surface ahead steeper than the clearance angle")


def _frame(cols: dict[str, np.ndarray], names: list[str]) -> pd.DataFrame:
    """The time series as a DataFrame: float columns in one block, flags as bool."""
    n = len(cols[names[0]]) if names else 0
    if not n:
        return pd.DataFrame({k: [] for k in names})
    flags = [q for q, k in enumerate(names) if cols[k].dtype == np.bool_]
    block = np.empty((n, len(names)))
    for q, k in enumerate(names):
        block[:, q] = cols[k]
    ts = pd.DataFrame(block, columns=column_index(tuple(names)), copy=False)
    for q in flags:
        ts.isetitem(q, np.array(cols[names[q]], dtype=bool))
    return ts


def _cylinder_energy(arms) -> float:
    e = 0.0
    for a in arms:
        c = a.cyl
        pa = a.parent.local_to_world(c.anchor_a)
        pb = a.body.local_to_world(c.anchor_b)
        e += 0.5 * c.stiffness * (math.hypot(pb.x - pa.x, pb.y - pa.y) - c.rest_length) ** 2
    return e


def _spring_energy(subframes) -> float:
    return sum(0.5 * sp.stiffness * (sb.angle - sp.rest_angle) ** 2 for _, sb, sp in subframes)


def _potential_and_kinetic(space, arms, subframes) -> tuple[float, float, float]:
    """Kinetic energy, cylinders' and centring springs' potential energy [J]."""
    ke = 0.5 * sum(b.kinetic_energy for b in space.bodies)  # chipmunk omits the 1/2
    return ke, _cylinder_energy(arms), _spring_energy(subframes)


def _energy(rec: StepRecorder, start, end, damper_work: float) -> dict[str, float]:
    """The energy books of the run and their residual [J]."""
    books = rec.books
    (ke0, pe_cyl0, pe_spr0), (ke1, pe_cyl1, pe_spr1) = start, end
    w_motor, w_cut = books["motor"], books["cut"]
    w_loss = books["contact_roller"] + books["contact_knife"] + books["stops"]
    energy = {"motor_J": w_motor, "cylinders_J": pe_cyl0 - pe_cyl1, "cutting_J": w_cut,
              "contact_losses_J": w_loss, "roller_contact_losses_J": books["contact_roller"],
              "knife_contact_losses_J": books["contact_knife"],
              "stop_losses_J": books["stops"], "damper_losses_J": damper_work,
              "kinetic_change_J": ke1 - ke0, "spring_change_J": pe_spr1 - pe_spr0}
    if rec.grip:  # the grip law's contacts: the parts of their losses, the clamp's push
        energy["roller_damping_losses_J"] = books["grip_normal"]
        energy["roller_traction_losses_J"] = books["grip_tangential"]
        energy["knife_damping_losses_J"] = books["edge_normal"]
        energy["knife_friction_losses_J"] = books["edge_tangential"]
        energy["roller_clamp_push_J"] = books["push_roller"]
        energy["knife_clamp_push_J"] = books["push_knife"]
    energy["residual_J"] = (energy["motor_J"] + energy["cylinders_J"] - w_cut - w_loss
                            - damper_work - energy["kinetic_change_J"]
                            - energy["spring_change_J"])
    return energy


def _geometry(scene: Scene, built, arms) -> dict[str, Any]:
    return {"outline": built["outline"], "arms": [
        {"name": a.name, "kind": a.kind, "pivot": a.arm.pivot, "tip": a.arm.tip,
         "side": a.side, "station": a.arm.station} for a in arms],
        "roller_radius": scene.roller_radius, "saw": scene.head.saw,
        "placement": built["placement"],
        "subframes": [(sf.name, sf.hinge) for sf, _, _ in built["subframes"]]}


def _timeseries(ki: _KernelInputs, online_names, measures, arms, subframes) -> pd.DataFrame:
    n_s = int(ki.state[0]["n_samples"])
    cols = {name: ki.output.samples[:n_s, j] for j, name in enumerate(online_names)}
    cols.update(measures.columns)
    cols["total_power_kW"] = measures.total_power / 1e3
    cols["slipping"] = measures.slipping_any
    names = list(_column_order(arms, subframes))
    if int(ki.config[0]["hydraulic"]):  # after the arms' columns, as the reduced model's
        hyd = ki.output.hydraulic[:n_s]
        for j, a in enumerate(x for x in arms if x.kind == "roller"):
            p, q = hyd[:, j, 0], hyd[:, j, 1]
            cols[f"pressure_{a.name}_Pa"] = p
            cols[f"flow_{a.name}_m3_s"] = q
            cols[f"hydraulic_power_{a.name}_kW"] = p * q / 1e3
            names += [f"pressure_{a.name}_Pa", f"flow_{a.name}_m3_s",
                      f"hydraulic_power_{a.name}_kW"]
        cols["pump_pressure_Pa"], cols["pump_flow_m3_s"] = hyd[:, -1, 0], hyd[:, -1, 1]
        cols["total_hydraulic_power_kW"] = hyd[:, -1, 0] * hyd[:, -1, 1] / 1e3
        names += ["pump_pressure_Pa", "pump_flow_m3_s", "total_hydraulic_power_kW"]
    return _frame(cols, names)


def run_planar(scene: Scene, settings: Settings, stall_policy: StallPolicy | None,
               meta: dict[str, Any], roller_contact: str | None = None) -> SimulationResult:
    """Run the planar model on a resolved scene.

    Parameters
    ----------
    scene : Scene
    settings : Settings
    stall_policy : StallPolicy or None
    meta : dict
        Recorded into the result.
    roller_contact : {"grip", "rigid"} or None
        The rollers' and knife edges' contact: the compliant grip law
        (:mod:`headopt.sim.core.grip`), or Chipmunk's rigid collision with friction
        c_adh; None: ``settings.roller_contact`` (default "grip").

    Returns
    -------
    SimulationResult
        ``ok=False`` with the reason on a numerical blow-up; never raises for one.
    """
    settings = settings.for_model("planar")  # dt None: the planar model's default
    contact = settings.roller_contact if roller_contact is None else roller_contact
    if contact not in ROLLER_CONTACTS:
        raise UnknownNameError("roller_contact", contact, ROLLER_CONTACTS)
    grip = contact == "grip"
    built = build_space(scene, settings, grip)
    space, arms, subframes = built["space"], built["arms"], built["subframes"]
    s_g, off_g, r_g = built["outline"]
    outline = (float(s_g[0]), float(s_g[1] - s_g[0]), np.asarray(off_g, dtype=np.float64),
               np.asarray(r_g, dtype=np.float64))
    dt, R = settings.dt, scene.roller_radius
    knives = sorted((a for a in arms if a.kind == "knife"), key=lambda a: a.arm.tip[0])
    rollers = [a for a in arms if a.kind == "roller"]
    branches = _branches(scene, knives)
    online_names, first_column = _online_columns(arms, subframes)
    energy_start = _potential_and_kinetic(space, arms, subframes)
    c_adh = _start_rollers(scene, rollers, knives, outline)
    tail = response_time(scene.trunk.mass, sum(
        _grip_law(scene, settings, a, c).tangential_stiffness
        for a, c in zip(rollers, c_adh, strict=True)), scene.drive_lag)
    rec = StepRecorder(space, built["trunk"], arms, scene.head.drive.roller_inertia, dt,
                       len(branches), settings.steps_per_sample, _CHUNK, grip,
                       settings.ramp_time, scene.feed_speed, int(round(tail / dt)),
                       _meetings(stall_policy))
    views = _arm_views(arms, rec, settings, R, first_column)
    ki = _kernel_inputs(scene, settings, stall_policy, built, rec, knives, rollers, c_adh,
                        branches, first_column, len(online_names))
    log = EventLog()
    outcome = _run_loop(ki, rec, log, arms, knives, branches, settings, stall_policy)
    # ---- the measures of every sample and the detectors' episodes
    st = ki.state[0]
    n_s = int(st["n_samples"])
    online = ki.output.samples[:n_s]
    ms = MeasureSettings(dt, scene.head.drive.roller_inertia, R, scene.head.knife_friction,
                         max(settings.slip_speed_fraction * scene.feed_speed,
                             settings.slip_speed_floor),
                         settings.lock_factor, settings.bite_contact_gap,
                         settings.bite_lookahead,
                         {c: float(g.clearance_angle) for c, g in scene.knives.items()},
                         scene.trunk.length, EDGE_RADIUS)
    measures = measure_arms(rec.samples(), online, views, rec.i_trunk,
                            outline_lookup(*outline), ms)
    t_end = int(st["step"]) * dt
    t_sample = settings.steps_per_sample * dt
    _log_episodes(log, measures, views, online[:, 0], t_sample, t_end, settings)
    # ---- the branches' energies from the books, the branches not cut, the end
    items = ki.branches
    for (bi, m), row in outcome.branch_rows.items():
        log.set_energy(row, float(rec.meeting_energy[m, bi]))
    for b in branches:
        item = items[b.index]
        if item["severed"]:  # cut through, or let pass by a lifted knife: logged
            continue
        kb, m = int(item["knife"]), int(item["meeting"])
        log.add("branch_uncut", knives[kb].name if kb >= 0 else "", b.index,
                float(item["t_start"]), math.nan, float(item["peak"]),
                float(rec.meeting_energy[m, b.index]),
                _uncut_text(float(item["p_max"]), b, m,
                            started=item["t_start"] == item["t_start"]), key=(t_end, 4, 0))
    log.add("end", "run", -1, t_end, t_end, math.nan, math.nan, outcome.reason,
            key=(t_end, 5, 0))
    ts = _timeseries(ki, online_names, measures, arms, subframes)
    ev = log.table()  # chronological, as they happened
    # the log ends at its mark, not up to v·dt beyond it where its last step ended (a bucked
    # stem's next log was cut there, the overshoots adding up: docs/simulator.md)
    over = max(float(st["s_upper"]) - scene.end_s, 0.0)
    distance = max(float(st["s_upper"]) - over - scene.start_s, 0.0)
    meta = dict(meta)
    meta.update(stubs=[{"branch": bi, "stub_m": g} for bi, g in sorted(outcome.stubs.items())],
                cuts_in_progress=_in_progress(items, knives, over),
                end_reason=outcome.reason, stalled=outcome.stalled,
                attempts=int(st["attempts"]), roller_radius_m=R,
                nominal_roller_clamp_N=scene.nominal_roller_clamp)
    geometry = _geometry(scene, built, arms)
    if outcome.failure:
        res = failed_result(outcome.failure, meta, ts, ev)
        res.geometry = geometry
        return res
    energy = _energy(rec, energy_start, _potential_and_kinetic(space, arms, subframes),
                     float(st["damper_work"]))
    energy.update(hydraulic_books(ki.hyd if scene.drive == "hydraulic" else None,
                                  rec.books["motor"]))
    if scene.ground_drag > 0.0:  # the top and crown dragging on the ground
        energy["ground_drag_losses_J"] = float(st["ground_work"])
        energy["residual_J"] -= energy["ground_drag_losses_J"]
    n_cut = int(np.count_nonzero(items["severed"] == 1))
    pk = rec.peaks
    n_steps = int(st["step"])
    kpis = run_kpis(motor_work=rec.books["motor"], duration=t_end, distance=distance,
                    peaks=pk, slip_fraction=int(st["n_slip"]) / max(n_steps, 1),
                    stalls=int((ev["kind"] == "stall").sum()), n_branches=len(branches),
                    n_cut=n_cut)
    kpis.update(stub_kpis(list(outcome.stubs.values())))
    if scene.drive == "hydraulic":
        kpis.update(hydraulic_kpis(float(ki.hyd.books[B_PEAK]), pk,
                                   energy["hydraulic_input_J"], t_end))
    return SimulationResult(ok=True, failure_reason=None, kpis=kpis, timeseries=ts, events=ev,
                            energy=energy, meta=meta, geometry=geometry)
