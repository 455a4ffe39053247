"""The planar model's compiled step loop: :func:`advance` and its per-step work.

:func:`advance` steps the space and runs everything that feeds back into the run, step by
step, without Python in between; the output samples only record. Each step, in this
order:

1. the drive: the slew-limited speed command and the motors' rates (:func:`_drive`), or
   the hydraulic motors' torques (:func:`_hydraulic_torques`);
2. the cutting law at each armed knife edge (:func:`_cut_at_knives`): branch engagement,
   penetration, F(p) from the branch's table with its unloading in the kerf
   (:func:`_kerf_force`), the force pair on the trunk and the knife, severing at
   ``p = Φ//``;
3. with the grip law, the rollers' compliant contacts (:func:`_roller_grip`) and the knife
   edges' crushing contacts (:func:`_edge_contacts`), each force pair applied and recorded
   by one helper (:func:`_apply_pair`), and the arms' compliant stops
   (:func:`_arm_stops`);
4. Chipmunk's step and the records of bodies, contacts and motor impulses for the energy
   books (:func:`_step_space`), with whether the step is in a branch contact's window
   and the hydraulic input power;
5. the detectors on the new state (:func:`headopt.sim.planar.detect.detect`), and at
   each output sample its online columns
   (:func:`headopt.sim.planar.kernel._write_sample`).

The helpers are compiled into :func:`advance` (``inline="always"``), so the loop runs as
one function (called per step, functions taking the records and arrays made the loop
~10 % slower) and does the same IEEE operations in the same order as when it was written
out in one body: a run gives the same numbers to the last bit. The records and constants
are :mod:`headopt.sim.planar.kernel`'s.
"""

from __future__ import annotations

import math

from numba import carray, njit

from headopt.sim.core.control import coulomb_direction, slew
from headopt.sim.core.cutting import kerf_reentry, lifted_penetration, off_stem, table_force
from headopt.sim.core.hydraulics import (
    B_INPUT,
    M_DP,
    M_FLOW,
    M_SPEED,
    M_TORQUE,
    S_PUMP_P,
    S_PUMP_Q,
    circuit_step,
)
from headopt.sim.core.surface import depth_slope
from headopt.sim.planar import chipmunk as C
from headopt.sim.planar import kernel as K
from headopt.sim.planar.detect import _policy_tail, detect
from headopt.sim.planar.kernel import (
    ANGLE,
    DONE_CHUNK,
    DONE_FAIL,
    DONE_TIME,
    FAIL_PENETRATION,
    FP_APPLY_FORCE,
    FP_ARB_FN,
    FP_EACH_ARB,
    FP_GET_ANGLE,
    FP_GET_ANGULAR_VELOCITY,
    FP_GET_IMPULSE,
    FP_GET_POSITION,
    FP_GET_VELOCITY,
    FP_SET_RATE,
    FP_SET_TORQUE,
    FP_STEP,
    N_RF,
    OMEGA,
    POS_X,
    POS_Y,
    RF_FX,
    RF_FY,
    RF_N,
    RF_NX,
    RF_NY,
    RF_SLIP,
    RF_T,
    RF_U,
    RF_UT,
    RF_X,
    RF_Y,
    VEL_X,
    VEL_Y,
    _adhesion,
    _edge,
    _grip_area,
    _write_sample,
    local_to_world,
    outline_at,
    outline_slope_at,
    world_to_local,
)

__all__ = ["advance"]


