"""Planar multibody model of the head feeding and delimbing a trunk (pymunk).

Bodies (clamping plane, see :mod:`headopt.head.model` for the frame): the trunk (rigid
outline of segments, mass and inertia from the profile), one body per arm hinged on the
frame or on its sub-frame (articulated heads: sub-frames hinged on the tilt support with
a centring rotary spring), one roller body per roller arm on a pivot with a
speed-controlled motor (:class:`pymunk.SimpleMotor`; its ``max_force`` is the torque
limit, infinite for the ideal drive). Cylinders push their arm with pressure × area
along the line between their anchors, recomputed every step.

Contacts: roller circles and knife-edge circles collide with the trunk outline only.
A roller's friction is the equivalent adhesion coefficient c_adh of the feeding law for
the local trunk diameter and the roller's measured clamp force (the trunk's segments
have friction 1, so the contact friction, the product, is c_adh). Knife edges rub with
the head's ``knife_friction``. Branches are not bodies: as a knife edge passes a branch
section its penetration ``p`` drives the cutting law, applied at the edge against the
feed on the trunk and as reaction on the knife, until ``p = Φ//``.
"""

from __future__ import annotations

import functools
import math
import weakref
from typing import Any

import numpy as np
import pandas as pd
import pymunk
from pymunk import batch
from pymunk._chipmunk import ffi, lib

from headopt.sim import chipmunk_c
from headopt.sim import planar_kernel as K
from headopt.sim.result import (
    EVENT_COLUMNS,
    Settings,
    SimulationResult,
    StallPolicy,
    column_index,
    compute_kpis,
    failed_result,
)
from headopt.sim.setup import (
    Scene,
    arm_angle_for_tip_y,
    opening_sign,
    rotate_about,
    static_clamps,
)

__all__ = ["run_planar", "build_space"]

_CAT_TRUNK, _CAT_ROLLER, _CAT_KNIFE = 0b001, 0b010, 0b100
_EDGE_RADIUS = 0.003
_CUT_RAMP = 0.001  # re-entry in a kerf: force ramps over 1 mm below the deepest point
#: A clamp cylinder fed at constant pressure is a preloaded spring whose force changes by
#: this fraction of p*A per metre of rod travel (1 % per 100 mm): the force follows the
#: cylinder's line as the linkage moves and is computed by Chipmunk, not in Python.
CYLINDER_STIFFNESS_FRACTION = 0.1
_WINDOW = 0.35  # trunk outline kept in the space this far beyond the outer stations [m]


class _Branch:
    __slots__ = ("index", "spec", "start", "a_par", "knife", "table", "pmax", "severed",
                 "t_start", "t_end", "peak", "energy", "row")

    def __init__(self, index, spec, a_par):
        self.index = index
        self.spec = spec
        self.a_par = a_par
        self.start = spec.position - 0.5 * a_par
        self.knife = None
        self.table = None
        self.pmax = 0.0
        self.severed = False
        self.t_start = math.nan
        self.t_end = math.nan
        self.peak = 0.0
        self.energy = 0.0
        self.row = None


class _ArmState:
    __slots__ = ("arm", "body", "parent", "tip_local", "fa_local", "aa_local", "cyl_force",
                 "cyl_len", "open_sign", "shape", "roller", "motor", "name", "side", "kind",
                 "component", "pivot_local", "force", "clamp", "lock_time", "locked",
                 "lock_start", "biting", "bite_start", "slipping", "slip_start", "slip_peak",
                 "cadh", "lock_peak", "slip_quiet", "cyl", "tq_sign", "bidx", "order",
                 "is_roller", "tip_t", "pivot_t", "pivot_w", "lock_floor", "col")


class _SegmentWindow:
    """Keeps in the space only the outline segments near the head (cheap steps).

    The segment pairs are Chipmunk shapes made, added and removed by the compiled
    :func:`headopt.sim.planar_kernel.window_update` (through Chipmunk's C API) when the
    window first reaches them, so the set-up does not pay for the whole outline of a long
    trunk. Their addresses are in ``seg`` (0: not made yet); they are freed, out of their
    space first, when the window is collected, and the space and the trunk body are kept
    alive until then. The window's integer and float arrays are the step loop's state
    arrays (:mod:`headopt.sim.planar_kernel` layout), which hold its bounds.
    """

    def __init__(self, space, body, sides: np.ndarray, s0: float, h: float):
        chipmunk_c.check_calling_convention()
        self.space = space
        self.pts = sides  # (2, points, 2): the outline's two sides in the trunk's frame
        self.seg = np.zeros((sides.shape[1] - 1, 2), dtype=np.int64)
        self.fp = _function_pointers()
        self.I = np.zeros(K.N_I, dtype=np.int64)
        self.F = np.zeros(K.N_F, dtype=np.float64)
        self.I[K.I_NPAIRS] = sides.shape[1] - 1
        self.I[K.I_SPACE] = chipmunk_c.address(space._space)
        self.I[K.I_TRUNK] = chipmunk_c.address(body._body)
        # cpShapeFilter by value: group, then categories and mask in the second 8 bytes
        self.I[K.I_FILT_GROUP] = 0
        self.I[K.I_FILT_BITS] = _CAT_TRUNK | ((_CAT_ROLLER | _CAT_KNIFE) << 32)
        self.F[K.F_S0], self.F[K.F_H] = s0, h

    def update(self, s_min: float, s_max: float) -> bool:
        return K.window_update(self.fp, self.I, self.F, self.seg, self.pts, s_min, s_max)


@functools.lru_cache(maxsize=1)
def _function_pointer_tuple() -> tuple[int, ...]:
    return tuple(chipmunk_c.function_address(n) for n in K.FP_NAMES)


def _function_pointers() -> np.ndarray:
    """Addresses of the C functions the compiled step loop calls (fixed per process)."""
    return np.array(_function_pointer_tuple(), dtype=np.int64)


def _float_array():
    """An empty C float array of pymunk's batch functions, freed when collected."""
    return ffi.gc(lib.pmFloatArrayNew(0), lib.pmFloatArrayFree)


def _int_array():
    """An empty C integer array of pymunk's batch functions, freed when collected."""
    return ffi.gc(lib.pmIntArrayNew(0), lib.pmIntArrayFree)


def _free_segments(space: pymunk.Space, body: pymunk.Body, seg: np.ndarray) -> None:
    """Free the window's C segments, out of their space first.

    The finaliser of a window; it holds the space and the trunk body alive until it has
    run.
    """
    K.free_segments(_function_pointers(), seg)


def _outline(trunk, step):
    n = max(2, int(math.ceil(trunk.length / step)) + 1)
    s = np.linspace(trunk.s[0], trunk.s[-1], n)
    return s, trunk.offset_at(s), trunk.radius_at(s)


