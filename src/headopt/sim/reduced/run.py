"""Reduced one-degree-of-freedom axial model of feeding and delimbing.

The trunk is a mass moving along its axis (position ``X`` of the upper knives along
the stem, speed ``V``), driven by ``n`` identical rollers of inertia ``J`` and effective
radius ``R`` whose motors hold the commanded speed within their torque limit (the same
semantics as the planar model's :class:`pymunk.SimpleMotor`: the torque is whatever
makes the roller's speed reach the command in one step, clipped to the limit), or, with
the ``hydraulic`` drive, apply the torque of their oil circuit
(:mod:`headopt.sim.core.hydraulics`). Each roller grips the trunk through a stick spring
with its damping (the planar model's tangential grip law,
:func:`headopt.sim.core.grip.grip_law`, at the nominal clamp: k_t = c_adh·N0 / the
stick displacement), capped at the adhesion limit, beyond which it slides and the spring
is reset to the cap. That compliance is what makes the peaks converge in the time step:
a rigid grip under a speed loop turned every re-grip into an impulse / dt. Forces along the
axis: the cutting law of every branch in a knife (branches are cut by the first knife of
their side, as in the planar model when that knife is on the stem), Coulomb friction of
the knives ``μ Σ N_k`` with the quasi-static clamp ``N_k`` of each knife's linkage at the
local diameter, and the adhesion limit of each roller ``c_adh(d, N_r) N_r`` (feeding
law) beyond which it slips.

The arms' moments about their pivots, quasi-statically (:mod:`headopt.head.linkage`):

* a roller arm self-energises: the trunk's reaction on a pulling roller adds to its
  cylinder's closing moment, N_r = N0 + k·T (:func:`~headopt.head.linkage.
  static_traction_gains`), so its adhesion limit pulling is c_adh·N0 / (1 - c_adh·k),
  pushing back c_adh·N0 / (1 + c_adh·k) (:func:`_energised`);
* a knife arm is held shut by its cylinder only: the cutting force it holds on the stem
  is the one whose moment about the pivot balances the cylinder's (:func:`~headopt.head.
  linkage.static_cut_holds`, tabulated against the edge's height, :func:`hold_tables`).
  A cut whose force would exceed it lifts the knife up the branch until they balance,
  the penetration p = s - start - g·cot θ_b of the planar model
  (:func:`headopt.sim.core.cutting.lifted_penetration`); the knife closes back on the
  stem as the force falls; lifted beyond the branch's diameter (and 5 cm,
  :func:`headopt.sim.core.cutting.off_stem`) it lets the branch pass uncut
  (``branch_passed``), and a back-off that takes it below the branch's section meets the
  branch anew on the re-attack. The stub of a branch cut through is the lift as it
  went through (``meta["stubs"]``, the stub KPIs). A cutting knife's clamp on the stem,
  and its friction, ease by the cut's moment (0 lifted).

What it leaves out against the planar model: lateral and rotational motion of the
trunk (crook), the arms' inertia and compliance (the planar knife arm, 40 kg, opens
against its own inertia too, so it holds short cuts beyond the quasi-static hold: on oak
33 (ideal drive) its 5 passed branches peak at 29-61 kN, the reduced model's 8 at
27-38 kN; past the pose
where the cutting force's line meets the pivot only its momentum opens it farther), the
clamps' push along a tapered stem, and the compliance of the knives' contact (their
cutting force is continuous in the penetration, so it needs none).

Time stepping is semi-implicit Euler with a fixed step (the grip's displacement advances
with the mid-step slip speed, and its traction is the implicit mid-point rule's: spring
and damping at the mid-step slip speed, one linear solve through the roller's and the
trunk's step); the books (motor work, cutting work, friction losses, the
grip's losses and stored energy, kinetic energy) use the mid-step speeds so that they
close exactly in discrete time.

For speed (large Monte Carlo runs) the step loop is compiled with numba
(:mod:`headopt.sim.reduced.kernel`; ``Settings(compiled_reduced=False)`` runs the same
source in the interpreter). Each branch's cutting table is interpolated in the ellipse
angle, and the output columns that follow from the position (clamps, arm angles,
``c_adh``) are looked up from the quasi-static tables once at the end, for all samples
together.
"""

from __future__ import annotations