@njit(cache=True)
def advance(fp, config, state, window, cur, knives, rollers, branches, cutting, outline,
            adhesion, segments, bodies, records, output, grip, hyd):
    """Step the run until a chunk of records is full, a stall, a failure or the end.

    ``fp``: the C functions' addresses (:data:`~headopt.sim.planar.kernel.FP_NAMES`);
    ``config``, ``state``, ``window``: one-element ``CONFIG``, ``STATE``, ``WINDOW``
    arrays (:mod:`headopt.sim.planar.kernel`); ``cur`` (bodies x 6): the bodies' last
    recorded states; ``knives``, ``rollers``, ``branches``: ``KNIFE``, ``ROLLER``,
    ``BRANCH`` records; then the named tuples of arrays (``grip``: the grip law's table,
    used when ``config.grip``; ``hyd``: the :data:`~headopt.sim.core.hydraulics.Circuit`
    of the rollers' oil supply, used when ``config.hydraulic``). Returns one of
    ``DONE_*``; the state is in the records.
    """
    (fp, window, cur, knives, rollers, branches, cutting, outline, adhesion, segments,
     bodies, records, output, grip) = _unowned_inputs(
        fp, window, cur, knives, rollers, branches, cutting, outline, adhesion, segments,
        bodies, records, output, grip)
    cfg = config[0]
    st = state[0]
    win = window[0]
    cut_shares = records.cut_shares
    dt = cfg.dt
    nk = knives.shape[0]
    width = cutting.by_side.shape[1]
    state_frame(cfg, st, cur, knives)
    if st.resume == 1:  # the rest of the detection that reported a stall
        st.resume = 0
        code = _policy_tail(cfg, st)
        if code >= 0:
            return code
    while st.step < cfg.n_steps_max:
        # a full chunk of records (or cutting records near their capacity) is reduced
        if st.n_chunk >= cfg.chunk or st.n_part + nk * width > cut_shares.shape[0]:
            return DONE_CHUNK
        step = st.step
        nch = st.n_chunk
        t = step * dt
        v_cmd = _drive(fp, cfg, st, rollers, dt)
        if cfg.hydraulic:
            e_in = hyd.books[B_INPUT]
            _hydraulic_torques(fp, st, cur, rollers, hyd, v_cmd / cfg.roller_radius, dt)
            records.hydraulic_power[nch] = (hyd.books[B_INPUT] - e_in) / dt
        _cut_at_knives(fp, cfg, st, win, cur, knives, branches, cutting, outline, records,
                       output.severed, t, nch)
        if st.n_engaged > 0:  # a branch contact's window: its cut and the response
            st.contact_end = step + 1 + cfg.tail_steps
        records.contact[nch] = step < st.contact_end
        if cfg.ground_drag > 0.0:
            _ground_drag(fp, cfg, st, cur, dt)
        if cfg.grip:
            _roller_grip(fp, cfg, st, win, cur, rollers, grip, adhesion, outline,
                         records.roller_forces, nch, dt)
            _edge_contacts(fp, cfg, st, win, cur, knives, outline, records.knife_forces, nch,
                           dt)
            _arm_stops(fp, cur, bodies.stops, records.stop_torque, nch, dt)
        _step_space(fp, cfg, st, cur, rollers, bodies, records, nch, dt)
        state_frame(cfg, st, cur, knives)
        step += 1
        st.step = step
        code = detect(fp, cfg, st, window, cur, knives, rollers, branches, cutting, outline,
                      adhesion, segments, bodies, records, output)
        if code != DONE_FAIL and step % cfg.steps_per_sample == 0:
            _write_sample(cfg, st, cur, knives, rollers, bodies, records, output)
        if code >= 0:
            return code
    return DONE_TIME


@njit(cache=True, inline="always")
def state_frame(cfg, st, cur, knives):
    """The trunk's rotation and every knife's edge at the bodies' state ``cur``.

    Made once per state (the loop's start and each step's new state): the drive, the
    contacts and the cutting law before the next step and the detectors and samples
    after this one read them (``st.trunk_cos``, ``st.trunk_sin``, the knives' ``edge_*``),
    the same values as computed where they are read.
    """
    itr = cfg.trunk_record
    ta = cur[itr, ANGLE]
    tca, tsa = math.cos(ta), math.sin(ta)
    st.trunk_cos, st.trunk_sin = tca, tsa
    ttx, tty = cur[itr, POS_X], cur[itr, POS_Y]
    for k in range(knives.shape[0]):
        knife = knives[k]
        knife.edge_x, knife.edge_y, knife.edge_s, knife.edge_offset = _edge(
            cur, knife, tca, tsa, ttx, tty)


@njit(cache=True, inline="always")
def edge_at(knife):
    """A knife's edge at the bodies' last state (:func:`state_frame`), as :func:`_edge`."""
    return knife.edge_x, knife.edge_y, knife.edge_s, knife.edge_offset


@njit(cache=True, inline="always")
def _unowned(a):
    """A view of array ``a`` without a reference count (its owner outlives it).

    Each helper inlined into :func:`advance` binds its array arguments anew, and numba
    counts a reference to each array (every array of a named tuple) at each binding:
    some 170 atomic increments and as many decrements a step, ~15 % of a step at
    0.25 ms. A view made by ``carray`` has no owner to count (its increments test a null
    pointer); :func:`advance`'s arguments own the memory for the whole call.
    """
    if not a.flags.c_contiguous:
        raise ValueError("the planar loop's arrays must be C-contiguous")
    return carray(C.voidptr(a.ctypes.data), a.shape, a.dtype)


@njit(cache=True, inline="always")
def _unowned_inputs(fp, window, cur, knives, rollers, branches, cutting, outline, adhesion,
                    segments, bodies, records, output, grip):
    """:func:`advance`'s array arguments as views without reference counts (:func:`_unowned`)."""
    u = _unowned
    return (u(fp), u(window), u(cur), u(knives), u(rollers), u(branches),
            K.Cutting(u(cutting.by_side), u(cutting.n_by_side), u(cutting.tables),
                      u(cutting.table_axis), u(cutting.table_row)),
            K.Outline(u(outline.offset), u(outline.radius)),
            K.Adhesion(u(adhesion.diameters), u(adhesion.forces), u(adhesion.values)),
            K.Segments(u(segments.shapes), u(segments.points)),
            K.Bodies(u(bodies.subframe_record), u(bodies.subframe_damping),
                     u(bodies.pointers), u(bodies.stops), u(bodies.recorded)),
            K.Records(u(records.step_ends), u(records.motor_impulse), u(records.cut_forces),
                      u(records.cut_shares), u(records.sample_steps),
                      u(records.roller_forces), u(records.knife_forces),
                      u(records.contact), u(records.hydraulic_power),
                      u(records.stop_torque), u(records.states)),
            K.Output(u(output.samples), u(output.progress), u(output.severed),
                     u(output.hydraulic)),
            K.Grip(u(grip.diameters), u(grip.area), u(grip.volume), u(grip.consts)))


