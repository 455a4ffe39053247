"""The planar loop's compliant contacts, applied before Chipmunk's step.

With the grip law the loop applies the rollers' contacts (:func:`_roller_grip`), the
knife edges' crushing contacts (:func:`_edge_contacts`) and the arms' compliant stops
(:func:`_arm_stops`); each force pair is applied and recorded by one helper
(:func:`_apply_pair`). All are compiled into :func:`headopt.sim.planar.step_loop.advance`
(``inline="always"``).

Chipmunk's step (pymunk 7) moves each body with the velocity it has and then applies the
forces to the velocities: a force the loop applies before the step acts at the state that
motion reaches. The rollers' compliant contacts are read there: their depth where the
step's motion takes the roller and the trunk (:func:`_trunk_ahead`), their dampers at the
rates at the end of the step (:func:`_half_step_ahead`); the arms' stops at the
rotation the motion reaches (:func:`_stop_force`); the knife edges, linearly implicit on
the mass they stop (:func:`_implicit_spring`), reach that state through the velocity they
solve for. The cutting law's read point is the same
(:func:`_edge_ahead`, ``step_loop._cut_at_knives``).
"""

from __future__ import annotations

import math

from numba import njit

from headopt.sim.core.surface import depth_slope
from headopt.sim.planar import chipmunk as C
from headopt.sim.planar.kernel import (
    ANGLE,
    FAIL_PENETRATION,
    FP_APPLY_FORCE,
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
    _grip_area,
    local_to_world,
    outline_slope_at,
    world_to_local,
)

__all__ = ["edge_at"]


@njit(cache=True, inline="always")
def edge_at(knife):
    """A knife's edge at the bodies' last state (``step_loop.state_frame``), as ``_edge``."""
    return knife.edge_x, knife.edge_y, knife.edge_s, knife.edge_offset


@njit(cache=True, inline="always")
def _trunk_frame(cfg, st, cur):
    """The trunk's rotation (cos, sin) and position, from its last record."""
    itr = cfg.trunk_record
    return st.trunk_cos, st.trunk_sin, cur[itr, POS_X], cur[itr, POS_Y]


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
        load = _carried_load(m_tip, hdot, knife.v_prev, knife.f_prev, dt)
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
    mass along x (the knife edges pass it from the last step). With P = 0 (the mass taken
    as free) a contact held by a steady load P settles at F = k x / (1 + (k dt + c) dt /
    m), softer by that factor (1.63 for the knife edges at 0.25 ms); with it F = k x at
    rest.
    """
    kc = k * dt + c
    f = (k * x + kc * (xdot + load * dt / m)) / (1.0 + kc * dt / m)
    if f < 0.0:
        f = 0.0
    return f


@njit(cache=True, inline="always")
def _carried_load(m, xdot, v_prev, f_prev, dt):
    """The rest of the load on a contact's mass along x, carried from the last step.

    The mass's momentum balance over the last step: ``P = m (x' - x'_prev) / dt +
    F_prev`` (its rate now and then, the contact's force then); 0 on a contact's first
    step (NaN ``v_prev``), where the mass is taken as free.
    """
    if v_prev == v_prev:
        return m * (xdot - v_prev) / dt + f_prev
    return 0.0


@njit(cache=True, inline="always")
def _stop_force(k, c, m, x1, rate, dt, load):
    """A compliant stop's force at the rotation the step's motion reaches; no tension.

    Chipmunk moves the arm by its rate before it applies the forces, so the spring is
    read at ``x1`` (the rotation beyond the stop after that motion, x + x' dt) and the
    dashpot at the rate there, the mean of the rate over this step and over the next,
    which the force sets: x'' = x' + (P - F) dt / m on the arm's inertia ``m`` about its
    pivot, ``load`` P the rest of the load about the pivot carried from the last step
    (:func:`_carried_load`). Solved: ``F = (k x1 + c (x' + P dt / 2m)) / (1 + c dt / 2m)``,
    the central difference, so an arm its load holds on its stop bears k x at any step.
    Linearly stable while ω dt < 2 (ζ = 0.7); a free arm striking the stop bounces off
    slower than it came while ω dt < 1.4 (a knife arm's ω dt is 0.82 at 1 ms, a roller
    arm's 0.28).
    """
    h = 0.5 * dt / m
    f = (k * x1 + c * (rate + load * h)) / (1.0 + c * h)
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

    Beyond a stop (the arm's rotation relative to its parent outside ``lo``..``hi``, where
    the step's motion takes it) a one-sided spring and dashpot about the pivot pushes it
    back (:func:`_stop_force`, the rest of the load on the arm carried from the last
    step); ``torques[nch]``: this step's torque on each arm. Until this was found the
    stops were the knife edges' backward Euler on the arm taken as a free mass, read at
    the state before the step: an arm its load held on its stop settled deeper by 1 + (k
    dt + c) dt / m (1.33 at 0.25 ms and 1.07 at 0.0625 ms for a knife arm, 1.10 and 1.03
    for a roller arm), a bias of the clamp balance by the step, and an arm striking its
    stop went in a step late, its deepest rotation 55 % beyond the resolved impact's at a
    knife arm's ω dt = 0.2 (0.25 ms), 12 % now (docs/simulator.md, Convergence on
    populations; ``tests/unit/sim/test_arm_stops.py``).
    """
    for j in range(stops.shape[0]):
        sp = stops[j]
        r, pr = sp.record, sp.parent_record
        rel, w = cur[r, ANGLE], cur[r, OMEGA]
        if pr >= 0:
            rel -= cur[pr, ANGLE]
            w -= cur[pr, OMEGA]
        rel1 = rel + w * dt  # where the step's motion takes the arm
        tq = 0.0
        x1, rate = 0.0, 0.0
        if rel1 > sp.hi:
            x1, rate = rel1 - sp.hi, w
        elif rel1 < sp.lo:
            x1, rate = sp.lo - rel1, -w
        if x1 > 0.0:
            load = _carried_load(sp.inertia, rate, sp.v_prev, sp.f_prev, dt)
            f = _stop_force(sp.k, sp.c, sp.inertia, x1, rate, dt, load)
            sp.v_prev, sp.f_prev = rate, f
            tq = -f if rel1 > sp.hi else f
        else:
            sp.v_prev, sp.f_prev = math.nan, 0.0
        torques[nch, j] = tq
        if tq != 0.0:
            _couple(fp, sp.body, cur[r, POS_X], cur[r, POS_Y], tq)
            if pr >= 0:
                _couple(fp, sp.parent, cur[pr, POS_X], cur[pr, POS_Y], -tq)