import functools
import math
import operator
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from headopt.sim.core import detectors
from headopt.sim.core.carry import carried_cuts, cut_in_progress
from headopt.sim.core.control import FULL_COMMAND_FRACTION
from headopt.sim.core.cutting import lifted_penetration
from headopt.sim.core.events import (
    UNFED_STALL_TEXT,
    ClosedRows,
    EventRows,
    again_text,
    closed_table,
    joined,
    reached_text,
    stub_text,
    taken,
)
from headopt.sim.core.grip import grip_law, response_time
from headopt.sim.core.hydraulics import B_PEAK, Circuit, hydraulic_books, new_circuit
from headopt.sim.core.records import interpreted, new_items, new_record
from headopt.sim.core.scene import SameObject, Scene
from headopt.sim.reduced.arms import (
    _HOLD_DY,
    FeedLimits,
    _feed_limits_many,
    feed_limits,
    hold_tables,
)
from headopt.sim.reduced.kernel import (
    CONFIG,
    CUT,
    END_BLOWUP,
    END_DELIMBED,
    END_STALLED,
    END_TIME_LIMIT,
    EV_BRANCH,
    EV_PASSED,
    EV_STALL,
    EVENT,
    FINAL,
    SAMPLE_ROWS,
    SLIP_MET,
    SLIP_ON,
    STALL_ROW,
    FeedTables,
    Outputs,
    interpreted_step_loop,
    step_loop,
)
from headopt.sim.result import (
    RunPeaks,
    SeriesBlocks,
    Settings,
    SimulationResult,
    StallPolicy,
    column_index,
    deferred,
    failed_result,
    hydraulic_kpis,
    run_kpis,
    series_frame,
    stub_kpis,
)

__all__ = ["run_reduced", "prepare_reduced", "finish_reduced", "PreparedRun", "table_pairs",
           "feed_limits", "FeedLimits", "feed_tables_together", "hold_tables"]


class _Cuts(NamedTuple):
    """The branches each cut by the first knife of their side, sorted by start."""

    items: np.ndarray  #: :data:`~headopt.sim.reduced.kernel.CUT` records
    tables: np.ndarray  #: their cutting tables, one row per cut [N]
    branch: list  #: each cut's branch index
    knife: list  #: each cut's knife (the head's arm)
    diameter_mm: list  #: each cut's branch diameter [mm]
    no_knife: list  #: the branches on a side without a knife (never cut)


def _first_knives(knives) -> dict:
    """The first knife of each side (by side): the one that cuts that side's branches."""
    first = {}
    for a in knives:
        first.setdefault(a.side, a)
    return first


def table_pairs(scene: Scene) -> list[tuple[int, str]]:
    """The (branch index, knife component) of every cutting table a run of ``scene`` uses.

    For :func:`headopt.sim.core.scene.prepare_tables_together` ahead of a batch.
    """
    first = _first_knives(scene.head.knives)
    return [(i, first[b.side].component) for i, b in enumerate(scene.trunk.branches)
            if b.side in first]


#: A branch's position, side, diameter and insertion angle (:func:`_cuts`).
_BRANCH_SPEC = operator.attrgetter("position", "side", "diameter", "insertion_angle")


def _cuts(scene: Scene, knives) -> _Cuts:
    first = _first_knives(knives)
    knife_index = {a.name: k for k, a in enumerate(knives)}
    b_all = scene.trunk.branches
    # position, side, diameter, insertion angle of each branch
    spec = np.array(list(map(_BRANCH_SPEC, b_all)), dtype=float).reshape(-1, 4)
    cut_index, no_knife, keys = [], [], []
    for i, b in enumerate(b_all):  # a branch on a side with a knife is cut by its first
        knife_of = first.get(b.side)
        if knife_of is None:
            no_knife.append(i)
        else:
            cut_index.append(i)
            keys.append((i, knife_of.component))
    scene.prepare_tables(keys)
    tabs = [scene.tables[key] for key in keys]
    # Φ// of each cut branch: its table's (branch_section_axes, the law's elementwise)
    a_par = np.array([t.axis_parallel for t in tabs], dtype=float)
    x0 = spec[cut_index, 0] - 0.5 * a_par - scene.start_s
    # a cut carried over a bucking stop: the knife's edge that far into it at the start
    # (X = 0) at its lift off the stem (the travel p + lift·cot θ_b, lifted_penetration's)
    carried = carried_cuts(scene.trunk)
    for c, i in enumerate(cut_index if carried else ()):
        if i in carried:
            x0[c] = -(carried[i]["p_m"] + carried[i]["lift_m"] / math.tan(spec[i, 3]))
    by_start = np.argsort(x0, kind="stable")  # a stable sort: ties in branch order
    order = by_start.tolist()
    branch = [cut_index[j] for j in order]
    knife = [first[b_all[i].side] for i in branch]
    items = new_items(CUT, len(branch))
    items["x0"] = x0[by_start]
    items["a_par"] = a_par[by_start]
    items["knife"] = [knife_index[k.name] for k in knife]
    at = np.asarray(branch, dtype=np.intp)
    items["diameter"] = spec[at, 2]
    items["cot"] = 1.0 / np.tan(spec[at, 3])
    items["t0"] = items["t1"] = items["stub"] = math.nan
    items["lift"] = 0.0
    for c, i in enumerate(branch if carried else ()):  # its deepest, its peak, its lift
        if i in carried:
            items["p_max"][c], items["peak"][c], items["lift"][c] = (
                carried[i]["p_max_m"], carried[i]["peak_N"], carried[i]["lift_m"])
    tables = (np.array([tabs[j].values_array for j in order]) if keys
              else np.zeros((0, 2)))
    return _Cuts(items, tables, branch, knife, (spec[at, 2] * 1e3).tolist(), no_knife)