@njit(cache=True, inline="always")
def _drive(fp, cfg, st, rollers, dt):
    """The speed command after its slew; the motors' rates change only with it."""
    v_cmd, target = st.v_cmd, st.target
    if v_cmd != target:
        v_cmd = slew(v_cmd, target, cfg.accel * dt)
        st.v_cmd = v_cmd
        rate = v_cmd / cfg.roller_radius
        if not cfg.hydraulic:
            for j in range(rollers.shape[0]):
                C.call_v_pd(fp[FP_SET_RATE], rollers[j].motor, -rollers[j].side * rate)
    return v_cmd


@njit(cache=True, inline="always")
def _hydraulic_torques(fp, st, cur, rollers, circuit, w_cmd, dt):
    """The hydraulic drive (:mod:`headopt.sim.core.hydraulics`) over one step.

    The rollers' motors on their one oil supply: each motor's torque from the circuit's
    pressures, on the roller and (reaction) on its arm; the feed sense of a roller's
    speed relative to its arm is side x (w_r - w_arm).
    """
    motors = circuit.motors
    for j in range(rollers.shape[0]):
        rl = rollers[j]
        motors[j, M_SPEED] = rl.side * (cur[rl.record, OMEGA] - cur[rl.arm_record, OMEGA])
    circuit_step(circuit, w_cmd, dt)
    st.pump_pressure = circuit.state[S_PUMP_P]
    st.pump_flow = circuit.state[S_PUMP_Q]
    for j in range(rollers.shape[0]):
        rl = rollers[j]
        torque = motors[j, M_TORQUE]
        rl.p, rl.q, rl.torque = motors[j, M_DP], motors[j, M_FLOW], torque
        C.call_v_pd(fp[FP_SET_TORQUE], rl.body, rl.side * torque)
        C.call_v_pd(fp[FP_SET_TORQUE], rl.arm_body, -rl.side * torque)


@njit(cache=True, inline="always")
def _ground_drag(fp, cfg, st, cur, dt):
    """The ground's Coulomb drag on the trunk, at its centre of gravity along its axis.

    Against the axial speed of the step's start (regularised), its work booked in
    ``st.ground_work`` (dissipated, >= 0).
    """
    tca, tsa, ttx, tty = _trunk_frame(cfg, st, cur)
    itr = cfg.trunk_record
    v_ax = cur[itr, VEL_X] * tca + cur[itr, VEL_Y] * tsa
    f = -cfg.ground_drag * coulomb_direction(v_ax, cfg.ground_v_reg)
    gx, gy = local_to_world(tca, tsa, ttx, tty, cfg.trunk_cog_x, cfg.trunk_cog_y)
    C.call_v_pdddd(fp[FP_APPLY_FORCE], cfg.trunk, f * tca, f * tsa, gx, gy)
    st.ground_work -= f * v_ax * dt


@njit(cache=True, inline="always")
def _trunk_frame(cfg, st, cur):
    """The trunk's rotation (cos, sin) and position, from its last record."""
    itr = cfg.trunk_record
    return st.trunk_cos, st.trunk_sin, cur[itr, POS_X], cur[itr, POS_Y]


@njit(cache=True, inline="always")
def _cut_at_knives(fp, cfg, st, win, cur, knives, branches, cutting, outline, records,
                   severed_log, t, nch):
    """The cutting law at the armed knives: the force pair of each on trunk and knife."""
    nk = knives.shape[0]
    any_armed = False
    for k in range(nk):
        if knives[k].armed:
            any_armed = True
            break
    if not any_armed:
        return
    tca, tsa, ttx, tty = _trunk_frame(cfg, st, cur)
    gx, gy = local_to_world(tca, tsa, ttx, tty, cfg.trunk_cog_x, cfg.trunk_cog_y)
    c1, s1, tx1, ty1 = _trunk_ahead(cfg, cur, gx, gy, cfg.dt)
    for k in range(nk):
        knife = knives[k]
        if not knife.armed:
            continue
        ewx, ewy, s, locy = edge_at(knife)
        # the edge's gap off the stem surface here (its lift, where positive)
        o, rr = outline_at(s, win.s0, win.h, outline.offset, outline.radius)
        gap = knife.side * (locy - o) - rr - cfg.edge_radius
        # the edge's travel and the change of its gap over the step ahead, extrapolated
        # from the last step (none on the first armed step): Chipmunk moves the bodies
        # before it applies the forces to their velocities, so the law is read where the
        # edge is after the step's motion (``_kerf_force``)
        lx1, ly1 = _edge_ahead(cur, knife, c1, s1, tx1, ty1, cfg.dt)
        o1, rr1 = outline_at(-lx1, win.s0, win.h, outline.offset, outline.radius)
        travel = -lx1 - s
        d_gap = knife.side * (ly1 - o1) - rr1 - cfg.edge_radius - gap
        knife.s_prev = s
        knife.gap_prev = gap
        p0 = st.n_part
        ftot = _knife_branches(cfg, st, knife, k, branches, cutting, records.cut_shares,
                               severed_log, s, gap, t, travel, gap + d_gap)
        knife.force = ftot
        if ftot > 0.0:  # the force pair on the trunk and the knife, at the edge
            fx, fy = ftot * tca, ftot * tsa
            ewx, ewy = _lever_ahead(cur, knife.record, ewx, ewy, cfg.dt)
            C.call_v_pdddd(fp[FP_APPLY_FORCE], cfg.trunk, -fx, -fy, ewx, ewy)
            C.call_v_pdddd(fp[FP_APPLY_FORCE], knife.body, fx, fy, ewx, ewy)
            c = st.n_cut
            pair = records.cut_forces[c]
            pair.step = nch
            pair.knife = knife.record
            pair.fx = fx
            pair.fy = fy
            pair.x = ewx
            pair.y = ewy
            pair.force = ftot
            st.n_cut = c + 1
        else:
            st.n_part = p0  # (no share is recorded without a force)