def build_space(scene: Scene, settings: Settings) -> dict[str, Any]:
    """Build the pymunk space of a scene; returns the space and handles to its parts.

    Parameters
    ----------
    scene : Scene
    settings : Settings

    Returns
    -------
    dict
        ``space``, ``trunk`` (body), ``arms`` (list of ``_ArmState``), ``subframes``,
        ``outline`` (s, offset, radius arrays), ``placement`` (butt position, angle).
    """
    head, trunk = scene.head, scene.trunk
    space = pymunk.Space()
    space.iterations = int(settings.iterations)
    space.gravity = (0.0, 0.0)
    space.collision_slop = 5e-4
    # a contact that separates is forgotten at once: Chipmunk re-activates a cached
    # arbiter as a first contact with its old impulse accumulators copied but not applied,
    # so its reported impulse would overstate what was applied (seen as a step where the
    # trunk's momentum did not balance its recorded contacts); with no cached arbiters
    # every reported contact impulse is the one applied (no effect on the warm start of
    # contacts that persist)
    space.collision_persistence = 1
    static = space.static_body

    # ---- trunk body: local x = -s (butt at the origin, top towards -x), local y = offset
    s_g, off_g, r_g = _outline(trunk, settings.outline_step)
    body = pymunk.Body(trunk.mass, trunk.inertia)
    s_cm, o_cm = trunk.centre_of_mass
    body.center_of_gravity = (-s_cm, o_cm)
    knives_x = sorted(a.tip[0] for a in head.knives)
    x_up, x_lo = knives_x[0], knives_x[-1]
    s_butt_x = scene.start_s + x_up  # butt position when the upper knives are at start_s
    s_up, s_lo = s_butt_x - x_up, s_butt_x - x_lo
    o_up, o_lo = float(trunk.offset_at(s_up)), float(trunk.offset_at(s_lo))
    phi = math.atan2(o_lo - o_up, s_up - s_lo)
    body.angle = -phi
    # put the centreline at the roller station on the head axis
    s_r = s_butt_x - 0.0
    c, s_ = math.cos(-phi), math.sin(-phi)
    lx, ly = -s_r, float(trunk.offset_at(s_r))
    wx, wy = c * lx - s_ * ly, s_ * lx + c * ly
    body.position = (0.0 - wx, 0.0 - wy)
    space.add(body)
    sides = np.empty((2, len(s_g), 2))
    for k, sign in enumerate((1.0, -1.0)):
        sides[k, :, 0] = -s_g
        sides[k, :, 1] = off_g + sign * r_g
    window = _SegmentWindow(space, body, sides, float(s_g[0]), float(s_g[1] - s_g[0]))
    weakref.finalize(window, _free_segments, space, body, window.seg)
    window.update(s_lo - _WINDOW - 0.5, s_up + _WINDOW)

    def surface_y(x_world: float, side: float) -> float:
        loc = body.world_to_local((x_world, 0.0))
        s = -loc.x
        p = body.local_to_world((-s, float(trunk.offset_at(s) + side * trunk.radius_at(s))))
        return p.y

    # ---- sub-frames
    parents: dict[str, pymunk.Body] = {}
    subframes = []
    for sf in head.subframes:
        sb = pymunk.Body(sf.mass, sf.inertia)
        sb.position = sf.hinge
        space.add(sb)
        space.add(pymunk.PivotJoint(static, sb, sf.hinge))
        spring = pymunk.DampedRotarySpring(static, sb, 0.0, sf.stiffness, sf.damping)
        space.add(spring)
        parents[sf.name] = sb
        subframes.append((sf, sb, spring))

    # ---- arms
    R = scene.roller_radius
    arms: list[_ArmState] = []
    max_torque = scene.max_torque
    for arm in head.arms:
        parent = parents.get(arm.station, static)
        st = _ArmState()
        st.arm, st.name, st.side, st.kind = arm, arm.name, arm.side, arm.kind
        st.component = arm.component
        st.open_sign = opening_sign(arm)
        target = surface_y(arm.tip[0], arm.side)
        if arm.kind == "roller":
            target += arm.side * R
        else:
            target += arm.side * _EDGE_RADIUS  # the edge circle's centre
        target -= arm.side * 0.0005  # start just touching
        ang = arm_angle_for_tip_y(arm, target)
        lo = -arm.close_limit if st.open_sign > 0 else -arm.open_limit
        hi = arm.open_limit if st.open_sign > 0 else arm.close_limit
        if ang is None:
            ang = hi if st.open_sign > 0 else lo
        ang = min(max(ang, lo), hi)
        tip = rotate_about(arm.tip, arm.pivot, ang)
        com = rotate_about(((arm.pivot[0] + arm.tip[0]) / 2, (arm.pivot[1] + arm.tip[1]) / 2),
                           arm.pivot, ang)
        ab = pymunk.Body(arm.mass, arm.inertia)
        ab.position = com
        ab.angle = ang
        space.add(ab)
        space.add(pymunk.PivotJoint(parent, ab, arm.pivot))
        space.add(pymunk.RotaryLimitJoint(parent, ab, lo, hi))
        st.body, st.parent = ab, parent
        st.pivot_local = parent.world_to_local(arm.pivot)
        st.tip_local = ab.world_to_local(tip)
        st.fa_local = parent.world_to_local(arm.cylinder.frame_anchor)
        st.aa_local = ab.world_to_local(rotate_about(arm.cylinder.arm_anchor, arm.pivot, ang))
        st.cyl_force = arm.cylinder.force
        a_w = parent.local_to_world(st.fa_local)
        b_w = ab.local_to_world(st.aa_local)
        st.cyl_len = math.hypot(b_w.x - a_w.x, b_w.y - a_w.y)
        # constant-pressure cylinder: a preloaded, very soft spring along its line
        k_cyl = CYLINDER_STIFFNESS_FRACTION * st.cyl_force
        st.cyl = pymunk.DampedSpring(parent, ab, st.fa_local, st.aa_local,
                                     st.cyl_len + st.cyl_force / k_cyl, k_cyl, 0.0)
        space.add(st.cyl)
        st.roller = st.motor = None
        if arm.kind == "roller":
            j = scene.head.drive.roller_inertia
            rb = pymunk.Body(2.0 * j / (R * R), j)
            rb.position = tip
            space.add(rb)
            space.add(pymunk.PivotJoint(ab, rb, tip))
            motor = pymunk.SimpleMotor(ab, rb, 0.0)
            if math.isfinite(max_torque):
                motor.max_force = max_torque
            space.add(motor)
            circ = pymunk.Circle(rb, R)
            circ.friction = 1.0
            circ.filter = pymunk.ShapeFilter(categories=_CAT_ROLLER, mask=_CAT_TRUNK)
            space.add(circ)
            st.roller, st.motor, st.shape = rb, motor, circ
        else:
            edge = pymunk.Circle(ab, _EDGE_RADIUS, st.tip_local)
            edge.friction = head.knife_friction
            edge.filter = pymunk.ShapeFilter(categories=_CAT_KNIFE, mask=_CAT_TRUNK)
            space.add(edge)
            st.shape = edge
        st.order = len(arms)
        st.force = st.clamp = 0.0
        st.cadh = 1.0
        st.lock_time = 0.0
        st.locked = st.biting = st.slipping = False
        st.lock_start = st.bite_start = st.slip_start = math.nan
        st.slip_peak = st.lock_peak = 0.0
        arms.append(st)
    return {"space": space, "trunk": body, "arms": arms, "subframes": subframes,
            "outline": (s_g, off_g, r_g), "placement": (tuple(body.position), body.angle),
            "window": window}


_BODY_FIELDS = (batch.BodyFields.ANGLE | batch.BodyFields.POSITION | batch.BodyFields.VELOCITY
                | batch.BodyFields.ANGULAR_VELOCITY).value  # float record: a, x, y, vx, vy, w
_ARB_FIELDS = (batch.ArbiterFields.BODY_A_ID | batch.ArbiterFields.BODY_B_ID
               | batch.ArbiterFields.TOTAL_IMPULSE | batch.ArbiterFields.NORMAL
               | batch.ArbiterFields.CONTACT_COUNT | batch.ArbiterFields.POINT_A_1
               | batch.ArbiterFields.POINT_B_1 | batch.ArbiterFields.DISTANCE_1).value
_BF, _AI, _AF = 6, 3, 9  # strides: body floats; arbiter ints (a, b, count), floats
_CHUNK = 8192  # steps of records reduced to work figures at once