@functools.lru_cache(maxsize=64)
def _nominal_c_adh(adhesion: SameObject, diameter: float, clamp: float) -> float:
    """c_adh of an adhesion table at a diameter [m] and clamp [N] (once per table)."""
    return float(adhesion.obj(diameter, clamp))


def _grip(scene: Scene, settings: Settings):
    """The rollers' stick spring at the nominal clamp on the reference diameter.

    It is the planar model's tangential grip law (:func:`headopt.sim.core.grip.grip_law`).
    """
    head = scene.head
    rarm = head.rollers[0]
    clamp0 = float(scene.nominal_roller_clamp)
    return grip_law(scene.roller, tip_mass=float(rarm.mass), trunk_mass=float(scene.trunk.mass),
                    roller_inertia=float(head.drive.roller_inertia),
                    contact_radius=float(scene.roller_radius), nominal_clamp=clamp0,
                    nominal_c_adh=_nominal_c_adh(SameObject(scene.adhesion),
                                                 float(head.reference_trunk_diameter), clamp0),
                    normal_damping_ratio=settings.normal_damping_ratio,
                    tangential_damping_ratio=settings.tangential_damping_ratio,
                    stick_displacement=settings.stick_displacement)


def _config(scene: Scene, settings: Settings, stall_policy: StallPolicy | None, h: float,
            n_steps_max: int, n_rollers: int, n_knives: int, grip) -> np.ndarray:
    V_feed = scene.feed_speed
    return new_record(
        CONFIG, dt=settings.dt, v_feed=V_feed, radius=scene.roller_radius,
        inertia=scene.head.drive.roller_inertia, mass=scene.trunk.mass,
        torque_max=scene.max_torque, accel=V_feed / settings.ramp_time,
        x_end=scene.end_s - scene.start_s,
        slip_tol=max(settings.slip_speed_fraction * V_feed, settings.slip_speed_floor),
        stall_dist=settings.stall_speed_fraction * V_feed * settings.stall_time,
        stall_time=settings.stall_time, stall_fraction=FULL_COMMAND_FRACTION,
        back_speed=-stall_policy.back_speed_fraction * V_feed if stall_policy else 0.0,
        back_distance=stall_policy.back_distance if stall_policy else 0.0,
        inv_h=1.0 / h, inv_dy=1.0 / _HOLD_DY, ramp_cut=1e-3, n_rollers=n_rollers,
        n_steps_max=n_steps_max, k_sample=settings.steps_per_sample,
        n_window=max(1, int(round(settings.stall_time / settings.dt))),
        ramp_time=settings.ramp_time,
        policy_max=-1 if stall_policy is None else int(stall_policy.max_attempts),
        n_knives=n_knives, hydraulic=scene.drive == "hydraulic",
        grip_stiffness=grip.tangential_stiffness, grip_damping=grip.tangential_damping,
        tail_steps=int(round(response_time(scene.trunk.mass,
                                           n_rollers * grip.tangential_stiffness,
                                           scene.drive_lag)
                             / settings.dt)),
        ground_drag=scene.ground_drag, brake=scene.brake, knife_mu=scene.head.knife_friction,
        mark_tolerance=scene.mark_tolerance)


#: The kernel's event kinds by name (any other kind is an operator's back-off).
_KIND_NAMES = {EV_BRANCH: "branch", EV_PASSED: "branch_passed", EV_STALL: "stall"}


def _stall_detail(cuts: _Cuts, stall_rows: np.ndarray, e: int) -> str:
    """The cuts engaged at the stall logged as row ``e``, with their depths."""
    mine = stall_rows[stall_rows["event"] == e]
    if not len(mine):
        return UNFED_STALL_TEXT
    return ", ".join(f"branch {cuts.branch[c]} at p = {p * 1e3:.0f}/"
                     f"{cuts.items['a_par'][c] * 1e3:.0f} mm"
                     for c, p in zip(mine["cut"].tolist(), mine["depth"].tolist(),
                                     strict=True))