@njit(cache=True, inline="always")
def _lever_ahead(cur, rk, ewx, ewy, dt):
    """EXPERIMENT: the edge's lever about the knife's centre of gravity rotated by w dt."""
    kx, ky = cur[rk, POS_X], cur[rk, POS_Y]
    dth = cur[rk, OMEGA] * dt
    c, sn = math.cos(dth), math.sin(dth)
    rx, ry = ewx - kx, ewy - ky
    return kx + c * rx - sn * ry, ky + sn * rx + c * ry


@njit(cache=True, inline="always")
def _knife_branches(cfg, st, knife, k, branches, cutting, cut_shares, severed_log, s, gap,
                    t, travel, gap_ahead):
    """The cutting force on one knife at station ``s``: the sum over its branches.

    ``gap``: the edge's gap off the stem surface (its lift where positive). Passes the
    branches behind the edge, engages a branch the edge meets on the stem, logs a branch
    cut through and records each branch's share of the force, the law read at the
    penetration the edge has after the step's motion: at station ``s + travel`` with the
    gap ``gap_ahead`` (:func:`_kerf_force`).
    """
    by_side = cutting.by_side
    ftot = 0.0
    knife.penetration = 0.0
    lst = knife.side_list
    n_b = cutting.n_by_side[lst]
    # the branches behind the edge are passed for good (one it is in is cut through or
    # let pass below)
    i = knife.next_branch
    while i < n_b and (branches[by_side[lst, i]].severed or
                       (branches[by_side[lst, i]].knife < 0 and branches[by_side[lst, i]].start
                        + branches[by_side[lst, i]].a_par < s - 0.05)):
        if i == knife.next_branch:
            knife.next_branch = i + 1
        i += 1
    i = knife.next_branch
    while i < n_b and branches[by_side[lst, i]].start < s:
        b = by_side[lst, i]
        branch = branches[b]
        i += 1
        if branch.severed:
            continue
        owner = branch.knife
        if owner >= 0 and owner != k:
            continue
        lift = max(gap, 0.0)
        if branch.carry == branch.carry:  # a cut carried over a bucking stop
            _seat(st, branch, s, lift, t)
        # the edge cuts the branch where it is: lifted off the stem it meets the branch's
        # section that far up its axis, shifted along the stem by lift·cot θ_b
        p = lifted_penetration(s - branch.start, lift, branch.cot)
        if owner < 0:  # engage it if the edge is on the stem
            if off_stem(gap, branch.diameter) or p > 0.5 * branch.a_par:
                continue
            branch.knife = k
            branch.t_start = t
            st.n_engaged += 1
        elif off_stem(gap, branch.diameter):
            # pushed off the stem (its arm opened against the clamp): the branch
            # passes the knife uncut, the edge does not cut it at its base from there
            # (unless a back-off feeds the stem back below it: kernel._fed_back)
            branch.severed = 2
            branch.lift = gap
            branch.t_end = t
            st.n_engaged -= 1
            _log_end(st, severed_log, knife, branch, b, t)
            continue
        branch.p = p  # the cut in progress, as a run that ends here leaves it
        branch.lift = lift
        if p >= branch.a_par:  # cut through: log it, with the stub the edge's lift leaves
            branch.severed = 1
            st.n_engaged -= 1
            branch.t_end = t
            branch.lift = lift
            _log_end(st, severed_log, knife, branch, b, t)
            continue
        ahead = lifted_penetration(s + travel - branch.start, max(gap_ahead, 0.0),
                                   branch.cot)
        f = _kerf_force(cfg, knife, branch, cutting, b, p, ahead)
        if f > branch.peak:
            branch.peak = f
        if f > 0.0:
            q = st.n_part
            share = cut_shares[q]
            share.pair = st.n_cut
            share.branch = b
            share.meeting = branch.meeting
            share.force = f
            st.n_part = q + 1
        ftot += f
    return ftot


@njit(cache=True, inline="always")
def _seat(st, branch, s, lift, t):
    """A cut carried over a bucking stop, met by its knife on its first step at time ``t``.

    The run starts from rest with the knife ``branch.knife`` in the branch at the
    penetration the last log's run ended with (``branch.carry``): its section is placed
    where the edge, at station ``s`` and ``lift`` off the stem, is that far into it (the
    knife's arm starts at its rest pose, not at the lift the cut had opened it to), and
    the cut goes on from there as in one pass: cut through, passed or stalled on. Its
    deepest penetration and peak force are the last log's (set with ``carry``).
    """
    branch.start = s - lift * branch.cot - branch.carry
    branch.carry = math.nan
    branch.t_start = t
    st.n_engaged += 1