class _StepRecorder:
    """Per-step state of every body and every contact, recorded in C, reduced in numpy.

    After each step the step loop of :func:`run_planar` calls two Chipmunk iterations
    (pymunk's batch functions, no Python per body or contact) that append every body's
    angle, position, velocity and angular velocity and every contact's bodies, total
    impulse, normal, points and distance to C arrays, and reads the motors' impulses
    (their magnitudes give the peak torque). Every ``_CHUNK`` steps and at the
    end the records are reduced with numpy to the exact discrete work of each impulse:
    over a step a body's change of kinetic energy equals the impulses applied to it
    times its mid-step velocity (the mean of its velocities before and after the step)
    at their points, so summing ``J · v_mid`` per impulse splits the kinetic energy
    change among its causes with no sampling error:

    * contacts (rollers and knife edges on the trunk): work of the arbiter's impulse on
      each of its two bodies at its own contact point (the loss is minus the sum);
    * motors: the roller's signed motor impulse is the change of its angular momentum
      minus the moments of its contacts (its pivot is at its centre; Chipmunk reports the
      motor impulse only as a magnitude), working on the roller's speed relative to its
      arm;
    * rotation stops of the arms: the stop's impulse is what the arm's angular momentum
      balance about its pivot leaves once its contacts, its cylinder (force from the
      recorded poses), the cutting force and, on a roller arm, the roller's pivot
      reaction and motor reaction are counted (only while the arm is beyond its stop,
      as Chipmunk applies it), times the relative angular velocity (arms hitting their
      stops dissipate energy);
    * the cutting force pairs applied at the knife edges (recorded by the caller in
      ``pending`` before each step), split among the branches a knife cuts.

    The position correction of the pivots is not measured: its work is what is left
    in the books' residual.
    """

    def __init__(self, space: pymunk.Space, trunk: pymunk.Body, arms, roller_inertia: float,
                 dt: float, n_branches: int = 0, steps_per_sample: int = 1) -> None:
        self.space_c = space._space
        self.dt = dt
        self.j_r = roller_inertia
        # the C arrays of the records (pymunk's batch.Buffer never frees its arrays)
        self.bf, self.bi = _float_array(), _int_array()
        self.af, self.ai = _float_array(), _int_array()
        ids_f, ids_i = _float_array(), _int_array()
        ids_data = ffi.new("pmBatchedData *")
        ids_data.fields = batch.BodyFields.BODY_ID.value
        ids_data.floatArray, ids_data.intArray = ids_f, ids_i
        lib.cpSpaceEachBody(self.space_c, ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched"),
                            ids_data)
        ids = ffi.unpack(ids_i.arr, ids_i.num)
        self.n = len(ids)
        self.body_ids = np.asarray(ids, dtype=np.uint64).view(np.int64)
        index = {bid: k for k, bid in enumerate(ids)}
        self.index = index
        self.cog = np.zeros((self.n, 2))
        self.i_trunk = index[trunk.id]
        self.cog[self.i_trunk] = tuple(trunk.center_of_gravity)
        self.bdata = ffi.new("pmBatchedData *")
        self.bdata.fields = _BODY_FIELDS
        self.bdata.floatArray, self.bdata.intArray = self.bf, self.bi
        self.adata = ffi.new("pmBatchedData *")
        self.adata.fields = _ARB_FIELDS
        self.adata.floatArray, self.adata.intArray = self.af, self.ai
        self.fb = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
        self.fa = ffi.addressof(lib, "pmSpaceArbiterIteratorFuncBatched")
        self.rollers = [(index[a.roller.id], index[a.body.id]) for a in arms
                        if a.roller is not None]
        self.roller_body = np.zeros(self.n, dtype=bool)
        for ir, _ in self.rollers:
            self.roller_body[ir] = True
        # what the momentum balance of each arm about its pivot needs (see reduce)
        self.arm_dyn = []
        for a in arms:
            pa = index.get(a.parent.id, -1) if a.parent.body_type == pymunk.Body.DYNAMIC else -1
            pb = index[a.body.id]
            pivot = next(c for c in a.body.constraints
                         if isinstance(c, pymunk.PivotJoint) and c.b is a.body)
            lim = next(c for c in a.body.constraints if isinstance(c, pymunk.RotaryLimitJoint))
            roller = None
            if a.roller is not None:
                rj = next(c for c in a.roller.constraints if isinstance(c, pymunk.PivotJoint))
                roller = (index[a.roller.id], a.roller.mass, tuple(rj.anchor_a))
            self.arm_dyn.append((pb, pa, a.body.mass, a.body.moment, tuple(pivot.anchor_b),
                                 tuple(a.cyl.anchor_a), tuple(a.cyl.anchor_b),
                                 a.cyl.rest_length, a.cyl.stiffness, roller, lim.min, lim.max))
        # per step: the motors' impulses (magnitudes, for the peak torque)
        self.motor_ptrs = [a.motor._constraint for a in arms if a.roller is not None]
        self.id_of_arm = {(a.roller or a.body).id: a for a in arms}
        self.id_of_roller = {a.roller.id: a for a in arms if a.roller is not None}
        # filled by the compiled step loop, counted in its state array ``I``
        nk = sum(1 for a in arms if a.kind == "knife")
        self.I: np.ndarray | None = None
        self.ends = np.zeros(_CHUNK, dtype=np.int64)  # arbiter records after each step (ints)
        self.motor_j = np.zeros((_CHUNK, len(self.motor_ptrs)))
        # cutting force pairs: (step in chunk, knife body, fx, fy, px, py, total force) and
        # their split among branches: (row, branch, force)
        self.cut_f = np.empty((_CHUNK * max(nk, 1), 7))
        self.cut_p = np.empty((_CHUNK * max(nk, 1) * 4 + n_branches * max(nk, 1) + 1, 3))
        self.sample_k = np.zeros(_CHUNK // max(steps_per_sample, 1) + 2, dtype=np.int64)
        # the state before the first step
        lib.cpSpaceEachBody(self.space_c, self.fb, self.bdata)
        self.last = self._bodies().copy()
        self.bf.num = 0
        self.books = {"contact_roller": 0.0, "contact_knife": 0.0, "motor": 0.0, "stops": 0.0,
                      "cut": 0.0}
        self.peak_motor = 0.0
        self.branch_energy = np.zeros(max(n_branches, 1))  # cutting work per branch [J]
        # what is called with the states and contact sums of the chunk's samples
        self.on_samples = None
        self.arm_order = np.full(self.n, -1, dtype=np.int64)  # body -> arm (contact body)
        for a in arms:
            self.arm_order[index[(a.roller or a.body).id]] = a.order
        self.n_arms = len(arms)

    def _bodies(self) -> np.ndarray:
        """The body records as a view on the C array (copy before it is cleared)."""
        arr = np.frombuffer(ffi.buffer(self.bf.arr, self.bf.num * 8), dtype=np.float64)
        return arr.reshape(-1, self.n, _BF)

    def _last_records(self):
        m = int(self.I[K.I_NCHUNK])
        n1 = int(self.ends[m - 1]) if m > 0 else 0
        n0 = int(self.ends[m - 2]) if m > 1 else 0
        if n1 == n0:
            return (), ()
        return (ffi.unpack(self.ai.arr + n0, n1 - n0),
                ffi.unpack(self.af.arr + n0 // _AI * _AF, (n1 - n0) // _AI * _AF))

    def penetrating_arm(self, limit: float) -> tuple[str, float]:
        """First arm (in the head's order) whose contact is deeper than ``limit`` [m]."""
        ints, fl = self._last_records()
        least: dict = {}
        arm_of = self.id_of_arm
        for r in range(0, len(ints), _AI):
            if ints[r + 2]:
                a = arm_of.get(ints[r]) or arm_of.get(ints[r + 1])
                if a is not None:
                    d = fl[r // _AI * _AF + 8]
                    least[a] = min(least.get(a, 0.0), d)
        a = min((a for a, d in least.items() if -d > limit), key=lambda x: x.order)
        return a.name, least[a]

    def reduce(self) -> None:
        """Turn the records of the current chunk into work figures and clear them.

        A run that blows up may leave non-finite states in the records before the next
        sample's health check stops it: numpy's warnings are silenced here (the run is
        reported as failed by that check, and a failed run reports no books).
        """
        with np.errstate(all="ignore"):
            self._reduce()

    def _reduce(self) -> None:
        counts = self.I
        m = int(counts[K.I_NCHUNK])
        if m == 0:
            return
        dt = self.dt
        st = np.concatenate([self.last[-1:], self._bodies()], axis=0)  # (m + 1, n, 6)
        ang, pos = st[:, :, 0], st[:, :, 1:3]
        vel, w = st[:, :, 3:5], st[:, :, 5]
        cog = pos.copy()  # centres of gravity: only the trunk's is off its origin
        it = self.i_trunk
        c, s = np.cos(ang[:, it]), np.sin(ang[:, it])
        gx, gy = self.cog[it]
        cog[:, it, 0] += c * gx - s * gy
        cog[:, it, 1] += s * gx + c * gy
        v_mid = 0.5 * (vel[1:] + vel[:-1])  # (m, n, 2)
        w_mid = 0.5 * (w[1:] + w[:-1])
        cg = cog[1:]  # centres of gravity during each step (positions move first)
        # ---- contacts
        ends = self.ends[:m] // _AI
        n_rec = int(ends[-1]) if m else 0
        roller_moment = np.zeros((m, self.n))
        jc_x = jc_y = roller_moment
        if n_rec:
            ints = np.frombuffer(ffi.buffer(self.ai.arr, n_rec * _AI * 8),
                                 dtype=np.uintp).reshape(-1, _AI)
            fl = np.frombuffer(ffi.buffer(self.af.arr, n_rec * _AF * 8),
                               dtype=np.float64).reshape(-1, _AF)
            (fl, k, ia, ib, live, work, is_roller, roller_moment, jc_x,
             jc_y) = K.contact_records(ints.view(np.int64), fl, ends, self.body_ids, cg,
                                       v_mid, w_mid, self.roller_body)
            self.books["contact_roller"] -= float(work[is_roller].sum())
            self.books["contact_knife"] -= float(work[~is_roller].sum())
        # ---- motors: signed impulse from the roller's angular momentum balance
        mj = self.motor_j[:m]
        for ir, iarm in self.rollers:
            j = self.j_r * (w[1:, ir] - w[:-1, ir]) - roller_moment[:, ir]
            self.books["motor"] += float(np.dot(j, w_mid[:, ir] - w_mid[:, iarm]))
        if self.motor_ptrs:
            self.peak_motor = max(self.peak_motor, float(mj.max()) / dt)
        # ---- the output samples of this chunk: states and per-arm contact sums
        n_ks = int(counts[K.I_NSK])
        if n_ks and self.on_samples is not None:
            ks = self.sample_k[:n_ks].copy()
            na = self.n_arms
            sums = np.zeros((7, len(ks), na))  # |jn|, jt, Σx, Σy, count, jx, jy (on the arm)
            if n_rec:
                row_of = np.full(m, -1, dtype=np.int64)
                row_of[ks] = np.arange(len(ks))
                rows = row_of[k]
                oa, ob = self.arm_order[ia], self.arm_order[ib]
                sel = (rows >= 0) & live & ((oa >= 0) | (ob >= 0))
                if sel.any():
                    r_, oa_, ob_ = rows[sel], oa[sel], ob[sel]
                    arm = np.where(oa_ >= 0, oa_, ob_)
                    sgn = np.where(oa_ >= 0, 1.0, -1.0)
                    f_ = fl[sel]
                    jx_, jy_ = sgn * f_[:, 0], sgn * f_[:, 1]
                    nx_, ny_ = f_[:, 2], f_[:, 3]
                    jn_ = jx_ * nx_ + jy_ * ny_
                    jt_ = np.hypot(jx_ - jn_ * nx_, jy_ - jn_ * ny_)
                    cell = r_ * na + arm
                    size = len(ks) * na
                    for q, v in enumerate((np.abs(jn_), jt_, 0.5 * (f_[:, 4] + f_[:, 6]),
                                           0.5 * (f_[:, 5] + f_[:, 7]), np.ones_like(jn_),
                                           jx_, jy_)):
                        sums[q] = np.bincount(cell, v, size).reshape(len(ks), na)
            self.on_samples(ks, st[ks + 1], st[ks], cog[ks + 1], sums, mj[ks])
        # ---- cutting force pairs: +F on the knife arm, -F on the trunk, at the edge,
        # with lever arms about the centres of gravity at the time they were applied
        cut_fx = cut_fy = cut_t = np.zeros((m, self.n))
        n_cut = int(counts[K.I_NCUT])
        if n_cut:
            rows = self.cut_f[:n_cut]
            kk = rows[:, 0].astype(np.int64)
            ik = rows[:, 1].astype(np.int64)
            f = rows[:, 2:6]
            it = self.i_trunk
            c_old = cog[:-1]
            rk = f[:, 2:4] - c_old[kk, ik]
            rt = f[:, 2:4] - c_old[kk, it]
            vk = v_mid[kk, ik] + w_mid[kk, ik][:, None] * np.stack([-rk[:, 1], rk[:, 0]], -1)
            vt = v_mid[kk, it] + w_mid[kk, it][:, None] * np.stack([-rt[:, 1], rt[:, 0]], -1)
            work = dt * (f[:, 0] * (vt[:, 0] - vk[:, 0]) + f[:, 1] * (vt[:, 1] - vk[:, 1]))
            self.books["cut"] += float(work.sum())
            kb_ = kk * self.n + ik
            cut_fx = np.bincount(kb_, f[:, 0] * dt, m * self.n).reshape(m, self.n)
            cut_fy = np.bincount(kb_, f[:, 1] * dt, m * self.n).reshape(m, self.n)
            cut_t = np.bincount(kb_, (rk[:, 0] * f[:, 1] - rk[:, 1] * f[:, 0]) * dt,
                                m * self.n).reshape(m, self.n)
            K.split_cut_work(self.branch_energy, self.cut_p[:int(counts[K.I_NPART])], work,
                             rows[:, 6])
        # ---- rotation stops: each arm's angular momentum balance about its pivot
        j_r = self.j_r
        for b, pa, mass, inertia, piv, cyl_a, cyl_b, rest, kcyl, roller, lo, hi in self.arm_dyn:
            th = ang[1:, b]
            # Chipmunk applies a stop's impulse only while the arm is beyond it
            rel = th - (ang[1:, pa] if pa >= 0 else 0.0)
            active = (rel > hi) | (rel < lo)
            if not active.any():
                continue
            cth, sth = np.cos(th), np.sin(th)
            cx, cy = cg[:, b, 0], cg[:, b, 1]
            px, py = cx + cth * piv[0] - sth * piv[1], cy + sth * piv[0] + cth * piv[1]
            ex, ey = cx - px, cy - py  # centre of gravity from the pivot
            dvx, dvy = vel[1:, b, 0] - vel[:-1, b, 0], vel[1:, b, 1] - vel[:-1, b, 1]
            lhs = inertia * (w[1:, b] - w[:-1, b]) + mass * (ex * dvy - ey * dvx)
            known = roller_moment[:, b] + ex * jc_y[:, b] - ey * jc_x[:, b]
            known = known + cut_t[:, b] + ex * cut_fy[:, b] - ey * cut_fx[:, b]
            bx, by = cx + cth * cyl_b[0] - sth * cyl_b[1], cy + sth * cyl_b[0] + cth * cyl_b[1]
            if pa >= 0:
                tp = ang[1:, pa]
                ax_ = cg[:, pa, 0] + np.cos(tp) * cyl_a[0] - np.sin(tp) * cyl_a[1]
                ay_ = cg[:, pa, 1] + np.sin(tp) * cyl_a[0] + np.cos(tp) * cyl_a[1]
            else:
                ax_, ay_ = cyl_a
            dx, dy = bx - ax_, by - ay_
            dist = np.hypot(dx, dy)
            jcyl = kcyl * (rest - dist) * dt / dist  # impulse per unit of (dx, dy)
            known = known + (bx - px) * (dy * jcyl) - (by - py) * (dx * jcyl)
            if roller is not None:
                ir, m_r, tip = roller
                jrx = m_r * (vel[1:, ir, 0] - vel[:-1, ir, 0]) - jc_x[:, ir]
                jry = m_r * (vel[1:, ir, 1] - vel[:-1, ir, 1]) - jc_y[:, ir]
                tx = cx + cth * tip[0] - sth * tip[1] - px
                ty = cy + sth * tip[0] + cth * tip[1] - py
                known = known - (tx * jry - ty * jrx)
                known = known - (j_r * (w[1:, ir] - w[:-1, ir]) - roller_moment[:, ir])
            j_stop = np.where(active, lhs - known, 0.0)
            w_rel = w_mid[:, b] - (w_mid[:, pa] if pa >= 0 else 0.0)
            self.books["stops"] -= float(np.dot(j_stop, w_rel))
        # ---- keep the last state, clear the records
        self.last = st[-1:].copy()
        self.bf.num = 0
        self.ai.num = 0
        self.af.num = 0
        counts[K.I_NCHUNK] = counts[K.I_NSK] = counts[K.I_NCUT] = counts[K.I_NPART] = 0


def _frame(cols: dict[str, list]) -> pd.DataFrame:
    """The time series as a DataFrame: float columns in one block, flags as bool."""
    names = tuple(cols)
    n = len(cols[names[0]]) if names else 0
    if not n:
        return pd.DataFrame({k: [] for k in names})
    flags = [q for q, k in enumerate(names) if isinstance(cols[k][0], bool | np.bool_)]
    block = np.empty((n, len(names)))
    for q, k in enumerate(names):
        block[:, q] = cols[k]
    ts = pd.DataFrame(block, columns=column_index(names), copy=False)
    for q in flags:
        ts.isetitem(q, np.array(cols[names[q]], dtype=bool))
    return ts


@functools.lru_cache(maxsize=256)
def _least_clamp(arm, roller_radius: float) -> float:
    """Lower bound of the clamp an arm's cylinder alone gives over its range [N].

    :func:`headopt.sim.setup.static_clamps` on a fine grid of the arm's rotation between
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


def run_planar(scene: Scene, settings: Settings, stall_policy: StallPolicy | None,
               meta: dict[str, Any]) -> SimulationResult:
    """Run the planar model on a resolved scene.

    Parameters
    ----------
    scene : Scene
    settings : Settings
    stall_policy : StallPolicy or None
    meta : dict
        Recorded into the result.

    Returns
    -------
    SimulationResult
        ``ok=False`` with the reason on a numerical blow-up; never raises for one.
    """
    from headopt.laws.delimbing import branch_section_axes

    built = build_space(scene, settings)
    space: pymunk.Space = built["space"]
    trunk = built["trunk"]
    arms: list[_ArmState] = built["arms"]
    window: _SegmentWindow = built["window"]
    s_g, off_g, r_g = built["outline"]
    s0_g = float(s_g[0])
    h_g = float(s_g[1] - s_g[0])
    dt = settings.dt
    V = scene.feed_speed
    R = scene.roller_radius
    J_r = scene.head.drive.roller_inertia
    accel = V / settings.ramp_time
    trunk_len = scene.trunk.length
    max_time = settings.max_time or (3.0 * (scene.end_s - scene.start_s) / V + 5.0)
    knives = sorted((a for a in arms if a.kind == "knife"), key=lambda a: a.arm.tip[0])
    rollers = [a for a in arms if a.kind == "roller"]
    alpha = {c: float(g.clearance_angle) for c, g in scene.knives.items()}
    mu_knife = scene.head.knife_friction

    branches = []
    specs = scene.trunk.branches
    if specs:  # one vectorised evaluation of the law for all branches
        a_pars, _ = branch_section_axes(np.array([b.diameter for b in specs]),
                                        np.array([b.insertion_angle for b in specs]))
        branches = [_Branch(i, b, float(a)) for i, (b, a) in
                    enumerate(zip(specs, np.atleast_1d(a_pars).tolist(), strict=True))]
    side_lists = {1.0: [b for b in branches if b.spec.side > 0],
                  -1.0: [b for b in branches if b.spec.side < 0]}
    for lst in side_lists.values():
        lst.sort(key=lambda b: b.start)
    scene.prepare_tables([(b.index, comp) for b in branches
                          for comp in sorted({a.component for a in knives})])

    off_a, r_a = np.asarray(off_g, dtype=np.float64), np.asarray(r_g, dtype=np.float64)

    def geom(s):
        return K.outline_at(s, s0_g, h_g, off_a, r_a)

    def cylinder_energy():
        e = 0.0
        for a in arms:
            c = a.cyl
            pa = a.parent.local_to_world(c.anchor_a)
            pb = a.body.local_to_world(c.anchor_b)
            e += 0.5 * c.stiffness * (math.hypot(pb.x - pa.x, pb.y - pa.y) - c.rest_length) ** 2
        return e

    def spring_energy():
        return sum(0.5 * sp.stiffness * (sb.angle - sp.rest_angle) ** 2
                   for _, sb, sp in built["subframes"])

    events: list[dict] = []
    event_keys: list[tuple] = []  # (time it happened, phase, rank) for the final order

    def event(kind, subject, branch, start, end, peak, energy, detail="", *, key):
        events.append(dict(zip(EVENT_COLUMNS, (kind, subject, branch, start, end, peak,
                                               energy, detail), strict=True)))
        event_keys.append(key)

    cols: dict[str, list] = {k: [] for k in (
        "time_s", "trunk_position_m", "trunk_speed_m_s", "command_speed_m_s",
        "trunk_x_m", "trunk_y_m", "trunk_angle_rad", "total_power_kW", "slipping")}
    for a in arms:
        if a.kind == "knife":
            cols[f"force_{a.name}_N"] = []
            cols[f"penetration_{a.name}_m"] = []
        else:
            cols[f"torque_{a.name}_Nm"] = []
            cols[f"power_{a.name}_kW"] = []
            cols[f"slip_{a.name}_m_s"] = []
            cols[f"c_adh_{a.name}"] = []
            cols[f"traction_{a.name}_N"] = []
            cols[f"omega_{a.name}_rad_s"] = []
        cols[f"clamp_{a.name}_N"] = []
        cols[f"angle_{a.name}_rad"] = []
    for sf, _, _ in built["subframes"]:
        cols[f"angle_{sf.name}_rad"] = []

    # ---- books and state
    ke0 = 0.5 * sum(b.kinetic_energy for b in space.bodies)  # chipmunk omits the 1/2
    pe_cyl0, pe_spr0 = cylinder_energy(), spring_energy()
    failure = None
    stalled_final = False
    k_sample = settings.steps_per_sample
    t_sample = k_sample * dt
    n_steps_max = int(math.ceil(max_time / dt))
    done_reason = "time limit"
    n_window = max(1, int(round(settings.stall_time / t_sample)))
    slip_tol = max(settings.slip_speed_fraction * V, settings.slip_speed_floor)
    kin_limit = 50.0 * (0.5 * scene.trunk.mass * (2.0 * V) ** 2 + 1e4)
    for a in rollers:
        a.clamp = scene.nominal_roller_clamp
        a.cadh = scene.adhesion(2.0 * geom(scene.start_s - a.arm.tip[0] + knives[0].arm.tip[0]
                                           if knives else scene.start_s)[1], a.clamp)
        a.shape.friction = a.cadh
        a.slip_quiet = 0.0
        a.tq_sign = 1.0
    rec = _StepRecorder(space, trunk, arms, J_r, dt, len(branches), k_sample)
    lock_factor = settings.lock_factor
    bite_gap, bite_la = settings.bite_contact_gap, settings.bite_lookahead
    # columns of the online time series (written by the compiled loop)
    col = 7
    for a in arms:
        a.is_roller = a.kind == "roller"
        a.bidx = rec.index[a.roller.id if a.is_roller else a.body.id]
        a.col = col
        col += 1 if a.is_roller else 2
        a.tip_t = (a.tip_local.x, a.tip_local.y)
        a.pivot_t = (a.pivot_local.x, a.pivot_local.y)
        a.pivot_w = (tuple(a.parent.local_to_world(a.pivot_local))
                     if a.parent.body_type == pymunk.Body.STATIC else None)
        a.lock_floor = max(1.0, lock_factor * max(_least_clamp(a.arm, R if a.is_roller
                                                               else 0.0), 1.0))
    subframes = built["subframes"]
    n_col = col + len(subframes)

    # ---- the compiled loop's state (layout: headopt.sim.planar_kernel)
    I, F = window.I, window.F
    rec.I = I
    I[K.I_CHUNK], I[K.I_KS], I[K.I_NMAX], I[K.I_NWIN] = _CHUNK, k_sample, n_steps_max, n_window
    I[K.I_FIRST] = 0 if knives else -1
    I[K.I_POLICY] = stall_policy is not None
    I[K.I_MAXATT] = stall_policy.max_attempts if stall_policy is not None else 0
    I[K.I_ITR], I[K.I_NBODY], I[K.I_NCOL] = rec.i_trunk, rec.n, n_col
    I[K.I_BF], I[K.I_AF], I[K.I_AI] = (chipmunk_c.address(x) for x in (rec.bf, rec.af, rec.ai))
    I[K.I_BDATA], I[K.I_ADATA] = chipmunk_c.address(rec.bdata), chipmunk_c.address(rec.adata)
    F[K.F_VCMD], F[K.F_TARGET], F[K.F_SUP] = 0.0, V, scene.start_s
    F[K.F_DT], F[K.F_V], F[K.F_R], F[K.F_ACCEL] = dt, V, R, accel
    F[K.F_SLOW] = settings.stall_speed_fraction * V
    F[K.F_STALL_TIME], F[K.F_TSAMPLE] = settings.stall_time, t_sample
    F[K.F_MAXPEN], F[K.F_MAXANG] = settings.max_penetration, settings.max_trunk_angle
    F[K.F_KINLIM], F[K.F_START], F[K.F_END] = kin_limit, scene.start_s, scene.end_s
    if stall_policy is not None:
        F[K.F_BACKD], F[K.F_BACKFRAC] = (stall_policy.back_distance,
                                         stall_policy.back_speed_fraction)
    F[K.F_WINDOW], F[K.F_EDGE], F[K.F_RAMP] = _WINDOW, _EDGE_RADIUS, _CUT_RAMP
    comps = sorted({a.component for a in knives})
    kf = np.zeros((len(knives), 6))
    ki = np.zeros((len(knives), 8), dtype=np.int64)
    for k, a in enumerate(knives):
        kf[k] = (a.side, a.tip_t[0], a.tip_t[1], math.nan, 0.0, 0.0)
        ki[k] = (rec.index[a.body.id], chipmunk_c.address(a.body._body), 1, 0,
                 comps.index(a.component), 0 if a.side > 0 else 1, a.order, a.col)
    rf = np.array([(a.side, a.cadh) for a in rollers], dtype=np.float64).reshape(-1, 2)
    ri = np.array([(rec.index[a.roller.id], chipmunk_c.address(a.shape._shape),
                    chipmunk_c.address(a.motor._constraint), a.roller.id, a.col)
                   for a in rollers], dtype=np.int64).reshape(-1, 5)
    nb = len(branches)
    bfl = np.array([(b.start, b.a_par, b.spec.diameter, 0.0, 0.0, math.nan, math.nan)
                    for b in branches], dtype=np.float64).reshape(nb, 7)
    bin_ = np.zeros((nb, 2), dtype=np.int64)
    bin_[:, 1] = -1
    blist = np.zeros((2, max(nb, 1)), dtype=np.int64)
    blen = np.zeros(2, dtype=np.int64)
    for q, side in enumerate((1.0, -1.0)):
        blen[q] = len(side_lists[side])
        blist[q, :blen[q]] = [b.index for b in side_lists[side]]
    tabidx = np.zeros((nb, max(len(comps), 1)), dtype=np.int64)
    tab_rows, tab_apar = [], []
    for b in branches:
        for c, comp in enumerate(comps):
            tab = scene.table(b.index, comp)
            tabidx[b.index, c] = len(tab_rows)
            tab_rows.append(tab.values_array)
            tab_apar.append(tab.axis_parallel)
    tabv = np.array(tab_rows, dtype=np.float64).reshape(len(tab_rows), -1) if tab_rows \
        else np.zeros((1, 2))
    tab_apar = np.array(tab_apar or [1.0], dtype=np.float64)
    adh = scene.adhesion
    ad_d, ad_f = np.asarray(adh._d, dtype=np.float64), np.asarray(adh._f, dtype=np.float64)
    ad_c = np.ascontiguousarray(adh.values, dtype=np.float64)
    sub_i = np.array([rec.index[sb.id] for _, sb, _ in subframes], dtype=np.int64)
    sub_f = np.array([sp.damping for _, _, sp in subframes], dtype=np.float64)
    body_ptrs = np.array([chipmunk_c.address(b._body) for b in space.bodies], dtype=np.int64)
    n_rows = n_steps_max // k_sample + 2
    smat = np.zeros((n_rows, n_col))
    hist = np.full(n_rows + n_window + 2, scene.start_s)
    evl = np.zeros((nb + 1, 6))
    cur = rec.last[0].copy()

    # ---- output-only measures and detectors, for all samples of a chunk at once
    # (called by the recorder with the states after and before each sample's step and
    # the contact sums of each arm over it; same criteria as documented in Settings)
    idx = rec.index
    i_tr = rec.i_trunk
    done = [0]  # samples already measured
    j_r, slip_release = J_r, settings.slip_release_time
    lock_time_s = settings.lock_time

    def geom_v(s):
        """:func:`geom` on an array (the same arithmetic; NaN where s is not finite)."""
        return K.geom_many(np.ascontiguousarray(s, dtype=np.float64), s0_g, h_g, off_a, r_a)

    def samples(ks, st1, st0, cog1, sums, mj):
        n_s = len(ks)
        r0 = done[0]
        done[0] += n_s
        tt = smat[r0:r0 + n_s, 0]
        v_ax_s = smat[r0:r0 + n_s, 2]
        v_cmd_s = smat[r0:r0 + n_s, 3]
        th_t = st1[:, i_tr, 0]
        rvx, rvy = np.cos(th_t), np.sin(th_t)
        dirn = np.where(v_ax_s >= 0, 1.0, -1.0)
        total = np.zeros(n_s)
        slipping_any = np.zeros(n_s, dtype=bool)
        for a in arms:
            o = a.order
            jn, jt, mx, my, cnt, jx, jy = (sums[q][:, o] for q in range(7))
            has = cnt > 0
            cnt1 = np.where(has, cnt, 1.0)
            cx = np.where(has, mx / cnt1, np.nan)
            cy = np.where(has, my / cnt1, np.nan)
            normal = jn / dt
            traction = jt / dt
            b = idx[a.body.id]
            pa = idx.get(a.parent.id, -1) if a.pivot_w is None else -1
            th_a = st1[:, b, 0]
            rel = th_a - (st1[:, pa, 0] if pa >= 0 else 0.0)
            cols[f"clamp_{a.name}_N"].extend(normal.tolist())
            cols[f"angle_{a.name}_rad"].extend(rel.tolist())
            if a.is_roller:
                ir = a.bidx
                cr = st1[:, ir, 1:3]
                jang = np.where(has, (cx - cr[:, 0]) * jy - (cy - cr[:, 1]) * jx, 0.0)
                w_now, w_before = st1[:, ir, 5], st0[:, ir, 5]
                tau = j_r * (w_now - w_before) / dt - jang / dt
                known = np.abs(tau) > 1e-9
                pick = np.maximum.accumulate(np.where(known, np.arange(n_s), -1))
                sign = np.where(tau > 0, 1.0, -1.0)
                tq = np.where(pick >= 0, sign[np.maximum(pick, 0)], a.tq_sign)
                a.tq_sign = float(tq[-1])
                jm = mj[:, rollers.index(a)] / dt
                arm_w = st1[:, b, 5]
                power = jm * tq * (w_now - arm_w)
                total = total + power
                # slip: the roller's surface speed against the trunk's at the contact
                ctx, cty = cog1[:, i_tr, 0], cog1[:, i_tr, 1]
                vrx = st1[:, ir, 3] - w_now * (cy - cr[:, 1])
                vry = st1[:, ir, 4] + w_now * (cx - cr[:, 0])
                w_t = st1[:, i_tr, 5]
                vtx = st1[:, i_tr, 3] - w_t * (cy - cty)
                vty = st1[:, i_tr, 4] + w_t * (cx - ctx)
                slip = np.where(has, (vrx - vtx) * rvx + (vry - vty) * rvy, 0.0)
                slipping = (np.abs(slip) > slip_tol) & (np.abs(v_cmd_s) > slip_tol)
                slipping_any |= slipping
                cols[f"torque_{a.name}_Nm"].extend((jm * tq * a.side).tolist())
                cols[f"power_{a.name}_kW"].extend((power / 1e3).tolist())
                cols[f"slip_{a.name}_m_s"].extend(slip.tolist())
                cols[f"traction_{a.name}_N"].extend(traction.tolist())
                cols[f"omega_{a.name}_rad_s"].extend((w_now * a.side).tolist())
                if slipping.any() or a.slipping:
                    for q in range(n_s):
                        t_q = float(tt[q])
                        if slipping[q]:
                            if not a.slipping:
                                a.slip_start, a.slip_peak = t_q, 0.0
                            a.slipping = True
                            a.slip_quiet = 0.0
                            a.slip_peak = max(a.slip_peak, abs(float(slip[q])))
                        elif a.slipping:
                            a.slip_quiet += t_sample
                            if a.slip_quiet >= slip_release:
                                event("slip", a.name, -1, a.slip_start, t_q - a.slip_quiet,
                                      math.nan, math.nan,
                                      f"peak slip speed {a.slip_peak:.3f} m/s",
                                      key=(t_q, 0, 3 * o))
                                a.slipping = False
                tang = -traction * dirn
            else:
                tang = (mu_knife * normal
                        + smat[r0:r0 + n_s, a.col]) * dirn
            # over-centre: the tangential load's moment about the pivot closes the arm
            # and has driven its normal force well above the cylinder's own clamp
            test = has & (normal > a.lock_floor)
            closing = np.zeros(n_s, dtype=bool)
            if test.any():
                if a.pivot_w is not None:
                    px, py = a.pivot_w
                else:
                    tp = st1[:, pa, 0]
                    px = st1[:, pa, 1] + np.cos(tp) * a.pivot_t[0] - np.sin(tp) * a.pivot_t[1]
                    py = st1[:, pa, 2] + np.sin(tp) * a.pivot_t[0] + np.cos(tp) * a.pivot_t[1]
                moment = ((cx - px) * tang * rvy - (cy - py) * tang * rvx) * a.open_sign
                test &= moment < 0.0
                if test.any():
                    own = static_clamps(a.arm, np.where(test, rel, 0.0),
                                        R if a.is_roller else 0.0)
                    closing = test & (normal > lock_factor * np.maximum(own, 1.0))
            if closing.any() or a.locked or a.lock_time:
                for q in range(n_s):
                    t_q = float(tt[q])
                    if closing[q]:
                        a.lock_time += t_sample
                        a.lock_peak = max(a.lock_peak, float(normal[q]))
                        if not a.locked and a.lock_time >= lock_time_s:
                            a.locked = True
                            a.lock_start = t_q - a.lock_time
                    elif a.locked or a.lock_time:
                        if a.locked:
                            event("locking", a.name, -1, a.lock_start, t_q, math.nan,
                                  math.nan, f"normal force up to {a.lock_peak:.0f} N driven "
                                  "by the feed load", key=(t_q, 0, 3 * o + 1))
                        a.locked = False
                        a.lock_time = 0.0
                        a.lock_peak = 0.0
            if not a.is_roller:
                # biting: the edge on the stem faces a surface that rises, over the
                # look-ahead and relative to the edge's path, above the clearance angle
                c_a, s_a = np.cos(th_a), np.sin(th_a)
                ex = st1[:, b, 1] + c_a * a.tip_t[0] - s_a * a.tip_t[1]
                ey = st1[:, b, 2] + s_a * a.tip_t[0] + c_a * a.tip_t[1]
                dx, dy = ex - st1[:, i_tr, 1], ey - st1[:, i_tr, 2]
                lx, ly = rvx * dx + rvy * dy, -rvy * dx + rvx * dy
                s = -lx
                off, r = geom_v(s)
                gap = a.side * (ly - off) - r - _EDGE_RADIUS
                near = (gap < bite_gap) & (normal > 1.0)
                bite = np.zeros(n_s, dtype=bool)
                if near.any():
                    off2, r2 = geom_v(np.minimum(s + bite_la, trunk_len))
                    rise = a.side * (off2 - off) + (r2 - r)
                    slope = rise / bite_la + a.side * np.tan(th_t)
                    bite = near & (np.arctan(slope) > alpha[a.component])
                if bite.any() or a.biting:
                    for q in range(n_s):
                        t_q = float(tt[q])
                        if bite[q] and not a.biting:
                            a.bite_start = t_q
                        if not bite[q] and a.biting:
                            event("biting", a.name, -1, a.bite_start, t_q, math.nan,
                                  math.nan, "stem surface ahead steeper than the clearance "
                                  "angle", key=(t_q, 0, 3 * o + 2))
                        a.biting = bool(bite[q])
        cols["total_power_kW"].extend((total / 1e3).tolist())
        cols["slipping"].extend(slipping_any.tolist())

    rec.on_samples = samples
    kernel_args = (window.fp, I, F, cur, kf, ki, rf, ri, bfl, bin_, blist, blen, tabv,
                   tab_apar, tabidx, off_a, r_a, ad_d, ad_f, ad_c, window.seg, window.pts,
                   sub_i, sub_f, body_ptrs, rec.ends, rec.motor_j, rec.cut_f, rec.cut_p,
                   rec.sample_k, smat, hist, evl)
    n_ev = 0
    while True:
        code = K.advance(*kernel_args)
        for e in range(n_ev, int(I[K.I_NEV])):  # branches severed
            bi = int(evl[e, 2])
            branches[bi].row = len(events)  # its energy is filled in from the books
            event("branch", arms[int(evl[e, 1])].name, bi, float(evl[e, 3]),
                  float(evl[e, 4]), float(evl[e, 5]), math.nan,
                  f"diameter {branches[bi].spec.diameter * 1e3:.0f} mm",
                  key=(float(evl[e, 4]), 2, 0))
        n_ev = int(I[K.I_NEV])
        t = int(I[K.I_STEP]) * dt
        if code == K.DONE_CHUNK:
            rec.reduce()
            continue
        if code == K.DONE_FAIL:
            why = int(I[K.I_FAIL])
            if why == K.FAIL_NONFINITE:
                failure = f"numerical blow-up: non-finite trunk state at t = {t:.4f} s"
            elif why == K.FAIL_ANGLE:
                failure = (f"numerical blow-up: trunk rotated {F[K.F_INFO1]:.3f} rad (> "
                           f"{settings.max_trunk_angle} rad) at t = {t:.4f} s")
            elif why == K.FAIL_PENETRATION:
                max_pen = settings.max_penetration
                name, dist = rec.penetrating_arm(max_pen)
                failure = (f"numerical blow-up: {name} penetrates the stem by "
                           f"{-dist * 1e3:.1f} mm (> {max_pen * 1e3:.0f} mm) "
                           f"at t = {t:.4f} s")
            else:
                failure = (f"numerical blow-up: kinetic energy {F[K.F_INFO1]:.3g} J grew "
                           f"beyond {kin_limit:.3g} J without input at t = {t:.4f} s")
            break
        if code == K.DONE_STALL:
            engaged = [b for b in branches if bin_[b.index, 1] >= 0 and not bin_[b.index, 0]]
            detail = ", ".join(f"branch {b.index} at p = {bfl[b.index, 3] * 1e3:.0f}/"
                               f"{b.a_par * 1e3:.0f} mm" for b in engaged)
            event("stall", knives[int(bin_[engaged[0].index, 1])].name, engaged[0].index,
                  float(F[K.F_INFO0]), t, max(float(bfl[b.index, 4]) for b in engaged),
                  math.nan, detail, key=(t, 1, 0))
            if I[K.I_STALL_FINAL]:
                stalled_final = True
                done_reason = "stalled"
                break
            event("backoff", "operator", -1, t, math.nan, math.nan, math.nan,
                  f"attempt {int(I[K.I_ATTEMPTS])} of {stall_policy.max_attempts}",
                  key=(t, 1, 1))
            continue
        if code == K.DONE_END:
            done_reason = "delimbed"
        break
    # the run's state back from the compiled loop's arrays
    step = int(I[K.I_STEP])
    s_upper = float(F[K.F_SUP])
    attempts = int(I[K.I_ATTEMPTS])
    w_damp = float(F[K.F_WDAMP])
    for b in branches:
        b.severed = bool(bin_[b.index, 0])
        kb = int(bin_[b.index, 1])
        b.knife = knives[kb] if kb >= 0 else None
        b.pmax, b.peak, b.t_start = (float(v) for v in bfl[b.index, 3:6])
    n_s = int(I[K.I_NSAMP])
    online = ["time_s", "trunk_position_m", "trunk_speed_m_s", "command_speed_m_s",
              "trunk_x_m", "trunk_y_m", "trunk_angle_rad"]
    for a in arms:
        online += [f"c_adh_{a.name}"] if a.is_roller else [f"force_{a.name}_N",
                                                           f"penetration_{a.name}_m"]
    online += [f"angle_{sf.name}_rad" for sf, _, _ in subframes]
    for j, name in enumerate(online):
        cols[name] = smat[:n_s, j].tolist()
    # ---- the books: exact work of every impulse over every step
    rec.reduce()
    books = rec.books
    w_motor, w_cut, peak_torque = books["motor"], books["cut"], rec.peak_motor
    w_loss = books["contact_roller"] + books["contact_knife"] + books["stops"]
    branch_energy = rec.branch_energy
    for b in branches:
        if b.row is not None:
            events[b.row]["energy_J"] = float(branch_energy[b.index])
    # ---- close open episodes
    t_end = step * dt
    for a in arms:
        if a.slipping:
            event("slip", a.name, -1, a.slip_start, t_end, math.nan, math.nan,
                  f"peak slip speed {a.slip_peak:.3f} m/s", key=(t_end, 3, 3 * a.order))
        if a.locked:
            event("locking", a.name, -1, a.lock_start, t_end, math.nan, math.nan,
                  f"normal force up to {a.lock_peak:.0f} N driven by the feed load",
                  key=(t_end, 3, 3 * a.order + 1))
        if a.biting:
            event("biting", a.name, -1, a.bite_start, t_end, math.nan, math.nan,
                  "stem surface ahead steeper than the clearance angle",
                  key=(t_end, 3, 3 * a.order + 2))
    for b in branches:
        if not b.severed:
            event("branch_uncut", b.knife.name if b.knife is not None else "", b.index,
                  b.t_start, math.nan, b.peak, float(branch_energy[b.index]),
                  f"reached p = {b.pmax * 1e3:.0f} of {b.a_par * 1e3:.0f} mm", key=(t_end, 4, 0))
    event("end", "run", -1, t_end, t_end, math.nan, math.nan, done_reason, key=(t_end, 5, 0))
    ts = _frame(cols)
    # chronological, as they happened (the detectors of the samples report per chunk)
    order = sorted(range(len(events)), key=event_keys.__getitem__)
    ev = pd.DataFrame({c: [events[i][c] for i in order] for c in EVENT_COLUMNS},
                      columns=list(EVENT_COLUMNS))
    meta = dict(meta)
    meta.update(end_reason=done_reason, stalled=stalled_final, attempts=attempts,
                roller_radius_m=R, nominal_roller_clamp_N=scene.nominal_roller_clamp)
    geometry = {"outline": (s_g, off_g, r_g), "arms": [
        {"name": a.name, "kind": a.kind, "pivot": a.arm.pivot, "tip": a.arm.tip,
         "side": a.side, "station": a.arm.station} for a in arms],
        "roller_radius": R, "saw": scene.head.saw, "placement": built["placement"],
        "subframes": [(sf.name, sf.hinge) for sf, _, _ in built["subframes"]]}
    if failure:
        res = failed_result(failure, meta, ts, ev)
        res.geometry = geometry
        return res
    ke1 = 0.5 * sum(b.kinetic_energy for b in space.bodies)
    pe_cyl1, pe_spr1 = cylinder_energy(), spring_energy()
    energy = {"motor_J": w_motor, "cylinders_J": pe_cyl0 - pe_cyl1, "cutting_J": w_cut,
              "contact_losses_J": w_loss, "roller_contact_losses_J": books["contact_roller"],
              "knife_contact_losses_J": books["contact_knife"],
              "stop_losses_J": books["stops"], "damper_losses_J": w_damp,
              "kinetic_change_J": ke1 - ke0, "spring_change_J": pe_spr1 - pe_spr0}
    energy["residual_J"] = (energy["motor_J"] + energy["cylinders_J"] - w_cut - w_loss - w_damp
                            - energy["kinetic_change_J"] - energy["spring_change_J"])
    distance = max(s_upper - scene.start_s, 0.0)
    n_cut = sum(1 for b in branches if b.severed)
    kpis = compute_kpis(ts, ev, motor_work=w_motor, duration=t_end, distance=distance,
                        peak_torque=peak_torque, n_branches=len(branches), n_cut=n_cut)
    return SimulationResult(ok=True, failure_reason=None, kpis=kpis, timeseries=ts, events=ev,
                            energy=energy, meta=meta, geometry=geometry)