def _kernel_rows(cuts: _Cuts, rows: np.ndarray, stall_rows: np.ndarray, policy_max: int
                 ) -> EventRows:
    """The kernel's event log as event rows, in the order it logged them.

    Its times, peaks and energies are the columns as they are (the kernel logs NaN where
    a kind has none); the text and the branch follow from the kind and the index.
    """
    kinds, index = rows["kind"].tolist(), rows["index"].tolist()
    n = len(kinds)
    subject, branch, detail = ["operator"] * n, [-1] * n, [""] * n
    met: dict[int, int] = {}  # each cut's meetings with its knife so far (a passed one again)
    for e, (kind, i) in enumerate(zip(kinds, index, strict=True)):
        if kind == EV_BRANCH:
            subject[e], branch[e] = cuts.knife[i].name, cuts.branch[i]
            lift = float(rows["lift"][e])
            detail[e] = (f"diameter {cuts.diameter_mm[i]:.0f} mm" + stub_text(lift)
                         + again_text(met.get(i, 0)))
            met[i] = met.get(i, 0) + 1
        elif kind == EV_PASSED:
            subject[e], branch[e] = cuts.knife[i].name, cuts.branch[i]
            detail[e] = reached_text(float(rows["depth"][e]),
                                     float(cuts.items["a_par"][i]), float(rows["lift"][e])
                                     ) + again_text(met.get(i, 0))
            met[i] = met.get(i, 0) + 1
        elif kind == EV_STALL:
            if i >= 0:
                subject[e], branch[e] = cuts.knife[i].name, cuts.branch[i]
            else:
                subject[e] = ""
            detail[e] = _stall_detail(cuts, stall_rows, e)
        else:
            detail[e] = f"attempt {i} of {policy_max}"
    return EventRows([_KIND_NAMES.get(k, "backoff") for k in kinds], subject,
                     np.array(branch, dtype=np.int64), rows["t0"], rows["t1"], rows["peak"],
                     rows["energy"], detail)


def _slip_rows(out: Outputs, steps: int, dt: float) -> tuple[EventRows, np.ndarray]:
    """The rollers' slip episodes, a mode of the integrator recorded per step.

    With each the step that ended it (-1: still slipping at the end).
    """
    episodes = detectors.modes(out.slip_mode[:steps], dt, steps * dt, out.slip_speed[:steps],
                               on=SLIP_ON, left=SLIP_MET)
    n = len(episodes)
    nan = np.full(n, math.nan)
    return EventRows(["slip"] * n, ["rollers"] * n, np.full(n, -1, dtype=np.int64),
                     episodes.start, episodes.end, nan, nan,
                     [f"peak slip speed {p:.3f} m/s" for p in episodes.peak.tolist()]
                     ), episodes.closed_at


def _found_order(log_steps: np.ndarray, slip_closed: np.ndarray) -> np.ndarray:
    """The order of the kernel's rows and the slip episodes, joined.

    A kernel row goes by the step it happened in, a slip episode by the step that ended
    it, before that step's other rows; an episode still open goes after them all; ties
    in the order of the kernel's log, then of the episodes. (The closing rows come after
    them all: :func:`_event_rows`.)
    """
    n_log = log_steps.shape[0]
    closed = slip_closed >= 0
    step = np.concatenate((log_steps, np.where(closed, slip_closed, math.inf)))
    after = np.concatenate((np.ones(n_log), np.where(closed, 0.0, 1.0)))
    n = step.shape[0]
    return np.lexsort((np.arange(n), after, step))


def _closing_rows(cuts: _Cuts, t_end: float, done_reason: str) -> EventRows:
    """The rows after everything the loop logged: the branches left uncut, the end."""
    items = cuts.items
    left = np.flatnonzero(~items["severed"])
    uncut = items[left]
    c_uncut = left.tolist()
    t0 = uncut["t0"].tolist()
    p_m, a_m = (uncut[k].tolist() for k in ("p_max", "a_par"))
    n_none = len(cuts.no_knife)
    nan, nan_n = [math.nan], [math.nan] * n_none
    return EventRows(
        ["branch_uncut"] * (len(t0) + n_none) + ["end"],
        [cuts.knife[c].name if s == s else "" for c, s in zip(c_uncut, t0, strict=True)]
        + [""] * n_none + ["run"],
        np.array([cuts.branch[c] for c in c_uncut] + cuts.no_knife + [-1], dtype=np.int64),
        np.array(t0 + nan_n + [t_end]), np.array(nan * len(t0) + nan_n + [t_end]),
        np.array(uncut["peak"].tolist() + [0.0] * n_none + nan),
        np.array(uncut["energy"].tolist() + [0.0] * n_none + nan),
        [reached_text(p, a) for p, a in zip(p_m, a_m, strict=True)]
        + ["no knife on its side"] * n_none + [done_reason])


class _FeedTables(NamedTuple):
    """The quasi-static tables along the feed X (spacing ``h``)."""

    h: float
    pose_rows: np.ndarray  #: each arm's clamp, then its angle, per station (head order)
    cadh: np.ndarray  #: the rollers' c_adh
    friction: np.ndarray  #: the knives' friction [N]
    adhesion: np.ndarray  #: the adhesion limit per roller [N]
    adhesion_forward: np.ndarray  #: the same, self-energised, pulling (:func:`_energised`)
    adhesion_back: np.ndarray  #: the same, pushing back [N]
    knife_radius: np.ndarray  #: the stem's radius under each knife (knives x stations) [m]
    hold: np.ndarray  #: each knife's hold against its edge's height (:func:`hold_tables`)
    knife_clamp: np.ndarray  #: each knife's clamp on the stem (knives x stations) [N]