@njit(cache=True, inline="always")
def _log_end(st, severed_log, knife, branch, b, t):
    """Log the end of a branch's meeting with a knife: cut through or let pass."""
    e = st.n_events
    logged = severed_log[e]
    logged.knife_order = knife.order
    logged.branch = b
    logged.meeting = branch.meeting
    logged.kind = branch.severed
    logged.start = branch.t_start
    logged.end = t
    logged.peak = branch.peak
    logged.stub = branch.lift
    logged.p_max = branch.p_max
    st.n_events = e + 1


@njit(cache=True, inline="always")
def _kerf_force(cfg, knife, branch, cutting, b, p, q):
    """The cutting force on branch ``b`` at penetration ``p`` (its deepest kept).

    The law, F and its unloading in the kerf, is read at ``q``: the penetration after the
    step's motion of the edge (its last step's travel and change of lift, extrapolated).
    Chipmunk's step moves the bodies with their velocities first and then applies the
    forces to the velocities, so a force applied before the step acts at the state that
    motion reaches; read there the step is the central difference x'' = F(x)/m (second
    order in dt), as the stick springs' δ + v·dt read the rollers' traction. Read half a
    step's travel ahead (before) the law lagged the motion by half a step (its re-entry
    by a whole step), a first-order error that let a trunk braked by a cut go deeper at a
    coarser step (docs/simulator.md, Convergence on populations: oak 5's re-attack on
    branch 35 got through at 0.1 ms and above only).

    Re-entering the kerf (the edge backed off below its deepest point), the force unloads
    along a line, over ``cut_ramp`` or, on a compliant edge, over the edge's own elastic
    give under that force, f / k_edge (the branch stays loaded while the crushed wood under
    the edge springs back: f - k_edge·(p_max - p)).
    """
    pmax = branch.p_max
    if p > pmax:
        pmax = p
        branch.p_max = p
    tab = cutting.table_row[b, knife.component]
    if q < 0.0:
        q = 0.0
    knife.penetration = q  # where the law is read
    f = table_force(cutting.tables[tab], cutting.table_axis[tab], q)
    ramp = cfg.cut_ramp
    give = ramp
    if knife.k_edge > 0.0 and f > knife.k_edge * ramp:
        give = f / knife.k_edge
    return kerf_reentry(f, q, pmax, give)


@njit(cache=True, inline="always")
def _clear(rec, nch, j):
    """An empty contact record (no contact in step ``nch``) in row ``j``."""
    for q in range(N_RF):
        rec[nch, j, q] = 0.0


@njit(cache=True, inline="always")
def _apply_pair(fp, body, trunk, rec, nch, j, fx, fy, px, py, fn, ft, nx, ny, stored,
                stored_t, slip):
    """Apply a contact's force and its reaction, and write the step's contact record.

    The force (fx, fy) at (px, py) acts on ``body``, its reaction on the trunk; row ``j`` of
    step ``nch`` of ``rec`` (steps x items x ``N_RF``; indexed, not a row view, which
    would cost a reference count each step) gets the columns ``RF_*`` (force, point,
    normal and traction parts, the unit normal (nx, ny), the normal and tangential stored
    energies, sliding speed).
    """
    C.call_v_pdddd(fp[FP_APPLY_FORCE], body, fx, fy, px, py)
    C.call_v_pdddd(fp[FP_APPLY_FORCE], trunk, -fx, -fy, px, py)
    rec[nch, j, RF_FX] = fx
    rec[nch, j, RF_FY] = fy
    rec[nch, j, RF_X] = px
    rec[nch, j, RF_Y] = py
    rec[nch, j, RF_N] = fn
    rec[nch, j, RF_T] = ft
    rec[nch, j, RF_NX] = nx
    rec[nch, j, RF_NY] = ny
    rec[nch, j, RF_U] = stored
    rec[nch, j, RF_UT] = stored_t
    rec[nch, j, RF_SLIP] = slip


@njit(cache=True, inline="always")
def _surface_depth(lx, ly, side, radius, win, outline):
    """A circle of ``radius`` centred at (lx, ly) in the trunk's frame on the outline.

    The depth ``pen`` is measured across the axis at the centre's station (:mod:`headopt.
    sim.core.surface`); its gradient is -(g, side) in the trunk's frame, g the depth's
    slope along the axis from the outline's own slopes. Returns the depth, the local
    radius, g and the centre's distance from the surface across the axis, ``gap``.
    """
    o, rt, d_o, d_r = outline_slope_at(-lx, win.s0, win.h, outline.offset, outline.radius)
    gap = side * (ly - o) - rt
    return radius - gap, rt, depth_slope(d_r, d_o, side), gap


