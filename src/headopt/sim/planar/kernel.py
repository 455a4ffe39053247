"""The planar model's compiled loop: its records, geometry and per-sample work.

:func:`headopt.sim.planar.run.run_planar` sets up the space, the recorder and the arrays
below, then calls :func:`headopt.sim.planar.step_loop.advance`, which steps the space and
runs everything that feeds back into the run step by step, without Python in between,
so that no result depends on the rate of the output samples:

* per step (:mod:`headopt.sim.planar.step_loop`): the slew-limited speed command and the
  motors' rates; the cutting law at each armed knife edge; the grip law's contacts;
  Chipmunk's step; the records of bodies and contacts for the energy books;
* per step, after it (:mod:`headopt.sim.planar.detect`): the rigid contacts' c_adh from
  their clamp and the local diameter, the knives' stations and arming (here), the
  outline window, the slip count, the stall monitor and the operator policy's state;
  every ``health_steps`` steps (a fixed period of simulated time) the health checks
  (finite state, trunk rotation, penetration, kinetic energy);
* per output sample (here, :func:`_write_sample`): the online columns of the time series.

It returns to Python when the records of a chunk are full (to be reduced to the books),
on a stall (to report it), on a failure, at the end of the feed and at the time limit.
The arithmetic is that of the former Python loop, with Chipmunk's own transforms for
``cpBodyLocalToWorld`` / ``cpBodyWorldToLocal`` / ``cpBodyGetRotation`` computed from the
recorded angle and position (bit-identical: checked in the tests), so a run gives the
same numbers to the last bit.

The loop's scalars are named records (:mod:`headopt.sim.core.records`): the run's
configuration (:data:`CONFIG`), its changing state (:data:`STATE`) and the outline
window's bounds (:data:`WINDOW`); knives, rollers, branches and the cutting records are
arrays of records; the variable-length arrays travel in the named tuples below. All are
built by :mod:`headopt.sim.planar.run` (``run_planar``).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import carray, njit

from headopt.sim.core.adhesion import adhesion_at as _adhesion
from headopt.sim.core.adhesion import locate as _locate
from headopt.sim.core.records import record_type
from headopt.sim.planar import chipmunk as C

__all__ = ["window_update", "window_bounds", "free_segments", "split_cut_work", "local_to_world",
           "geom_many", "outline_at", "outline_slope_at", "contact_records", "world_to_local",
           "CONFIG", "STATE", "WINDOW", "KNIFE", "ROLLER", "STOP", "BRANCH", "CUT_FORCE",
           "CUT_SHARE",
           "SEVERED", "Outline", "Adhesion", "Cutting", "Segments", "Bodies", "Records", "Grip",
           "Output"]

# ---- function pointers (fp)
FP_STEP, FP_GET_ANGLE, FP_EACH_ARB, FP_GET_IMPULSE, FP_SET_RATE, FP_APPLY_FORCE, \
    FP_SET_FRICTION, FP_KINETIC, FP_ADD_SHAPE, FP_REMOVE_SHAPE, FP_SEGMENT_NEW, \
    FP_SET_FILTER, FP_SET_NEIGHBORS, FP_GET_POSITION, FP_ARB_FN, FP_SHAPE_SPACE, \
    FP_SHAPE_FREE, FP_SET_TORQUE, FP_GET_VELOCITY, FP_GET_ANGULAR_VELOCITY = range(20)
N_FP = 20
#: The body getters are the four calls of pymunk's batched body iterator
#: (``pmSpaceBodyGetIteratorFuncBatched``: angle, position, velocity, angular velocity),
#: made by the loop itself into its own records (no C array to grow and copy).
FP_NAMES = ("cpSpaceStep", "cpBodyGetAngle", "cpSpaceEachCachedArbiter",
            "cpConstraintGetImpulse", "cpSimpleMotorSetRate", "cpBodyApplyForceAtWorldPoint",
            "cpShapeSetFriction", "cpBodyKineticEnergy", "cpSpaceAddShape",
            "cpSpaceRemoveShape", "cpSegmentShapeNew", "cpShapeSetFilter",
            "cpSegmentShapeSetNeighbors", "cpBodyGetPosition",
            "pmSpaceArbiterIteratorFuncBatched", "cpShapeGetSpace", "cpShapeFree",
            "cpBodySetTorque", "cpBodyGetVelocity", "cpBodyGetAngularVelocity")

#: Columns of a body's record (pymunk's batch layout, :mod:`headopt.sim.planar.books`).
ANGLE, POS_X, POS_Y, VEL_X, VEL_Y, OMEGA = range(6)

# ---- the run's configuration (read only in the loop), one record
CONFIG = record_type(
    floats=("dt", "feed_speed", "roller_radius", "accel", "slow_speed", "stall_time",
            "slip_tol", "max_penetration", "max_angle", "kinetic_limit", "start_s", "end_s",
            "back_distance", "back_fraction", "window_margin", "edge_radius", "cut_ramp",
            "s_perp", "trunk_cog_x", "trunk_cog_y", "max_depth", "edge_zeta", "edge_v_reg",
            "knife_mu", "ground_drag", "ground_v_reg", "mark_tolerance"),
    ints=("grip", "hydraulic", "brake", "chunk", "steps_per_sample", "health_steps",
          "tail_steps", "n_steps_max", "n_window",
          "first_knife", "policy", "max_attempts", "space", "trunk", "trunk_record",
          "n_bodies", "arbiter_floats", "arbiter_ints", "arbiter_data", "n_columns"))
"""``chunk``: steps of records reduced at once; ``n_window``: steps in the stall window;
``health_steps``: steps between two health checks; ``tail_steps``: steps a branch
contact's window extends past its severing (:func:`headopt.sim.core.grip.response_time`);
``slip_tol``: slip speed above which a roller slips [m/s]; ``first_knife``: index of the
upper knife (its station is the feed position; -1 without knives); ``policy``: 1 with an operator
policy; ``space``, ``trunk``, ``arbiter_*``: C addresses (the space, the trunk body,
pymunk's batch arrays of the contacts and their data); ``trunk_record``: the
trunk's row in the body records; ``n_columns``: online columns of the time series;
``grip``: 1 when the rollers' contacts are the compliant grip law (:mod:`headopt.sim.core.
grip`, forces applied by the loop), 0 for rigid Chipmunk collisions; ``s_perp``:
σ⊥ [Pa]; ``trunk_cog_*``: the trunk's centre of gravity in its frame; ``max_depth``: the
roller penetration beyond which the run fails [m]; ``hydraulic``: 1 when the rollers
are driven by :mod:`headopt.sim.core.hydraulics` (motor torque applied by the loop);
``ground_drag``: the Coulomb drag of the stem's part on the ground [N], applied at the
trunk's centre of gravity along its axis against its axial speed (regularised over
``ground_v_reg`` [m/s]); ``brake``: 1 when the feed stops at ``end_s`` (the command
follows :func:`headopt.sim.core.control.braked`); ``mark_tolerance`` [m]: stopped less
than this before ``end_s`` the feed has reached it (:func:`headopt.sim.core.control.
at_mark`)."""

# ---- what the loop changes, one record
STATE = record_type(
    floats=("v_cmd", "target", "stall_timer", "back_from", "s_upper", "damper_work",
            "report_time", "report_value", "pump_pressure", "pump_flow", "ground_work",
            "trunk_cos", "trunk_sin", "back_timer"),
    ints=("step", "n_chunk", "mode", "attempts", "n_engaged", "n_samples",
          "n_sample_steps", "n_cut", "n_part", "n_events", "resume", "stall_final",
          "failure", "n_slip", "contact_end", "refeed"))
"""``n_chunk``: steps recorded since the last reduction; ``mode``: 0 feeding, 1 backing
off; ``n_sample_steps``: samples in the chunk; ``n_cut``/``n_part``: cutting force pairs
and their shares recorded; ``resume``: 1 when the sample that reported a stall still has
its tail to run; ``failure``: a ``FAIL_*`` code; ``stall_timer``: steps the stall clock
has run; ``n_slip``: steps with a roller slipping; ``contact_end``: the step at which the
last branch contact's window ends; ``report_time``/``report_value``: the time of a
failure (value: the trunk angle or kinetic energy) or the start of a stall;
``pump_pressure``/``pump_flow``: the hydraulic drive's pump over the last step;
``refeed``: 1 when a back-off has just ended (the re-attack meets again the branches the
knives let pass and are below again, :func:`_fed_back`); ``trunk_cos``/``trunk_sin``: the
trunk's rotation at the bodies' last state (``step_loop.state_frame``); ``back_timer``:
steps the back-off's clock has run (:func:`headopt.sim.core.control.back_clock`)."""

# ---- the outline window (bounds of the segment pairs in the space), one record
WINDOW = record_type(floats=("s0", "h"),
                     ints=("n_pairs", "lo", "hi", "space", "trunk", "filter_group",
                           "filter_bits", "shapes"))
"""``shapes``: 1 when the outline's segments are Chipmunk shapes in the space (the rigid
contacts collide with them), 0 with the grip law, whose contacts the compiled loop computes
from the outline's arrays: no segment is made and the window stays empty (a trunk body
without shapes, so Chipmunk's step does no collision work)."""

# ---- items: one record per knife, roller, branch, cutting force pair and share
KNIFE = record_type(floats=("side", "tip_x", "tip_y", "force", "penetration",
                            "k_edge", "m_tip", "h_prev", "f_prev", "v_prev", "edge_x",
                            "edge_y", "edge_s", "edge_offset"),
                    ints=("record", "body", "armed", "next_branch", "component",
                          "side_list", "order", "column"))
"""A knife; with the grip law its edge's stiffness ``k_edge``, the tip's effective mass
``m_tip``, the last step's depth ``h_prev``, force across the axis ``f_prev`` and depth
rate ``v_prev`` (NaN off the stem: the load it carries to the next step's update);
``edge_*``: its edge at the bodies' last state
(``step_loop.state_frame``), the world point and the trunk station and offset
(:func:`_edge`)."""
ROLLER = record_type(floats=("side", "c_adh", "tip_radius", "m_n", "zeta_n", "k_t", "c_t",
                             "h_prev", "delta", "normal", "p", "q", "torque", "hdot_prev",
                             "vs_prev"),
                     ints=("record", "shape", "motor", "body_id", "column", "body",
                           "arm_body", "arm_record"))
"""A roller; with the grip law: its contact's constants (:class:`headopt.sim.core.grip.
GripLaw`), the last penetration ``h_prev``, the stick spring's travel ``delta`` and the
last normal force ``normal``, the last step's rates of the depth ``hdot_prev`` and of
the slip ``vs_prev`` (NaN off the stem: the dampers read the rates at the end of the
step from them, ``contacts._half_step_ahead``); ``body``: the roller body's C address;
with the hydraulic
drive: the motor's pressure difference ``p``, displacement flow ``q`` and torque (feed
sense), the arm's C address ``arm_body`` and record ``arm_record``."""
#: Columns of a roller's or a knife edge's per-step contact record
#: (:attr:`Records.roller_forces`, :attr:`Records.knife_forces`): the force on the body
#: (-it on the trunk) at the point (x, y), its normal and traction parts, the unit normal
#: (nx, ny) from the trunk to the body, the contact's stored energy in its normal and its
#: tangential law, and its sliding speed (the slip speed less the stick spring's elastic
#: rate).
RF_FX, RF_FY, RF_X, RF_Y, RF_N, RF_T, RF_NX, RF_NY, RF_U, RF_UT, RF_SLIP = range(11)
N_RF = 11
STOP = record_type(floats=("lo", "hi", "k", "c", "inertia", "v_prev", "f_prev"),
                   ints=("record", "body", "parent_record", "parent"))
"""An arm's compliant rotation stops (grip law): its rotation relative to its parent
between ``lo`` and ``hi``, beyond them a one-sided spring ``k`` and dashpot ``c`` about
the pivot on the arm's ``inertia`` about it, read where the step's motion takes the arm,
with the rest of the load on the arm carried from the last step (``v_prev``: the rate
beyond the stop then, NaN off it; ``f_prev``: the stop's force then); ``body``/``parent``:
C addresses (``parent`` 0 for the static frame, ``parent_record`` -1)."""
BRANCH = record_type(floats=("start", "a_par", "diameter", "p_max", "peak", "t_start",
                             "t_end", "lift", "cot", "p", "carry"),
                     ints=("severed", "knife", "meeting"))
"""A branch: ``severed`` 0 not (yet), 1 cut through, 2 let pass by its knife ``knife``
lifted off the stem; ``meeting``: how many times a knife has met it again after letting it
pass (fed back below it on a back-off, :func:`_meet_again`); ``p`` and ``lift``: while a
knife is in it, the penetration and the edge's lift off the stem at its last step (the
cut in progress a run ends with); ``carry``: NaN, or the penetration of a cut carried
over a bucking stop, at which its knife ``knife`` meets it on its first step
(:func:`headopt.sim.planar.step_loop._seat`)."""
CUT_FORCE = record_type(floats=("fx", "fy", "x", "y", "force"), ints=("step", "knife"))
"""A cutting force pair: +F on the knife arm (record ``knife``), -F on the trunk, at the
edge (x, y), in step ``step`` of the chunk; ``force`` its magnitude."""
CUT_SHARE = record_type(floats=("force",), ints=("pair", "branch", "meeting"))
"""A branch's share ``force`` of cutting force pair ``pair``, in its meeting ``meeting``
with a knife (0 the first)."""
SEVERED = record_type(floats=("start", "end", "peak", "stub", "p_max"),
                      ints=("knife_order", "branch", "meeting", "kind"))
"""A branch severed (``kind`` 1) or let pass (``kind`` 2): by the knife of arm order
``knife_order``, in its meeting ``meeting`` with a knife, between ``start`` and ``end``
[s], at peak force ``peak`` [N] and deepest penetration ``p_max`` [m]; ``stub`` [m]: cut
through, the stub the edge leaves (its distance off the stem surface as it cut through,
0 on the stem); let pass, the edge's lift off the stem surface."""

#: The variable-length arrays, by name.
Outline = namedtuple("Outline", ["offset", "radius"])
Adhesion = namedtuple("Adhesion", ["diameters", "forces", "values"])
Cutting = namedtuple("Cutting", ["by_side", "n_by_side", "tables", "table_axis",
                                 "table_row"])
"""``by_side`` (2 x branches): branch indices of each side (+y, -y) by start;
``tables``/``table_axis``: cutting tables and their axes Φ//; ``table_row`` (branch x
knife component): a branch's table row."""
Segments = namedtuple("Segments", ["shapes", "points"])
Bodies = namedtuple("Bodies", ["subframe_record", "subframe_damping", "pointers", "stops",
                               "recorded"])
"""``stops``: the arms' :data:`STOP` records (compliant stops with the grip law; none with
rigid contacts, whose stops are Chipmunk's limit joints); ``pointers``: the bodies' C
addresses in the space's order, ``recorded`` in the body records' order (Chipmunk's
iteration order, :class:`headopt.sim.planar.books.StepRecorder`)."""
Records = namedtuple("Records", ["step_ends", "motor_impulse", "cut_forces", "cut_shares",
                                 "sample_steps", "roller_forces", "knife_forces", "contact",
                                 "hydraulic_power", "stop_torque", "states"])
"""``states`` ((steps + 1) x bodies x 6): each body's angle, position, velocity and
angular velocity before the chunk's first step (row 0) and after each of its steps.
Per step of a chunk: ``stop_torque`` (steps x stops), each compliant stop's torque on
its arm (minus it on its parent); ``contact``, in a branch contact's window (a knife in a branch,
and ``tail_steps`` after), and ``hydraulic_power``, the roller circuits' input power [W]
(hydraulic drive)."""
Grip = namedtuple("Grip", ["diameters", "area", "volume", "consts"])
"""The grip law's table (:class:`headopt.sim.core.grip.GripTable`): ``consts`` holds the
depth step, the drum's slope and the spike height."""
Output = namedtuple("Output", ["samples", "progress", "severed", "hydraulic"])
"""``samples`` (samples x columns): the online columns; ``progress``: the feed position
of the last ``n_window`` steps (a ring, the stall window); ``hydraulic`` (samples x
(rollers + 1) x 2): each roller motor's pressure difference and displacement flow, then
the pump's pressure and flow."""

#: Older names of three fields (the tests read the window and the recorder by them).
I_WLO, I_WHI, I_NCHUNK = "lo", "hi", "n_chunk"

# return codes
DONE_TIME, DONE_CHUNK, DONE_FAIL, DONE_STALL, DONE_END = range(5)
FAIL_NONFINITE, FAIL_ANGLE, FAIL_PENETRATION, FAIL_KINETIC = 1, 2, 3, 4

_AI, _AF, _BF = 3, 9, 6  # record strides (see headopt.sim.planar.books)

@njit(cache=True, inline="always")
def local_to_world(c, s, tx, ty, x, y):
    """``cpBodyLocalToWorld``, the same arithmetic.

    For a body of rotation (c, s) = (cos a, sin a) and position (tx, ty) (its transform's
    translation).
    """
    return c * x + (-s) * y + tx, s * x + c * y + ty


@njit(cache=True, inline="always")
def world_to_local(c, s, tx, ty, x, y):
    """``cpBodyWorldToLocal`` (the rigid inverse of the transform), the same arithmetic."""
    return c * x + s * y + ((-s) * ty - tx * c), (-s) * x + c * y + (tx * s - c * ty)


@njit(cache=True, inline="always")
def outline_at(s, s0, h, off, rad):
    """Offset and radius of the outline (grid from s0, step h) at trunk station s."""
    o, r, _, _ = outline_slope_at(s, s0, h, off, rad)
    return o, r


@njit(cache=True, inline="always")
def outline_slope_at(s, s0, h, off, rad):
    """Offset, radius and their slopes d/ds of the outline at trunk station s.

    The outline is linear between the grid's nodes (from s0, step h) and constant beyond
    its ends: the slopes are those of the segment that holds s (the one that starts at s
    on a node; zero beyond the ends), so they are the exact derivatives of the offset and
    radius returned (:func:`outline_at` is this without the slopes).
    """
    n = len(off)
    u = (s - s0) / h
    if u <= 0.0:
        return off[0], rad[0], 0.0, 0.0
    i = int(u)
    if i >= n - 1:
        return off[n - 1], rad[n - 1], 0.0, 0.0
    f = u - i
    d_off = off[i + 1] - off[i]
    d_rad = rad[i + 1] - rad[i]
    return off[i] + f * d_off, rad[i] + f * d_rad, d_off / h, d_rad / h


@njit(cache=True, inline="always")
def _edge(cur, knife, tca, tsa, ttx, tty):
    """A knife's edge: world point, and trunk station s and offset in the trunk's frame."""
    rk = knife.record
    ka = cur[rk, ANGLE]
    ewx, ewy = local_to_world(math.cos(ka), math.sin(ka), cur[rk, POS_X], cur[rk, POS_Y],
                              knife.tip_x, knife.tip_y)
    lx, ly = world_to_local(tca, tsa, ttx, tty, ewx, ewy)
    return ewx, ewy, -lx, ly


@njit(cache=True)
def geom_many(s, s0, h, off, rad):
    """Offset and radius of the outline at each trunk station ``s`` (NaN if not finite)."""
    o = np.empty(s.shape[0])
    r = np.empty(s.shape[0])
    for q in range(s.shape[0]):
        if math.isfinite(s[q]):
            o[q], r[q] = outline_at(s[q], s0, h, off, rad)
        else:
            o[q] = r[q] = math.nan
    return o, r


@njit(cache=True, inline="always")
def _grip_area(grip, d, h):
    """ΣA_t, its slope in h and its integral ∫0^h ΣA_t at diameter d and depth h > 0."""
    hstep, drum, hs = grip.consts[0], grip.consts[1], grip.consts[2]
    a, vol = grip.area, grip.volume
    nh = a.shape[1]
    i, u = _locate(grip.diameters, d)
    if h >= hs:
        a_hs = (1 - u) * a[i, nh - 1] + u * a[i + 1, nh - 1]
        v_hs = (1 - u) * vol[i, nh - 1] + u * vol[i + 1, nh - 1]
        e = h - hs
        return a_hs + drum * e, drum, v_hs + a_hs * e + 0.5 * drum * e * e
    x = h / hstep
    k = min(int(x), nh - 2)
    f = x - k
    a0 = (1 - u) * a[i, k] + u * a[i + 1, k]
    a1 = (1 - u) * a[i, k + 1] + u * a[i + 1, k + 1]
    v0 = (1 - u) * vol[i, k] + u * vol[i + 1, k]
    area = a0 + f * (a1 - a0)
    return area, (a1 - a0) / hstep, v0 + 0.5 * (a0 + area) * f * hstep


@njit(cache=True)
def _make_pair(fp, win, segments, i):
    body = win.trunk
    pts = segments.points
    npts = pts.shape[1]
    for side in range(2):
        p = pts[side]
        shape = C.call_p_pddddd(fp[FP_SEGMENT_NEW], body, p[i, 0], p[i, 1], p[i + 1, 0],
                                p[i + 1, 1], 0.0)
        C.call_v_pd(fp[FP_SET_FRICTION], shape, 1.0)
        C.call_v_pii(fp[FP_SET_FILTER], shape, win.filter_group, win.filter_bits)
        q0 = i - 1 if i > 0 else i
        q1 = i + 2 if i + 2 < npts else i + 1
        C.call_v_pdddd(fp[FP_SET_NEIGHBORS], shape, p[q0, 0], p[q0, 1], p[q1, 0], p[q1, 1])
        segments.shapes[i, side] = shape


@njit(cache=True, inline="always")
def window_bounds(win, s_min, s_max):
    """The outline segment pairs ``[lo, hi)`` that cover trunk stations [s_min, s_max]."""
    n = win.n_pairs
    lo = min(max(int((s_min - win.s0) / win.h), 0), n)
    return lo, min(max(int((s_max - win.s0) / win.h) + 1, lo), n)


@njit(cache=True)
def window_update(fp, window, segments, s_min, s_max):
    """Keep in the space only the outline segment pairs over [s_min, s_max] (trunk s).

    ``window``: a :data:`WINDOW` record array; ``segments``: :class:`Segments` (the pairs'
    addresses, 0 when not made yet, and the outline's points). Pairs are made on first
    use; removals, then additions, in index order (the order decides Chipmunk's shape ids
    and hence its contact order).
    """
    win = window[0]
    if win.shapes == 0:
        return False
    seg = segments.shapes
    lo, hi = window_bounds(win, s_min, s_max)
    old_lo, old_hi = win.lo, win.hi
    if lo == old_lo and hi == old_hi:
        return False
    space = win.space
    for i in range(old_lo, min(lo, old_hi)):
        for side in range(2):
            C.call_v_pp(fp[FP_REMOVE_SHAPE], space, seg[i, side])
    for i in range(max(hi, old_lo), old_hi):
        for side in range(2):
            C.call_v_pp(fp[FP_REMOVE_SHAPE], space, seg[i, side])
    for i in range(lo, min(old_lo, hi)):
        if seg[i, 0] == 0:
            _make_pair(fp, win, segments, i)
        for side in range(2):
            C.call_v_pp(fp[FP_ADD_SHAPE], space, seg[i, side])
    for i in range(max(old_hi, lo), hi):
        if seg[i, 0] == 0:
            _make_pair(fp, win, segments, i)
        for side in range(2):
            C.call_v_pp(fp[FP_ADD_SHAPE], space, seg[i, side])
    win.lo, win.hi = lo, hi
    return True


_KEY_FIELDS = (4, 5, 6, 7, 0, 1, 2, 3, 8)  # point on A, on B, impulse, normal, distance


@njit(cache=True)
def _record_after(fl, y, x):
    """Whether contact record ``y`` sorts after ``x`` (offsets into the float records)."""
    for q in _KEY_FIELDS:
        if fl[y + q] != fl[x + q]:
            return fl[y + q] > fl[x + q]
    return False


@njit(cache=True)
def _steps_and_bodies(ints, ends, body_ids):
    """Each contact record's step and its two bodies' rows in the body records."""
    nrec = ints.shape[0]
    k0 = np.empty(nrec, dtype=np.int64)
    start = 0
    for q in range(ends.shape[0]):
        for r in range(start, ends[q]):
            k0[r] = q
        start = ends[q]
    ia0 = np.empty(nrec, dtype=np.int64)
    ib0 = np.empty(nrec, dtype=np.int64)
    for r in range(nrec):
        for b in range(body_ids.shape[0]):
            if body_ids[b] == ints[r, 0]:
                ia0[r] = b
            if body_ids[b] == ints[r, 1]:
                ib0[r] = b
    return k0, ia0, ib0


@njit(cache=True)
def _order_within_steps(flat, ends, pair):
    """An order of the records independent of Chipmunk's shape addresses.

    The records come step by step: a stable insertion sort within each step, by the pair
    of bodies (``pair``), then by the records' fields.
    """
    order = np.arange(pair.shape[0])
    start = 0
    for q in range(ends.shape[0]):
        end = ends[q]
        for a in range(start + 1, end):
            x = order[a]
            b = a - 1
            while b >= start:
                y = order[b]
                if pair[y] > pair[x] or (pair[y] == pair[x] and
                                         _record_after(flat, y * _AF, x * _AF)):
                    order[b + 1] = y
                    b -= 1
                else:
                    break
            order[b + 1] = x
        start = end
    return order


@njit(cache=True)
def contact_records(ints, fl, ends, body_ids, cg, v_mid, w_mid, roller_body):
    """The contact records of a chunk, ordered, with the work and moments of each.

    ``ints`` (records × 3: body ids A, B, contact count), ``fl`` (records × 9: impulse,
    normal, points on A and B, distance) as recorded; ``ends`` the records' count after
    each step; ``body_ids`` the bodies' ids in record order; ``cg``, ``v_mid``, ``w_mid``
    (steps × bodies) the centres of gravity during each step and the mid-step velocities.
    Chipmunk's arbiter set is hashed on shape addresses, so the records are put in an
    order that does not depend on them (by step and pair of bodies, then by their fields)
    and every sum below is taken in that order.

    Returns ``(fl, k, ia, ib, live, work, is_roller, roller_moment, jc_x, jc_y)``: the
    ordered records, their step, bodies and liveness, each contact impulse's work on its
    two bodies (J · v_mid at its points), whether a roller takes part, and per step and
    body the moment of the contact impulses about the centre of gravity and their sum.
    """
    nrec = ints.shape[0]
    m = ends.shape[0]
    n = body_ids.shape[0]
    k0, ia0, ib0 = _steps_and_bodies(ints, ends, body_ids)
    flat = fl.ravel()
    order = _order_within_steps(flat, ends, (k0 * n + np.minimum(ia0, ib0)) * n
                                + np.maximum(ia0, ib0))
    fs = np.empty((nrec, _AF))
    k = np.empty(nrec, dtype=np.int64)
    ia = np.empty(nrec, dtype=np.int64)
    ib = np.empty(nrec, dtype=np.int64)
    live = np.empty(nrec, dtype=np.bool_)
    work = np.empty(nrec)
    is_roller = np.empty(nrec, dtype=np.bool_)
    ma = np.zeros(m * n)
    mb = np.zeros(m * n)
    xa = np.zeros(m * n)
    xb = np.zeros(m * n)
    ya = np.zeros(m * n)
    yb = np.zeros(m * n)
    for q in range(nrec):
        r = order[q]
        for c in range(_AF):
            fs[q, c] = flat[r * _AF + c]
        kq, a, b = k0[r], ia0[r], ib0[r]
        k[q], ia[q], ib[q] = kq, a, b
        lv = ints[r, 2] > 0
        live[q] = lv
        jx = fs[q, 0] if lv else 0.0
        jy = fs[q, 1] if lv else 0.0
        rax, ray = fs[q, 4] - cg[kq, a, 0], fs[q, 5] - cg[kq, a, 1]
        rbx, rby = fs[q, 6] - cg[kq, b, 0], fs[q, 7] - cg[kq, b, 1]
        wa, wb = w_mid[kq, a], w_mid[kq, b]
        work[q] = (jx * (v_mid[kq, a, 0] - wa * ray - v_mid[kq, b, 0] + wb * rby)
                   + jy * (v_mid[kq, a, 1] + wa * rax - v_mid[kq, b, 1] - wb * rbx))
        is_roller[q] = roller_body[a] or roller_body[b]
        ka, kb = kq * n + a, kq * n + b
        ma[ka] += rax * jy - ray * jx
        mb[kb] += rbx * jy - rby * jx
        xa[ka] += jx
        xb[kb] += jx
        ya[ka] += jy
        yb[kb] += jy
    return (fs, k, ia, ib, live, work, is_roller, (ma - mb).reshape(m, n),
            (xa - xb).reshape(m, n), (ya - yb).reshape(m, n))


@njit(cache=True)
def free_segments(fp, seg):
    """Free the window's segments (each out of its space first); zero their addresses."""
    for i in range(seg.shape[0]):
        for side in range(2):
            shape = seg[i, side]
            if shape:
                owner = C.call_p_p(fp[FP_SHAPE_SPACE], shape)
                if owner:
                    C.call_v_pp(fp[FP_REMOVE_SHAPE], owner, shape)
                C.call_v_p(fp[FP_SHAPE_FREE], shape)
                seg[i, side] = 0


@njit(cache=True)
def split_cut_work(energy, shares, work, total):
    """Add each cutting force pair's work to its branches in proportion to their forces.

    ``energy`` (meetings x branches); ``shares``: :data:`CUT_SHARE` records, in the order
    they were recorded; ``work`` and ``total`` per force pair.
    """
    for q in range(shares.shape[0]):
        r = shares[q].pair
        b = shares[q].branch
        m = shares[q].meeting
        energy[m, b] = energy[m, b] + work[r] * shares[q].force / total[r]


@njit(cache=True)
def _records(cfg):
    """(ints, floats) C arrays of the contact records as numpy views."""
    ai, af = cfg.arbiter_ints, cfg.arbiter_floats
    n_i = C.load_i32(ai)
    n_f = C.load_i32(af)
    ints = carray(C.voidptr(C.load_i64(ai + 8)), max(n_i, 1), dtype=np.int64)
    fl = carray(C.voidptr(C.load_i64(af + 8)), max(n_f, 1), dtype=np.float64)
    return ints, fl


@njit(cache=True)
def _roller_contacts(cfg, st, rollers, records):
    """The last step's contacts: the rollers' sums and the deepest of all.

    Returns the deepest contact distance (negative: penetration) and, per roller, its
    normal impulse, mean contact point and number of contacts.
    """
    ends = records.step_ends
    nch = st.n_chunk
    n1 = ends[nch - 1] if nch > 0 else 0
    n0 = ends[nch - 2] if nch > 1 else 0
    nr = rollers.shape[0]
    deepest = 0.0
    r_jn = np.zeros(nr)
    r_mx = np.zeros(nr)
    r_my = np.zeros(nr)
    r_n = np.zeros(nr, dtype=np.int64)
    if n1 > n0:
        ints, fl = _records(cfg)
        cap = (n1 - n0) // _AI
        lists = np.empty((nr, cap), dtype=np.int64)
        for r in range(n0, n1, _AI):
            if ints[r + 2] == 0:
                continue
            o = r // _AI * _AF
            if fl[o + 8] < deepest:
                deepest = fl[o + 8]
            j = -1
            for q in range(nr):
                if ints[r] == rollers[q].body_id:
                    j = q
                    break
            if j < 0:
                for q in range(nr):
                    if ints[r + 1] == rollers[q].body_id:
                        j = q
                        break
            if j >= 0:
                lists[j, r_n[j]] = o
                r_n[j] += 1
        for j in range(nr):
            m = r_n[j]
            if m == 0:
                continue
            if m == 1:
                o = lists[j, 0]
                r_jn[j] = abs(fl[o] * fl[o + 2] + fl[o + 1] * fl[o + 3])
                r_mx[j] = 0.5 * (fl[o + 4] + fl[o + 6])
                r_my[j] = 0.5 * (fl[o + 5] + fl[o + 7])
                continue
            # an order independent of the shapes' addresses: by contact point, then by the
            # other fields (records equal in all of them may go in any order)
            for a in range(1, m):
                x = lists[j, a]
                b = a - 1
                while b >= 0 and _record_after(fl, lists[j, b], x):
                    lists[j, b + 1] = lists[j, b]
                    b -= 1
                lists[j, b + 1] = x
            jn = mx = my = 0.0
            for a in range(m):
                o = lists[j, a]
                jn += abs(fl[o] * fl[o + 2] + fl[o + 1] * fl[o + 3])
                mx += 0.5 * (fl[o + 4] + fl[o + 6])
                my += 0.5 * (fl[o + 5] + fl[o + 7])
            r_jn[j], r_mx[j], r_my[j] = jn, mx / m, my / m
    return deepest, r_jn, r_mx, r_my, r_n


@njit(cache=True)
def _roller_friction(fp, cfg, win, cur, rollers, outline, adhesion, r_jn, r_mx, r_my,
                     r_n, tca, tsa, ttx, tty):
    """The rigid roller contacts' law: each roller's friction set to c_adh; its slip.

    c_adh of the feeding law for its measured clamp force and the local trunk diameter
    (the trunk's transform tca, tsa, ttx, tty). Returns whether a roller slips: its
    surface against the trunk's at the contact, along the trunk's axis, above
    ``slip_tol``.
    """
    dt = cfg.dt
    itr = cfg.trunk_record
    gx, gy = local_to_world(tca, tsa, ttx, tty, cfg.trunk_cog_x, cfg.trunk_cog_y)
    slipping = False
    for j in range(rollers.shape[0]):
        if r_n[j] > 0:
            normal = r_jn[j] / dt
            if normal > 1.0:
                lx, _ = world_to_local(tca, tsa, ttx, tty, r_mx[j], r_my[j])
                o, rr = outline_at(-lx, win.s0, win.h, outline.offset, outline.radius)
                c = _adhesion(adhesion.diameters, adhesion.forces, adhesion.values,
                              2.0 * rr, normal)
                rollers[j].c_adh = c
                C.call_v_pd(fp[FP_SET_FRICTION], rollers[j].shape, c)
            rk = rollers[j].record
            w_r, w_t = cur[rk, OMEGA], cur[itr, OMEGA]
            vx = (cur[rk, VEL_X] - w_r * (r_my[j] - cur[rk, POS_Y])
                  - cur[itr, VEL_X] + w_t * (r_my[j] - gy))
            vy = (cur[rk, VEL_Y] + w_r * (r_mx[j] - cur[rk, POS_X])
                  - cur[itr, VEL_Y] - w_t * (r_mx[j] - gx))
            if abs(vx * tca + vy * tsa) > cfg.slip_tol:
                slipping = True
    return slipping


@njit(cache=True, inline="always")
def _meet_again(branch):
    """A branch a knife let pass, ahead of it again: met anew as on the first attack."""
    branch.severed = 0
    branch.knife = -1
    branch.p_max = 0.0
    branch.peak = 0.0
    branch.lift = math.nan
    branch.t_start = math.nan
    branch.t_end = math.nan
    branch.meeting += 1


@njit(cache=True, inline="always")
def _fed_back(cfg, knife, k, branches, by_side, n_by_side, s):
    """At the end of a back-off: the knife's next branch backed up over those it is below.

    On a back-off the edge rides back over a branch it let pass (its back does not cut;
    the branch bends and the arm, pushed open, closes again on the stem behind it): if the
    back-off has fed the stem back until the edge is below the station where it first met
    the branch's section, the branch is ahead of the knife again and the re-attack meets it
    anew on the stem (:func:`_meet_again`; at most as many times as the policy allows
    re-attacks), as any branch not cut that the edge is below again. No force acts on the
    edge riding back over the branch (a stated assumption).
    """
    lst = knife.side_list
    i = knife.next_branch
    while i > 0 and branches[by_side[lst, i - 1]].start > s:
        i -= 1
    knife.next_branch = i
    for j in range(i, n_by_side[lst]):
        branch = branches[by_side[lst, j]]
        if (branch.start > s and branch.severed == 2 and branch.knife == k
                and branch.meeting < cfg.max_attempts):
            _meet_again(branch)


@njit(cache=True, inline="always")
def _arm_knives(cfg, st, cur, knives, branches, cutting, v_ax, tca, tsa, ttx, tty):
    """Each knife's station; armed while it cuts or a branch of its side is near ahead.

    Run at every step; a branch is near when the edge can reach it within the next step
    (and 1 cm). Sets the feed position ``s_upper`` (the upper knife's station); returns
    the least and the greatest station.
    """
    V = cfg.feed_speed
    s_min, s_max = math.inf, -math.inf
    by_side = cutting.by_side
    for k in range(knives.shape[0]):
        knife = knives[k]
        s = knife.edge_s  # (``step_loop.state_frame``)
        if st.refeed:  # a back-off has ended: the branches the edge is below are ahead
            _fed_back(cfg, knife, k, branches, by_side, cutting.n_by_side, s)
        if k == cfg.first_knife:
            st.s_upper = s
        if s < s_min:
            s_min = s
        if s > s_max:
            s_max = s
        arm_it = knife.force > 0.0
        if not arm_it:
            look = 2.0 * max(abs(v_ax), V) * cfg.dt + 0.01
            lst = knife.side_list
            n_b = cutting.n_by_side[lst]
            i = knife.next_branch
            while i < n_b and branches[by_side[lst, i]].start < s + look:
                b = by_side[lst, i]
                i += 1
                kb = branches[b].knife
                if branches[b].severed or (kb >= 0 and kb != k):
                    continue
                if kb == k or branches[b].start + branches[b].a_par > s - 0.01:
                    arm_it = True
                    break
        if not arm_it:
            knife.force = 0.0
            knife.penetration = 0.0
        knife.armed = 1 if arm_it else 0
    st.refeed = 0
    return s_min, s_max


@njit(cache=True)
def _write_sample(cfg, st, cur, knives, rollers, bodies, records, output):
    """Write the online columns of a sample (see ``run_planar`` for their order)."""
    itr = cfg.trunk_record
    ang = cur[itr, ANGLE]
    smat = output.samples
    row = st.n_samples
    smat[row, 0] = st.step * cfg.dt
    smat[row, 1] = st.s_upper - cfg.start_s
    smat[row, 2] = cur[itr, VEL_X] * st.trunk_cos + cur[itr, VEL_Y] * st.trunk_sin
    smat[row, 3] = st.v_cmd
    smat[row, 4] = cur[itr, POS_X]
    smat[row, 5] = cur[itr, POS_Y]
    smat[row, 6] = ang
    for k in range(knives.shape[0]):
        smat[row, knives[k].column] = knives[k].force
        smat[row, knives[k].column + 1] = knives[k].penetration
    for j in range(rollers.shape[0]):
        smat[row, rollers[j].column] = rollers[j].c_adh
        output.hydraulic[row, j, 0] = rollers[j].p
        output.hydraulic[row, j, 1] = rollers[j].q
    output.hydraulic[row, rollers.shape[0], 0] = st.pump_pressure
    output.hydraulic[row, rollers.shape[0], 1] = st.pump_flow
    sub = bodies.subframe_record
    for q in range(sub.shape[0]):
        smat[row, cfg.n_columns - sub.shape[0] + q] = cur[sub[q], ANGLE]
    st.n_samples = row + 1
    records.sample_steps[st.n_sample_steps] = st.n_chunk - 1
    st.n_sample_steps += 1