#: The spacing of the feed tables along X [m].
_FEED_STEP = 0.02


def feed_tables_together(scenes: list[Scene]) -> list[_FeedTables]:
    """The feed tables of many scenes (:func:`prepare_reduced`'s ``feed``), made together.

    Each scene's tables are the ones :func:`prepare_reduced` makes for it alone
    (:func:`_feed_limits_many`).
    """
    h = _FEED_STEP
    grids = [np.arange(0.0, scene.end_s - scene.start_s + 0.5, h) for scene in scenes]
    limits = _feed_limits_many(scenes, [scene.start_s + x for scene, x in
                                        zip(scenes, grids, strict=True)])
    out = []
    for scene, lim in zip(scenes, limits, strict=True):
        pose_rows = np.array([v for a in scene.head.arms for v in lim.poses[a.name][:2]])
        radius = np.array([0.5 * lim.poses[a.name][2] for a in scene.head.knives]).reshape(
            len(scene.head.knives), -1)
        clamp = np.array([lim.poses[a.name][0] for a in scene.head.knives]).reshape(
            len(scene.head.knives), -1)
        out.append(_FeedTables(h, pose_rows, lim.adhesion_coefficient, lim.friction,
                               lim.adhesion, lim.adhesion_forward, lim.adhesion_back, radius,
                               hold_tables(scene.head), clamp))
    return out


class _KernelRun(NamedTuple):
    """What the step loop filled: its final state, outputs and logs."""

    final: dict  #: the :data:`~headopt.sim.reduced.kernel.FINAL` record's fields
    out: Outputs
    log_rows: np.ndarray  #: the event log's rows in use
    stall_rows: np.ndarray
    policy_max: int
    grip_stiffness: float  #: the rollers' stick spring [N/m] (:func:`_grip`)
    circuit: Circuit  #: the rollers' oil supply after the run (its state and books)


class PreparedRun(NamedTuple):
    """One run set up for the step loop: its tables, cuts and the loop's buffers.

    ``args`` are the step loop's arguments in its order
    (:func:`headopt.sim.reduced.kernel.step_loop`); :func:`finish_reduced` reads what
    the loop filled in them.
    """

    scene: Scene
    settings: Settings
    tables: _FeedTables
    cuts: _Cuts
    args: tuple
    policy_max: int
    grip_stiffness: float


def prepare_reduced(scene: Scene, settings: Settings, stall_policy: StallPolicy | None,
                    feed: _FeedTables | None = None) -> PreparedRun:
    """The reduced model's set-up of a run on a resolved scene, the step loop not run.

    ``feed``: the scene's feed tables if made already (:func:`feed_tables_together`).
    """
    knives, rollers = scene.head.knives, scene.head.rollers
    n_rollers, n_k = len(rollers), len(knives)
    tables = feed_tables_together([scene])[0] if feed is None else feed
    cuts = _cuts(scene, knives)  # branches: cut by the first knife of their side
    dt = settings.dt
    max_time = settings.max_time or (3.0 * (scene.end_s - scene.start_s) / scene.feed_speed
                                     + 5.0)
    n_steps_max = int(math.ceil(max_time / dt))
    n_cuts = len(cuts.branch)
    grip = _grip(scene, settings)
    config = _config(scene, settings, stall_policy, tables.h, n_steps_max, n_rollers, n_k,
                     grip)
    policy_max = int(config[0]["policy_max"])
    ns_max = n_steps_max // settings.steps_per_sample + 1
    # the log's rows: a branch once, when it is severed; at most policy_max + 1 stalls
    # (each but the last followed by a back-off); slip goes to ``out.slip_mode``
    n_ev_max = n_cuts + 2 * max(policy_max, 0) + 4
    n_st_max = max(n_cuts, 1) * (max(policy_max, 0) + 2)
    out = Outputs(np.empty((SAMPLE_ROWS, ns_max)), np.empty((n_k, ns_max)),
                  np.empty((n_k, ns_max)), np.empty(n_steps_max, dtype=np.int8),
                  np.empty(n_steps_max))
    feed = FeedTables(np.ascontiguousarray(tables.friction, dtype=float),
                      np.ascontiguousarray(tables.adhesion_forward, dtype=float),
                      np.ascontiguousarray(tables.adhesion_back, dtype=float),
                      np.ascontiguousarray(tables.knife_radius, dtype=float),
                      np.ascontiguousarray(tables.hold, dtype=float),
                      np.ascontiguousarray(tables.knife_clamp, dtype=float))
    log_rows = new_items(EVENT, n_ev_max, zeroed=False)
    stall_rows = new_items(STALL_ROW, n_st_max, zeroed=False)
    final = new_record(FINAL)
    hyd = new_circuit(scene.hydraulic, n_rollers)  # a neutral one (not read) for other drives
    return PreparedRun(scene, settings, tables, cuts,
                       (config, hyd, feed, cuts.items, cuts.tables, out, log_rows, stall_rows,
                        final), policy_max, grip.tangential_stiffness)