@njit(cache=True, inline="always")
def _surface_frame(tca, tsa, ttx, tty, lx, ly, side, g, gap):
    """The contact's normal, tangent and point for a depth of slope g (:func:`_surface_depth`).

    A force f·(g, side) on the body in the trunk's frame (f its part across the axis) is
    the gradient of the stored energy and lies on the surface's outward normal. Returns
    sec φ = √(1 + g²), the unit normal (nx, ny) from the trunk to the body and the tangent
    (tx, ty) along the surface towards the butt (the trunk's axis on a cylinder), in the
    world, and the point: on the normal through the centre, at the surface (the centre's
    distance gap·cos φ from the segment's line).
    """
    q = math.sqrt(1.0 + g * g)
    iq = 1.0 / q
    nlx, nly = g * iq, side * iq
    nx, ny = tca * nlx - tsa * nly, tsa * nlx + tca * nly
    d = gap * iq
    px, py = local_to_world(tca, tsa, ttx, tty, lx - nlx * d, ly - nly * d)
    # the tangent (side·nly, -side·nlx) in the trunk's frame, rotated alike
    return q, nx, ny, side * ny, -side * nx, px, py


@njit(cache=True, inline="always")
def _trunk_ahead(cfg, cur, gx, gy, dt):
    """The trunk's transform (cos, sin, position) after the step's motion.

    Chipmunk's step moves each body's centre of gravity by its velocity and turns it by
    its angular velocity before it applies the forces; (gx, gy): the trunk's centre of
    gravity now.
    """
    itr = cfg.trunk_record
    a1 = cur[itr, ANGLE] + cur[itr, OMEGA] * dt
    c1, s1 = math.cos(a1), math.sin(a1)
    gx1 = gx + cur[itr, VEL_X] * dt
    gy1 = gy + cur[itr, VEL_Y] * dt
    cx, cy = cfg.trunk_cog_x, cfg.trunk_cog_y
    return c1, s1, gx1 - (c1 * cx - s1 * cy), gy1 - (s1 * cx + c1 * cy)


@njit(cache=True, inline="always")
def _edge_ahead(cur, knife, c1, s1, tx1, ty1, dt):
    """A knife's edge in the trunk's frame after the step's motion (:func:`_trunk_ahead`)."""
    rk = knife.record
    ka1 = cur[rk, ANGLE] + cur[rk, OMEGA] * dt
    ex1, ey1 = local_to_world(math.cos(ka1), math.sin(ka1),
                              cur[rk, POS_X] + cur[rk, VEL_X] * dt,
                              cur[rk, POS_Y] + cur[rk, VEL_Y] * dt, knife.tip_x, knife.tip_y)
    return world_to_local(c1, s1, tx1, ty1, ex1, ey1)


@njit(cache=True, inline="always")
def _half_step_ahead(u, u_prev):
    """A rate at the end of the step, from its value over this step and the last.

    Chipmunk's step moves the bodies with the velocities they have (each the velocity
    over the step ahead, mid-step) and then applies the forces: a force that acts at the
    end of the step reads a rate there, half a step on, ``u + (u - u_prev) / 2``
    (``u`` itself on a contact's first step, NaN ``u_prev``).
    """
    if u_prev == u_prev:
        return u + 0.5 * (u - u_prev)
    return u


@njit(cache=True, inline="always")
def _roller_grip(fp, cfg, st, win, cur, rollers, grip, adhesion, outline, rforces, nch,
                 dt):
    """The rollers' compliant contacts (the grip law), applied before the step.

    The normal force on the surface's local normal, the traction on its tangent
    (:func:`_surface_frame`). ``rforces[nch]`` (rollers x ``N_RF``): this step's
    contact records.
    """
    itr = cfg.trunk_record
    tca, tsa, ttx, tty = _trunk_frame(cfg, st, cur)
    gx, gy = local_to_world(tca, tsa, ttx, tty, cfg.trunk_cog_x, cfg.trunk_cog_y)
    w_t = cur[itr, OMEGA]
    s_perp = cfg.s_perp
    c1, s1, tx1, ty1 = _trunk_ahead(cfg, cur, gx, gy, dt)
    for j in range(rollers.shape[0]):
        rl = rollers[j]
        rr = rl.record
        rcx, rcy = cur[rr, POS_X], cur[rr, POS_Y]
        lx, ly = world_to_local(tca, tsa, ttx, tty, rcx, rcy)
        side = rl.side
        _, _, g, gap = _surface_depth(lx, ly, side, rl.tip_radius, win, outline)
        # the depth where the step's motion takes the roller and the trunk
        lx1, ly1 = world_to_local(c1, s1, tx1, ty1, rcx + cur[rr, VEL_X] * dt,
                                  rcy + cur[rr, VEL_Y] * dt)
        pen, rt, _, _ = _surface_depth(lx1, ly1, side, rl.tip_radius, win, outline)
        if pen <= 0.0:
            rl.h_prev = -1.0
            rl.delta = 0.0
            rl.normal = 0.0
            rl.hdot_prev = math.nan
            rl.vs_prev = math.nan
            _clear(rforces, nch, j)
            continue
        if pen > cfg.max_depth and st.failure == 0:
            st.failure = FAIL_PENETRATION
        q, nx, ny, tx, ty, px, py = _surface_frame(tca, tsa, ttx, tty, lx, ly, side, g, gap)
        area, slope, vol = _grip_area(grip, 2.0 * rt, pen)
        # penetration rate by the step's difference (0 at first touch: a contact
        # that starts in the wood, as at the run's start, starts undamped)
        hdot = (pen - rl.h_prev) / dt if rl.h_prev >= 0.0 else 0.0
        rl.h_prev = pen
        c_n = 2.0 * rl.zeta_n * math.sqrt(s_perp * slope * rl.m_n)
        f_el = s_perp * area
        f_across = f_el + c_n * _half_step_ahead(hdot, rl.hdot_prev)  # across the axis
        rl.hdot_prev = hdot
        if f_across < 0.0:
            f_across = 0.0
        fn = f_across * q  # on the normal
        w_r = cur[rr, OMEGA]
        vrx = cur[rr, VEL_X] - w_r * (py - rcy)
        vry = cur[rr, VEL_Y] + w_r * (px - rcx)
        vtx = cur[itr, VEL_X] - w_t * (py - gy)
        vty = cur[itr, VEL_Y] + w_t * (px - gx)
        vs = (vrx - vtx) * tx + (vry - vty) * ty  # slip along the surface's tangent
        c = _adhesion(adhesion.diameters, adhesion.forces, adhesion.values,
                      2.0 * rt, max(fn, 1.0))
        rl.c_adh = c
        lim = c * fn
        k_t = rl.k_t
        delta = rl.delta + vs * dt
        ft = -(k_t * delta + rl.c_t * _half_step_ahead(vs, rl.vs_prev))
        rl.vs_prev = vs
        if ft > lim or ft < -lim:  # sliding: the traction at its limit
            ft = lim if ft > 0.0 else -lim
            delta = -ft / k_t
        sliding = vs - (delta - rl.delta) / dt
        rl.delta = delta
        rl.normal = fn
        fx = fn * nx + ft * tx
        fy = fn * ny + ft * ty
        _apply_pair(fp, rl.body, cfg.trunk, rforces, nch, j, fx, fy, px, py, fn, ft, nx, ny,
                    s_perp * vol, 0.5 * k_t * delta * delta, sliding)


