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
3. with the grip law, the rollers' compliant contacts and the knife edges' crushing
   contacts, each force pair applied and recorded by one helper, and the arms' compliant
   stops (:mod:`headopt.sim.planar.contacts`);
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
from headopt.sim.planar import chipmunk as C
from headopt.sim.planar import kernel as K
from headopt.sim.planar.contacts import (
    _arm_stops,
    _edge_ahead,
    _edge_contacts,
    _roller_grip,
    _trunk_ahead,
    _trunk_frame,
    edge_at,
)
from headopt.sim.planar.detect import _policy_tail, detect
from headopt.sim.planar.kernel import (
    ANGLE,
    DONE_CHUNK,
    DONE_FAIL,
    DONE_TIME,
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
    OMEGA,
    POS_X,
    POS_Y,
    VEL_X,
    VEL_Y,
    _edge,
    _write_sample,
    local_to_world,
    outline_at,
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
        # the edge's travel and its gap after the step's motion: Chipmunk moves the
        # bodies with their velocities before it applies the forces to them, so the law
        # is read where the edge is then (``_kerf_force``)
        lx1, ly1 = _edge_ahead(cur, knife, c1, s1, tx1, ty1, cfg.dt)
        o1, rr1 = outline_at(-lx1, win.s0, win.h, outline.offset, outline.radius)
        gap_ahead = knife.side * (ly1 - o1) - rr1 - cfg.edge_radius
        p0 = st.n_part
        ftot = _knife_branches(cfg, st, knife, k, branches, cutting, records.cut_shares,
                               severed_log, s, gap, t, -lx1 - s, gap_ahead)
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
    """Where the cutting force pair is applied: the edge (ewx, ewy) as the arm turns in the step.

    Chipmunk takes a force's moment about the centre of gravity where the body is before
    its step; the force acts after the step's motion, with the edge turned by w·dt about
    the arm's centre of gravity (``rk``: the knife's body record): applied at that turned
    point, its moment about the pivot is the one at the edge after the motion.
    """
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
    step's motion of the edge (the edge and the trunk moved by their velocities,
    ``contacts._edge_ahead``). Chipmunk's step moves the bodies with their velocities
    first and then applies the forces to the velocities, so a force applied before the
    step acts at the state that motion reaches; read there the step is the central
    difference x'' = F(x)/m (second order in dt), as the rollers' contacts are read
    (:mod:`headopt.sim.planar.contacts`). Read half a step's travel ahead (before) the
    law lagged the motion by half a step (its re-entry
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