def _run_kernel(prepared: PreparedRun) -> None:
    """The step loop on one prepared run (compiled; the same source interpreted on request)."""
    if prepared.settings.compiled_reduced:
        step_loop(*prepared.args)
        return
    config, hyd, feed, items, cut_tables, out, log_rows, stall_rows, final = prepared.args
    records = (config, items, log_rows, stall_rows, final)
    config, items, log_rows, stall_rows, final = (interpreted(r) for r in records)
    interpreted_step_loop()(config, hyd._replace(params=interpreted(hyd.params)), feed,
                            items, cut_tables, out, log_rows, stall_rows, final)


def _kernel_run(prepared: PreparedRun) -> _KernelRun:
    """What the step loop left in a prepared run's buffers."""
    _, hyd, _, _, _, out, log_rows, stall_rows, final = prepared.args
    fin = dict(zip(FINAL.names, final[0].item(), strict=True))  # Python numbers, by name
    return _KernelRun(fin, out, log_rows[:int(fin["n_events"])],
                      stall_rows[:int(fin["n_stall_rows"])], prepared.policy_max,
                      prepared.grip_stiffness, hyd)


def _event_rows(cuts: _Cuts, run: _KernelRun, done_reason: str, dt: float) -> ClosedRows:
    """The event table's rows, in the order things happened (the closing rows when asked).

    The rows the loop logged and the slip episodes by the step they were found in
    (:func:`_found_order`), then the branches left uncut and the end
    (:func:`_closing_rows`, made when read: a bucked stem's join reads them from its
    last log only).
    """
    steps = int(run.final["steps"])
    log = _kernel_rows(cuts, run.log_rows, run.stall_rows, run.policy_max)
    slip, slip_closed = _slip_rows(run.out, steps, dt)
    # no slip episode (most logs): the loop's rows alone (their arrays read, never written)
    rows = joined([log, slip]) if len(slip_closed) else log
    if len(slip_closed):  # the loop logs its rows in order: only a slip episode moves
        order = _found_order(run.log_rows["step"], slip_closed)
        if not (order == np.arange(len(order))).all():  # one found before a row
            rows = taken(rows, order)
    return ClosedRows(rows, functools.partial(_closing_rows, cuts, steps * dt, done_reason))


def _in_progress(cuts: _Cuts, x_end: float) -> list[dict[str, Any]]:
    """The cuts the run ended with a knife in (:func:`headopt.sim.core.carry.cut_in_progress`).

    Met and not severed, at the penetration of the feed's end ``x_end`` with its knife's
    lift off the stem there (:func:`headopt.sim.core.cutting.lifted_penetration`).
    """
    items = cuts.items
    live = np.flatnonzero((items["t0"] == items["t0"]) & ~items["severed"]
                          & (items["x0"] < x_end)).tolist()
    return [cut_in_progress(cuts.branch[c], cuts.knife[c].name,
                            lifted_penetration(x_end - float(items["x0"][c]),
                                               float(items["lift"][c]), float(items["cot"][c])),
                            float(items["p_max"][c]), float(items["lift"][c]),
                            float(items["peak"][c]))
            for c in live]


def _energy(scene: Scene, n: int, fin, grip_stiffness: float,
            circuit: Circuit) -> dict[str, float]:
    """The books of the run [J] (they close exactly in discrete time); ``n`` rollers."""
    J = scene.head.drive.roller_inertia
    V, w = float(fin["V"]), float(fin["omega"])
    w_motor, w_cut = float(fin["motor_J"]), float(fin["cut_J"])
    w_fric, w_slip = float(fin["friction_J"]), float(fin["slip_J"])
    w_ground = float(fin["ground_J"])
    ke = 0.5 * scene.trunk.mass * V**2 + 0.5 * n * J * w**2
    spring = 0.5 * n * grip_stiffness * float(fin["delta"]) ** 2
    energy = {"motor_J": w_motor, "cylinders_J": 0.0, "cutting_J": w_cut,
              "contact_losses_J": w_fric + w_slip, "knife_friction_J": w_fric,
              "slip_losses_J": w_slip, "damper_losses_J": 0.0, "kinetic_change_J": ke,
              "spring_change_J": spring}
    if scene.ground_drag > 0.0:  # the top and crown dragging on the ground
        energy["ground_drag_losses_J"] = w_ground
    energy["residual_J"] = w_motor - w_cut - w_fric - w_slip - w_ground - ke - spring
    energy.update(hydraulic_books(circuit if scene.drive == "hydraulic" else None, w_motor))
    return energy