@njit(cache=True, inline="always")
def _edge_contacts(fp, cfg, st, win, cur, knives, outline, kforces, nch, dt):
    """The knife edges' compliant contacts, with the grip law only.

    Crushing under the wedge, linear in the depth (:func:`headopt.sim.core.grip.
    edge_stiffness`), linearly implicit on the tip's effective mass m (backward Euler of
    m h'' = P - F, :func:`_implicit_spring`), stable at any step, P the rest of the load
    on the tip carried from the last step (P = m (h' - h'_prev) / dt + F_prev, 0 on the
    first step of a contact): an edge its cylinder holds on the stem then bears k h, not
    k h / (1 + (k dt + c) dt / m) (1.63 at 0.25 ms, 1.13 at 0.0625 ms). F is the part
    across the axis of the force on the surface's local normal, the friction
    on its tangent (:func:`_surface_frame`). ``kforces[nch]`` (knives x ``N_RF``): this
    step's contact records.
    """
    itr = cfg.trunk_record
    tca, tsa, ttx, tty = _trunk_frame(cfg, st, cur)
    gx, gy = local_to_world(tca, tsa, ttx, tty, cfg.trunk_cog_x, cfg.trunk_cog_y)
    w_t = cur[itr, OMEGA]
    for k in range(knives.shape[0]):
        knife = knives[k]
        ewx, ewy, s, locy = edge_at(knife)
        side = knife.side
        pen, rt, g, gap = _surface_depth(-s, locy, side, cfg.edge_radius, win, outline)
        if pen <= 0.0:
            knife.h_prev = -1.0
            knife.v_prev = math.nan
            _clear(kforces, nch, k)
            continue
        q, nx, ny, tx, ty, px, py = _surface_frame(tca, tsa, ttx, tty, -s, locy, side, g, gap)
        if pen > cfg.max_penetration and st.failure == 0:
            st.failure = FAIL_PENETRATION
        knife.h_prev = pen
        rk = knife.record
        wk = cur[rk, OMEGA]
        cgx, cgy = cur[rk, POS_X], cur[rk, POS_Y]
        vkx = cur[rk, VEL_X] - wk * (py - cgy)
        vky = cur[rk, VEL_Y] + wk * (px - cgx)
        vtx = cur[itr, VEL_X] - w_t * (py - gy)
        vty = cur[itr, VEL_Y] + w_t * (px - gx)
        vs = (vkx - vtx) * tx + (vky - vty) * ty
        # the rate of the depth now (the implicit update needs the current velocity,
        # not a lagged difference): -(g, side)·v in the trunk's frame, sec φ x the
        # approach speed on the normal
        hdot = -q * ((vkx - vtx) * nx + (vky - vty) * ny)
        kk, m_tip = knife.k_edge, knife.m_tip
        cc = 2.0 * cfg.edge_zeta * math.sqrt(kk * m_tip)
        # the rest of the load on the tip along h (its cylinder's clamp, the cut's moment,
        # the arm's joint), carried from the last step by the tip's momentum balance
        load = 0.0
        if knife.v_prev == knife.v_prev:
            load = m_tip * (hdot - knife.v_prev) / dt + knife.f_prev
        f_across = _implicit_spring(kk, cc, m_tip, pen, hdot, dt, load)
        knife.f_prev = f_across
        knife.v_prev = hdot
        fn = f_across * q
        fr = vs / cfg.edge_v_reg  # (``cut_ramp`` is the cutting law's)
        if fr > 1.0:
            fr = 1.0
        elif fr < -1.0:
            fr = -1.0
        ft = -cfg.knife_mu * fn * fr
        fx = fn * nx + ft * tx
        fy = fn * ny + ft * ty
        _apply_pair(fp, knife.body, cfg.trunk, kforces, nch, k, fx, fy, px, py, fn, ft, nx,
                    ny, 0.5 * kk * pen * pen, 0.0, 0.0)