def run_reduced(scene: Scene, settings: Settings, stall_policy: StallPolicy | None,
                meta: dict[str, Any]) -> SimulationResult:
    """Run the reduced axial model on a resolved scene.

    Parameters
    ----------
    scene : Scene
    settings : Settings
    stall_policy : StallPolicy or None
    meta : dict

    Returns
    -------
    SimulationResult
    """
    prepared = prepare_reduced(scene, settings, stall_policy)
    _run_kernel(prepared)
    return finish_reduced(prepared, meta)


def finish_reduced(prepared: PreparedRun, meta: dict[str, Any]) -> SimulationResult:
    """The result of a prepared run whose step loop has run (:func:`prepare_reduced`)."""
    scene, settings = prepared.scene, prepared.settings
    head, trunk = scene.head, scene.trunk
    dt = settings.dt
    R = scene.roller_radius
    knives = head.knives
    n = len(head.rollers)
    tables, cuts = prepared.tables, prepared.cuts
    run = _kernel_run(prepared)
    fin = run.final
    end_code = int(fin["end_code"])
    if end_code == END_BLOWUP:
        return failed_result("numerical blow-up: non-finite state at t = "
                             f"{float(fin['blowup_time']):.4f} s", meta)
    done_reason = {END_TIME_LIMIT: "time limit", END_DELIMBED: "delimbed",
                   END_STALLED: "stalled"}[end_code]
    ev = _event_rows(cuts, run, done_reason, dt)
    ns = int(fin["n_samples"])
    t_end = int(fin["steps"]) * dt
    x_butt0 = scene.start_s + knives[0].tip[0]  # butt x with the upper knives at start
    samples = run.out.samples
    ts = _series_blocks(head, tables.pose_rows, tables.cadh, tables.h, n, x_butt0,
                        samples[:, :ns], run.out.knife_force[:, :ns],
                        run.out.knife_depth[:, :ns], scene.drive == "hydraulic")
    meta = dict(meta)
    meta.update(end_reason=done_reason, stalled=end_code == END_STALLED,
                attempts=int(fin["attempts"]), roller_radius_m=R,
                cuts_in_progress=_in_progress(cuts, float(fin["X"])),
                nominal_roller_clamp_N=scene.nominal_roller_clamp)
    n_stalls = int(np.count_nonzero(run.log_rows["kind"] == EV_STALL))
    energy = _energy(scene, n, fin, run.grip_stiffness, run.circuit)
    peaks = RunPeaks(*(float(fin[k]) for k in (
        "peak_torque", "peak_power", "peak_hydraulic_power", "startup_peak_torque",
        "startup_peak_power", "startup_peak_hydraulic_power")))
    kpis = run_kpis(motor_work=float(fin["motor_J"]), duration=t_end,
                    distance=max(float(fin["X"]), 0.0), peaks=peaks,
                    slip_fraction=int(fin["n_slip"]) / max(int(fin["steps"]), 1),
                    stalls=n_stalls, n_branches=len(trunk.branches),
                    n_cut=int(np.count_nonzero(cuts.items["severed"] & ~cuts.items["passed"])))
    cut_through = np.flatnonzero(cuts.items["severed"] & ~cuts.items["passed"])
    stubs = sorted((cuts.branch[c], float(g)) for c, g in
                   zip(cut_through.tolist(), cuts.items["stub"][cut_through].tolist(),
                       strict=True))
    meta["stubs"] = [{"branch": b, "stub_m": g} for b, g in stubs]
    kpis.update(stub_kpis([g for _, g in stubs]))
    if scene.drive == "hydraulic":
        kpis.update(hydraulic_kpis(float(run.circuit.books[B_PEAK]), peaks,
                                   energy["hydraulic_input_J"], t_end))
    geometry = {"outline": (trunk.s, trunk.offset, trunk.radius), "arms": [
        {"name": a.name, "kind": a.kind, "pivot": a.pivot, "tip": a.tip, "side": a.side,
         "station": a.station} for a in head.arms], "roller_radius": R, "saw": head.saw,
        "placement": ((x_butt0, 0.0), 0.0), "subframes": []}
    # the tables are made when read (a bucked stem's join reads their sources instead)
    return SimulationResult(ok=True, failure_reason=None, kpis=kpis,
                            timeseries=deferred(ts, series_frame),
                            events=deferred(ev, closed_table), energy=energy, meta=meta,
                            geometry=geometry)


#: Rows of :func:`_series_blocks`'s source stack after the sample rows: the derived ones.
_BUTT_X, _ZERO, _TOTAL_KW, _ROLLER_KW, _CADH, _HYD_KW, _TOTAL_HYD_KW = range(
    SAMPLE_ROWS, SAMPLE_ROWS + 7)
#: The time series' column of the slip flags (its only non-float column).
_SLIPPING = 8


class _Layout(NamedTuple):
    """The time series' columns for a head's arms, and each one's row of the sources.

    The sources are stacked as: the sample rows, the derived rows (``_BUTT_X`` ...), the
    knives' forces, their penetrations, then each arm's clamp and angle (in the head's
    order).
    """

    columns: pd.Index
    source: np.ndarray  #: each column's source row (the slip flags' column: zeros)
    float_source: np.ndarray  #: the float columns' source rows
    float_places: np.ndarray  #: the float columns' positions


@functools.lru_cache(maxsize=64)
def _layout(arms: tuple[tuple[str, str], ...], knives: tuple[str, ...],
            hydraulic: bool) -> _Layout:
    """The :class:`_Layout` of the arms' (kind, name), in the head's order.

    ``knives`` names the knife arms in the kernel's order (``head.knives``, feed order),
    which is the order of its force and penetration rows.
    """
    n_k = len(knives)
    force0 = SAMPLE_ROWS + 7
    pen0, pose0 = force0 + n_k, force0 + 2 * n_k
    names = ["time_s", "trunk_position_m", "trunk_speed_m_s", "command_speed_m_s",
             "trunk_x_m", "trunk_y_m", "trunk_angle_rad", "total_power_kW", "slipping"]
    source = [0, 1, 2, 3, _BUTT_X, _ZERO, _ZERO, _TOTAL_KW, _ZERO]
    for j, (kind, name) in enumerate(arms):
        if kind == "knife":
            k = knives.index(name)
            names += [f"force_{name}_N", f"penetration_{name}_m"]
            source += [force0 + k, pen0 + k]
        else:
            names += [f"torque_{name}_Nm", f"power_{name}_kW", f"slip_{name}_m_s",
                      f"c_adh_{name}", f"traction_{name}_N", f"omega_{name}_rad_s"]
            source += [4, _ROLLER_KW, 6, _CADH, 7, 5]
        names += [f"clamp_{name}_N", f"angle_{name}_rad"]
        source += [pose0 + 2 * j, pose0 + 2 * j + 1]
    if hydraulic:
        for kind, name in arms:
            if kind == "roller":
                names += [f"pressure_{name}_Pa", f"flow_{name}_m3_s",
                          f"hydraulic_power_{name}_kW"]
                source += [9, 10, _HYD_KW]
        names += ["pump_pressure_Pa", "pump_flow_m3_s", "total_hydraulic_power_kW"]
        source += [11, 12, _TOTAL_HYD_KW]
    places = np.array([c for c in range(len(names)) if c != _SLIPPING], dtype=np.intp)
    source_a = np.array(source, dtype=np.intp)
    return _Layout(column_index(tuple(names)), source_a, source_a[places], places)


@functools.lru_cache(maxsize=64)
def _head_layout(head: SameObject, hydraulic: bool) -> _Layout:
    """The :func:`_layout` of a head's arms (looked up once per head)."""
    return _layout(tuple((a.kind, a.name) for a in head.obj.arms),
                   tuple(a.name for a in head.obj.knives), hydraulic)


def _series_blocks(head, pose_rows, cadh_grid, h, n, x_butt0, samples, force_k, pen_k,
                   hydraulic=False) -> SeriesBlocks:
    """The sampled state as the documented columns (position-derived ones looked up).

    ``pose_rows``: each arm's clamp and angle along the feed
    (:func:`feed_tables_together`). The float columns go into one block (one
    allocation), the slip flags into their own
    (:func:`headopt.sim.result.series_frame` makes the frame). With the hydraulic drive,
    each roller motor's pressure difference, displacement flow and hydraulic power
    (Δp·q_m·ω), then the pump's pressure, flow and power (the circuit's input) follow.
    """
    layout = _head_layout(SameObject(head), hydraulic)
    x = samples[1]
    ix = np.minimum(np.maximum(np.round(x / h).astype(int), 0), len(cadh_grid) - 1)
    power = samples[4] * samples[5] / 1e3
    derived = np.array([x_butt0 + x, np.zeros(x.size), n * power, power, cadh_grid[ix],
                        samples[9] * samples[10] / 1e3, samples[11] * samples[12] / 1e3])
    sources = np.concatenate((samples, derived, force_k, pen_k, pose_rows[:, ix]))
    slipping = samples[8] > 0.5
    return SeriesBlocks(layout.columns, sources[layout.float_source], layout.float_places,
                        slipping[None, :], _SLIPPING_PLACE)


_SLIPPING_PLACE = np.array([_SLIPPING], dtype=np.intp)