@njit(cache=True, inline="always")
def _implicit_spring(k, c, m, x, xdot, dt, load):
    """A one-sided spring-dashpot's force, linearly implicit on the mass ``m`` it stops.

    Backward Euler of m x'' = P - F for F = k x + c x': F = (k x + (k dt + c) (x' +
    P dt / m)) / (1 + (k dt + c) dt / m), stable at any step; no tension (F >= 0). ``x``
    the penetration, ``xdot`` its current rate, ``load`` P the rest of the load on the
    mass along x (the knife edges pass it from the last step, the arms' stops 0: the mass
    taken as free). With P = 0 a contact held by a steady load P settles at F = k x /
    (1 + (k dt + c) dt / m), softer by that factor (1.63 for the knife edges at 0.25 ms);
    with it F = k x at rest.
    """
    kc = k * dt + c
    f = (k * x + kc * (xdot + load * dt / m)) / (1.0 + kc * dt / m)
    if f < 0.0:
        f = 0.0
    return f


@njit(cache=True, inline="always")
def _couple(fp, body, x, y, torque):
    """A pure torque on a body: two opposite forces 1 m apart (no net force)."""
    C.call_v_pdddd(fp[FP_APPLY_FORCE], body, 0.0, torque, x + 1.0, y)
    C.call_v_pdddd(fp[FP_APPLY_FORCE], body, 0.0, -torque, x, y)


@njit(cache=True, inline="always")
def _arm_stops(fp, cur, stops, torques, nch, dt):
    """The arms' compliant rotation stops (grip law), each on its arm and its parent.

    Beyond a stop (the arm's rotation relative to its parent outside ``lo``..``hi``) a
    one-sided spring and dashpot about the pivot (:func:`_implicit_spring` on the arm's
    inertia about its pivot) pushes it back; ``torques[nch]``: this step's torque on each arm.
    """
    for j in range(stops.shape[0]):
        sp = stops[j]
        r, pr = sp.record, sp.parent_record
        rel, w = cur[r, ANGLE], cur[r, OMEGA]
        if pr >= 0:
            rel -= cur[pr, ANGLE]
            w -= cur[pr, OMEGA]
        tq = 0.0
        if rel > sp.hi:
            tq = -_implicit_spring(sp.k, sp.c, sp.inertia, rel - sp.hi, w, dt, 0.0)
        elif rel < sp.lo:
            tq = _implicit_spring(sp.k, sp.c, sp.inertia, sp.lo - rel, -w, dt, 0.0)
        torques[nch, j] = tq
        if tq != 0.0:
            _couple(fp, sp.body, cur[r, POS_X], cur[r, POS_Y], tq)
            if pr >= 0:
                _couple(fp, sp.parent, cur[pr, POS_X], cur[pr, POS_Y], -tq)


@njit(cache=True, inline="always")
def _step_space(fp, cfg, st, cur, rollers, bodies, records, nch, dt):
    """Chipmunk's step, then the records of the step.

    Every contact is recorded (in C) for the books, then the motors' impulses; every
    body's new state is read by Chipmunk's getters (those pymunk's batched body iterator
    calls) into the chunk's body records and ``cur``.
    """
    space = cfg.space
    nr = rollers.shape[0]
    C.call_v_pd(fp[FP_STEP], space, dt)
    C.call_v_ppp(fp[FP_EACH_ARB], space, fp[FP_ARB_FN], cfg.arbiter_data)
    records.step_ends[nch] = C.load_i32(cfg.arbiter_ints)
    motor_impulse = records.motor_impulse
    if cfg.hydraulic:
        for j in range(nr):
            motor_impulse[nch, j] = abs(rollers[j].torque) * dt
    else:
        for j in range(nr):
            motor_impulse[nch, j] = C.call_d_p(fp[FP_GET_IMPULSE], rollers[j].motor)
    states = records.states
    recorded = bodies.recorded
    row = nch + 1
    for i in range(cfg.n_bodies):
        body = recorded[i]
        a = C.call_d_p(fp[FP_GET_ANGLE], body)
        x, y = C.call_vec_p(fp[FP_GET_POSITION], body)
        vx, vy = C.call_vec_p(fp[FP_GET_VELOCITY], body)
        w = C.call_d_p(fp[FP_GET_ANGULAR_VELOCITY], body)
        states[row, i, ANGLE] = a
        states[row, i, POS_X] = x
        states[row, i, POS_Y] = y
        states[row, i, VEL_X] = vx
        states[row, i, VEL_Y] = vy
        states[row, i, OMEGA] = w
        cur[i, ANGLE] = a
        cur[i, POS_X] = x
        cur[i, POS_Y] = y
        cur[i, VEL_X] = vx
        cur[i, VEL_Y] = vy
        cur[i, OMEGA] = w
    st.n_chunk = nch + 1
