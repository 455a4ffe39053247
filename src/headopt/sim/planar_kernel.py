"""The planar model's step loop, compiled with numba, driving Chipmunk's C API.

:func:`headopt.sim.planar.run_planar` sets up the space, the recorder and the arrays
below, then calls :func:`advance`, which steps the space and runs everything that feeds
back into the run, step by step and at each output sample, without Python in between:

* per step: the slew-limited speed command and the motors' rates; the cutting law at
  each armed knife edge (branch engagement, penetration, F(p) from the branch's table,
  the force pair on the trunk and the knife, severing at ``p = Φ//``); Chipmunk's step;
  the records of bodies and contacts for the energy books (pymunk's batch functions,
  called from here) and the motors' impulses;
* per sample: the health checks (finite state, trunk rotation, penetration, kinetic
  energy), the rollers' c_adh from their clamp and the local diameter, the knives'
  stations and arming, the outline window, the online columns of the time series, the
  stall monitor and the operator policy's state.

It returns to Python when the records of a chunk are full (to be reduced to the books),
on a stall (to report it), on a failure, at the end of the feed and at the time limit.
The arithmetic is that of the former Python loop, with Chipmunk's own transforms for
``cpBodyLocalToWorld`` / ``cpBodyWorldToLocal`` / ``cpBodyGetRotation`` computed from the
recorded angle and position (bit-identical: checked in the tests), so a run gives the
same numbers to the last bit.

Array layouts are the constants below; the arrays are built by ``run_planar``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, njit

from headopt.sim import chipmunk_c as C
from headopt.sim.contact import table_force
from headopt.sim.control import FULL_COMMAND_FRACTION, slew, stall_clock, stalled

__all__ = ["advance", "window_update", "free_segments", "split_cut_work", "local_to_world",
           "geom_many", "outline_at", "contact_records",
           "world_to_local"]

# ---- function pointers (fp)
FP_STEP, FP_EACH_BODY, FP_EACH_ARB, FP_GET_IMPULSE, FP_SET_RATE, FP_APPLY_FORCE, \
    FP_SET_FRICTION, FP_KINETIC, FP_ADD_SHAPE, FP_REMOVE_SHAPE, FP_SEGMENT_NEW, \
    FP_SET_FILTER, FP_SET_NEIGHBORS, FP_BODY_FN, FP_ARB_FN, FP_SHAPE_SPACE, \
    FP_SHAPE_FREE = range(17)
N_FP = 17
FP_NAMES = ("cpSpaceStep", "cpSpaceEachBody", "cpSpaceEachCachedArbiter",
            "cpConstraintGetImpulse", "cpSimpleMotorSetRate", "cpBodyApplyForceAtWorldPoint",
            "cpShapeSetFriction", "cpBodyKineticEnergy", "cpSpaceAddShape",
            "cpSpaceRemoveShape", "cpSegmentShapeNew", "cpShapeSetFilter",
            "cpSegmentShapeSetNeighbors", "pmSpaceBodyGetIteratorFuncBatched",
            "pmSpaceArbiterIteratorFuncBatched", "cpShapeGetSpace", "cpShapeFree")

# ---- integer state and configuration (I)
(I_STEP, I_NCHUNK, I_MODE, I_ATTEMPTS, I_NENG, I_NSAMP, I_NSK, I_NCUT, I_NPART, I_NEV,
 I_WLO, I_WHI, I_RESUME, I_STALL_FINAL, I_FAIL, I_CHUNK, I_KS, I_NMAX, I_NWIN, I_FIRST,
 I_POLICY, I_MAXATT, I_SPACE, I_TRUNK, I_ITR, I_NBODY, I_BF, I_BDATA, I_AF, I_AI, I_ADATA,
 I_NPAIRS, I_FILT_GROUP, I_FILT_BITS, I_NCOL) = range(35)
N_I = 35

# ---- float state and configuration (F)
(F_VCMD, F_TARGET, F_STALLT, F_BACKFROM, F_SUP, F_WDAMP, F_INFO0, F_INFO1, F_DT, F_V, F_R,
 F_ACCEL, F_SLOW, F_STALL_TIME, F_TSAMPLE, F_MAXPEN, F_MAXANG, F_KINLIM, F_START, F_END,
 F_BACKD, F_BACKFRAC, F_S0, F_H, F_WINDOW, F_EDGE, F_RAMP) = range(27)
N_F = 27

# knives: kf (float) and ki (int) columns
KF_SIDE, KF_TIPX, KF_TIPY, KF_SPREV, KF_FORCE, KF_PEN = range(6)
KI_REC, KI_BODY, KI_ARMED, KI_NEXT, KI_COMP, KI_LIST, KI_ORDER, KI_COL = range(8)
# rollers: rf, ri
RF_SIDE, RF_CADH = range(2)
RI_REC, RI_SHAPE, RI_MOTOR, RI_ID, RI_COL = range(5)
# branches: bfl (float), bin_ (int)
B_START, B_APAR, B_DIAM, B_PMAX, B_PEAK, B_TSTART, B_TEND = range(7)
BI_SEVERED, BI_KNIFE = range(2)
# event log rows: code, subject (arm order), branch, start, end, peak
EV_BRANCH = 1

# return codes
DONE_TIME, DONE_CHUNK, DONE_FAIL, DONE_STALL, DONE_END = range(5)
FAIL_NONFINITE, FAIL_ANGLE, FAIL_PENETRATION, FAIL_KINETIC = 1, 2, 3, 4

_AI, _AF, _BF = 3, 9, 6  # record strides (see headopt.sim.planar)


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


@njit(cache=True)
def outline_at(s, s0, h, off, rad):
    """Offset and radius of the outline (grid from s0, step h) at trunk station s."""
    n = len(off)
    u = (s - s0) / h
    if u <= 0.0:
        return off[0], rad[0]
    i = int(u)
    if i >= n - 1:
        return off[n - 1], rad[n - 1]
    f = u - i
    return off[i] + f * (off[i + 1] - off[i]), rad[i] + f * (rad[i + 1] - rad[i])


@njit(cache=True, inline="always")
def _edge(cur, kf, ki, k, tca, tsa, ttx, tty):
    """Knife k's edge: world point, and trunk station s and offset in the trunk's frame."""
    rk = ki[k, KI_REC]
    ka = cur[rk, 0]
    ewx, ewy = local_to_world(math.cos(ka), math.sin(ka), cur[rk, 1], cur[rk, 2],
                              kf[k, KF_TIPX], kf[k, KF_TIPY])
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


@njit(cache=True)
def _locate(grid, x):
    n = len(grid)
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    lo = np.searchsorted(grid, x, side="right") - 1
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo])


@njit(cache=True)
def _adhesion(ad_d, ad_f, ad_c, d, f):
    """:meth:`headopt.sim.contact.AdhesionTable.__call__`, the same arithmetic."""
    i, u = _locate(ad_d, d)
    j, v = _locate(ad_f, f)
    return ((1 - u) * (1 - v) * ad_c[i, j] + u * (1 - v) * ad_c[i + 1, j]
            + (1 - u) * v * ad_c[i, j + 1] + u * v * ad_c[i + 1, j + 1])


@njit(cache=True)
def _make_pair(fp, I, seg, pts, i):
    body = I[I_TRUNK]
    npts = pts.shape[1]
    for side in range(2):
        p = pts[side]
        shape = C.call_p_pddddd(fp[FP_SEGMENT_NEW], body, p[i, 0], p[i, 1], p[i + 1, 0],
                                p[i + 1, 1], 0.0)
        C.call_v_pd(fp[FP_SET_FRICTION], shape, 1.0)
        C.call_v_pii(fp[FP_SET_FILTER], shape, I[I_FILT_GROUP], I[I_FILT_BITS])
        q0 = i - 1 if i > 0 else i
        q1 = i + 2 if i + 2 < npts else i + 1
        C.call_v_pdddd(fp[FP_SET_NEIGHBORS], shape, p[q0, 0], p[q0, 1], p[q1, 0], p[q1, 1])
        seg[i, side] = shape


@njit(cache=True)
def window_update(fp, I, F, seg, pts, s_min, s_max):
    """Keep in the space only the outline segment pairs over [s_min, s_max] (trunk s).

    Pairs are made on first use; removals, then additions, in index order (the order
    decides Chipmunk's shape ids and hence its contact order).
    """
    n = I[I_NPAIRS]
    s0, h = F[F_S0], F[F_H]
    lo = min(max(int((s_min - s0) / h), 0), n)
    hi = min(max(int((s_max - s0) / h) + 1, lo), n)
    old_lo, old_hi = I[I_WLO], I[I_WHI]
    if lo == old_lo and hi == old_hi:
        return False
    space = I[I_SPACE]
    for i in range(old_lo, min(lo, old_hi)):
        for side in range(2):
            C.call_v_pp(fp[FP_REMOVE_SHAPE], space, seg[i, side])
    for i in range(max(hi, old_lo), old_hi):
        for side in range(2):
            C.call_v_pp(fp[FP_REMOVE_SHAPE], space, seg[i, side])
    for i in range(lo, min(old_lo, hi)):
        if seg[i, 0] == 0:
            _make_pair(fp, I, seg, pts, i)
        for side in range(2):
            C.call_v_pp(fp[FP_ADD_SHAPE], space, seg[i, side])
    for i in range(max(old_hi, lo), hi):
        if seg[i, 0] == 0:
            _make_pair(fp, I, seg, pts, i)
        for side in range(2):
            C.call_v_pp(fp[FP_ADD_SHAPE], space, seg[i, side])
    I[I_WLO], I[I_WHI] = lo, hi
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
    k0 = np.empty(nrec, dtype=np.int64)
    start = 0
    for q in range(m):
        for r in range(start, ends[q]):
            k0[r] = q
        start = ends[q]
    ia0 = np.empty(nrec, dtype=np.int64)
    ib0 = np.empty(nrec, dtype=np.int64)
    for r in range(nrec):
        for b in range(n):
            if body_ids[b] == ints[r, 0]:
                ia0[r] = b
            if body_ids[b] == ints[r, 1]:
                ib0[r] = b
    pair = (k0 * n + np.minimum(ia0, ib0)) * n + np.maximum(ia0, ib0)
    flat = fl.ravel()
    # the records come step by step: a stable insertion sort within each step, by the
    # pair of bodies, then by the records' fields
    order = np.arange(nrec)
    start = 0
    for q in range(m):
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
def split_cut_work(energy, parts, work, total):
    """Add each cutting force pair's work to its branches in proportion to their forces.

    ``parts`` rows: (force pair row, branch, force); in the order they were recorded.
    """
    for q in range(parts.shape[0]):
        r = int(parts[q, 0])
        b = int(parts[q, 1])
        energy[b] = energy[b] + work[r] * parts[q, 2] / total[r]


@njit(cache=True)
def _records(I):
    """(ints, floats) C arrays of the contact records as numpy views."""
    ai, af = I[I_AI], I[I_AF]
    n_i = C.load_i32(ai)
    n_f = C.load_i32(af)
    ints = carray(C.voidptr(C.load_i64(ai + 8)), max(n_i, 1), dtype=np.int64)
    fl = carray(C.voidptr(C.load_i64(af + 8)), max(n_f, 1), dtype=np.float64)
    return ints, fl


@njit(cache=True)
def _sample(fp, I, F, cur, kf, ki, rf, ri, bfl, bin_, blist, blen, off, rad, ad_d, ad_f,
            ad_c, seg, pts, sub_i, sub_f, body_ptrs, ends, sks, smat, hist):
    """The work of an output sample; returns -1 to go on, or a return code."""
    dt = F[F_DT]
    step = I[I_STEP]
    t = step * dt
    itr = I[I_ITR]
    ang = cur[itr, 0]
    rvx, rvy = math.cos(ang), math.sin(ang)
    v_ax = cur[itr, 3] * rvx + cur[itr, 4] * rvy
    posx, posy = cur[itr, 1], cur[itr, 2]
    if not (math.isfinite(posx) and math.isfinite(posy) and math.isfinite(ang)
            and math.isfinite(v_ax)):
        I[I_FAIL] = FAIL_NONFINITE
        F[F_INFO0] = t
        return DONE_FAIL
    if abs(ang) > F[F_MAXANG]:
        I[I_FAIL] = FAIL_ANGLE
        F[F_INFO0] = t
        F[F_INFO1] = ang
        return DONE_FAIL
    # ---- the last step's contacts: the rollers' sums, the deepest of all
    nch = I[I_NCHUNK]
    n1 = ends[nch - 1] if nch > 0 else 0
    n0 = ends[nch - 2] if nch > 1 else 0
    nr = rf.shape[0]
    deepest = 0.0
    r_jn = np.zeros(nr)
    r_mx = np.zeros(nr)
    r_my = np.zeros(nr)
    r_n = np.zeros(nr, dtype=np.int64)
    if n1 > n0:
        ints, fl = _records(I)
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
                if ints[r] == ri[q, RI_ID]:
                    j = q
                    break
            if j < 0:
                for q in range(nr):
                    if ints[r + 1] == ri[q, RI_ID]:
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
    if -deepest > F[F_MAXPEN]:
        I[I_FAIL] = FAIL_PENETRATION
        F[F_INFO0] = t
        return DONE_FAIL
    # trunk transform (Chipmunk's, from the recorded angle and position)
    tca, tsa = rvx, rvy
    ttx, tty = posx, posy
    s0, h = F[F_S0], F[F_H]
    for j in range(nr):
        if r_n[j] > 0:
            normal = r_jn[j] / dt
            if normal > 1.0:
                lx, _ = world_to_local(tca, tsa, ttx, tty, r_mx[j], r_my[j])
                o, rr = outline_at(-lx, s0, h, off, rad)
                c = _adhesion(ad_d, ad_f, ad_c, 2.0 * rr, normal)
                rf[j, RF_CADH] = c
                C.call_v_pd(fp[FP_SET_FRICTION], ri[j, RI_SHAPE], c)
    # ---- knives: stations and arming
    V = F[F_V]
    t_sample = F[F_TSAMPLE]
    s_min, s_max = math.inf, -math.inf
    nk = kf.shape[0]
    for k in range(nk):
        _, _, s, _ = _edge(cur, kf, ki, k, tca, tsa, ttx, tty)
        if k == I[I_FIRST]:
            F[F_SUP] = s
        if s < s_min:
            s_min = s
        if s > s_max:
            s_max = s
        arm_it = kf[k, KF_FORCE] > 0.0
        if not arm_it:
            look = 2.0 * max(abs(v_ax), V) * t_sample + 0.01
            lst = ki[k, KI_LIST]
            n_b = blen[lst]
            i = ki[k, KI_NEXT]
            while i < n_b and bfl[blist[lst, i], B_START] < s + look:
                b = blist[lst, i]
                i += 1
                kb = bin_[b, BI_KNIFE]
                if bin_[b, BI_SEVERED] or (kb >= 0 and kb != k):
                    continue
                if bfl[b, B_START] + bfl[b, B_APAR] > s - 0.01:
                    arm_it = True
                    break
        if not arm_it:
            kf[k, KF_SPREV] = math.nan
            kf[k, KF_FORCE] = 0.0
            kf[k, KF_PEN] = 0.0
        ki[k, KI_ARMED] = 1 if arm_it else 0
    if s_min < math.inf:
        w = F[F_WINDOW]
        window_update(fp, I, F, seg, pts, s_min - 2 * w, s_max + w)
    for q in range(sub_i.shape[0]):
        wq = cur[sub_i[q], 5]
        F[F_WDAMP] += sub_f[q] * (wq ** 2) * t_sample
    ke = 0.0
    for q in range(body_ptrs.shape[0]):
        ke += C.call_d_p(fp[FP_KINETIC], body_ptrs[q])
    ke = 0.5 * ke
    if ke > F[F_KINLIM]:
        I[I_FAIL] = FAIL_KINETIC
        F[F_INFO0] = t
        F[F_INFO1] = ke
        return DONE_FAIL
    # ---- record the online columns
    row = I[I_NSAMP]
    s_upper = F[F_SUP]
    smat[row, 0] = t
    smat[row, 1] = s_upper - F[F_START]
    smat[row, 2] = v_ax
    smat[row, 3] = F[F_VCMD]
    smat[row, 4] = posx
    smat[row, 5] = posy
    smat[row, 6] = ang
    for k in range(nk):
        smat[row, ki[k, KI_COL]] = kf[k, KF_FORCE]
        smat[row, ki[k, KI_COL] + 1] = kf[k, KF_PEN]
    for j in range(nr):
        smat[row, ri[j, RI_COL]] = rf[j, RF_CADH]
    for q in range(sub_i.shape[0]):
        smat[row, I[I_NCOL] - sub_i.shape[0] + q] = cur[sub_i[q], 0]
    I[I_NSAMP] = row + 1
    sks[I[I_NSK]] = I[I_NCHUNK] - 1
    I[I_NSK] += 1
    # ---- stall and the operator policy
    nwin = I[I_NWIN]
    hist[row + nwin + 1] = s_upper
    F[F_STALLT] = stall_clock(F[F_STALLT], I[I_MODE] == 0, F[F_VCMD],
                              FULL_COMMAND_FRACTION * V, I[I_NENG] > 0, t_sample)
    if stalled(F[F_STALLT], F[F_STALL_TIME], s_upper - hist[row + 1],
               F[F_SLOW] * F[F_STALL_TIME]):
        F[F_INFO0] = t - F[F_STALLT]
        F[F_STALLT] = 0.0
        if I[I_POLICY] and I[I_ATTEMPTS] < I[I_MAXATT]:
            I[I_ATTEMPTS] += 1
            I[I_MODE] = 1
            F[F_TARGET] = -F[F_BACKFRAC] * V
            F[F_BACKFROM] = s_upper
            I[I_STALL_FINAL] = 0
            I[I_RESUME] = 1
        else:
            I[I_STALL_FINAL] = 1
        return DONE_STALL
    return _sample_tail(I, F)


@njit(cache=True)
def _sample_tail(I, F):
    if I[I_MODE] == 1 and I[I_POLICY] and F[F_BACKFROM] - F[F_SUP] >= F[F_BACKD]:
        I[I_MODE] = 0
        F[F_TARGET] = F[F_V]
    if F[F_SUP] >= F[F_END]:
        return DONE_END
    return -1


@njit(cache=True)
def advance(fp, I, F, cur, kf, ki, rf, ri, bfl, bin_, blist, blen, tabv, tab_apar, tabidx,
            off, rad, ad_d, ad_f, ad_c, seg, pts, sub_i, sub_f, body_ptrs, ends, mj, cutf,
            cutp, sks, smat, hist, evl):
    """Step the run until a chunk of records is full, a stall, a failure or the end.

    Returns one of ``DONE_*``; the state is in the arrays (see the module's layout).
    """
    dt = F[F_DT]
    R = F[F_R]
    accel = F[F_ACCEL]
    space = I[I_SPACE]
    trunk = I[I_TRUNK]
    itr = I[I_ITR]
    nbody = I[I_NBODY]
    ks = I[I_KS]
    chunk = I[I_CHUNK]
    nk = kf.shape[0]
    nr = rf.shape[0]
    s0, h = F[F_S0], F[F_H]
    edge, ramp = F[F_EDGE], F[F_RAMP]
    if I[I_RESUME] == 1:  # the rest of the sample that reported a stall
        I[I_RESUME] = 0
        code = _sample_tail(I, F)
        if code >= 0:
            return code
    while I[I_STEP] < I[I_NMAX]:
        # a full chunk of records (or cutting records near their capacity) is reduced
        if I[I_NCHUNK] >= chunk or I[I_NPART] + nk * blist.shape[1] > cutp.shape[0]:
            return DONE_CHUNK
        step = I[I_STEP]
        nch = I[I_NCHUNK]
        t = step * dt
        # ---- speed command (slew-limited); motor rates only change with it
        v_cmd, target = F[F_VCMD], F[F_TARGET]
        if v_cmd != target:
            v_cmd = slew(v_cmd, target, accel * dt)
            F[F_VCMD] = v_cmd
            rate = v_cmd / R
            for j in range(nr):
                C.call_v_pd(fp[FP_SET_RATE], ri[j, RI_MOTOR], -rf[j, RF_SIDE] * rate)
        # ---- knives near a branch: the cutting law
        any_armed = False
        for k in range(nk):
            if ki[k, KI_ARMED]:
                any_armed = True
                break
        if any_armed:
            ta = cur[itr, 0]
            tca, tsa = math.cos(ta), math.sin(ta)
            ttx, tty = cur[itr, 1], cur[itr, 2]
            for k in range(nk):
                if not ki[k, KI_ARMED]:
                    continue
                rk = ki[k, KI_REC]
                ewx, ewy, s, locy = _edge(cur, kf, ki, k, tca, tsa, ttx, tty)
                kf[k, KF_SPREV] = s
                ftot = 0.0
                kf[k, KF_PEN] = 0.0
                side = kf[k, KF_SIDE]
                lst = ki[k, KI_LIST]
                n_b = blen[lst]
                comp = ki[k, KI_COMP]
                p0 = I[I_NPART]
                i = ki[k, KI_NEXT]
                while i < n_b and (bin_[blist[lst, i], BI_SEVERED] or
                                   bfl[blist[lst, i], B_START] + bfl[blist[lst, i], B_APAR]
                                   < s - 0.05):
                    if i == ki[k, KI_NEXT]:
                        ki[k, KI_NEXT] = i + 1
                    i += 1
                i = ki[k, KI_NEXT]
                while i < n_b and bfl[blist[lst, i], B_START] < s:
                    b = blist[lst, i]
                    i += 1
                    if bin_[b, BI_SEVERED]:
                        continue
                    kb = bin_[b, BI_KNIFE]
                    if kb < 0:
                        o, rr = outline_at(s, s0, h, off, rad)
                        gap = side * (locy - o) - rr - edge
                        if gap > max(bfl[b, B_DIAM], 0.05) or \
                                s - bfl[b, B_START] > 0.5 * bfl[b, B_APAR]:
                            continue
                        bin_[b, BI_KNIFE] = k
                        bfl[b, B_TSTART] = t
                        I[I_NENG] += 1
                    elif kb != k:
                        continue
                    p = s - bfl[b, B_START]
                    if p >= bfl[b, B_APAR]:
                        bin_[b, BI_SEVERED] = 1
                        I[I_NENG] -= 1
                        bfl[b, B_TEND] = t
                        e = I[I_NEV]
                        evl[e, 0] = EV_BRANCH
                        evl[e, 1] = ki[k, KI_ORDER]
                        evl[e, 2] = b
                        evl[e, 3] = bfl[b, B_TSTART]
                        evl[e, 4] = t
                        evl[e, 5] = bfl[b, B_PEAK]
                        I[I_NEV] = e + 1
                        continue
                    pmax = bfl[b, B_PMAX]
                    if p > pmax:
                        pmax = p
                        bfl[b, B_PMAX] = p
                    kf[k, KF_PEN] = p
                    row = tabidx[b, comp]
                    f = table_force(tabv[row], tab_apar[row], p)
                    if p < pmax - ramp:
                        f = 0.0
                    elif p < pmax:
                        f *= (p - pmax + ramp) / ramp
                    if f > bfl[b, B_PEAK]:
                        bfl[b, B_PEAK] = f
                    if f > 0.0:
                        q = I[I_NPART]
                        cutp[q, 0] = I[I_NCUT]
                        cutp[q, 1] = b
                        cutp[q, 2] = f
                        I[I_NPART] = q + 1
                    ftot += f
                kf[k, KF_FORCE] = ftot
                if ftot > 0.0:
                    fx, fy = ftot * tca, ftot * tsa
                    C.call_v_pdddd(fp[FP_APPLY_FORCE], trunk, -fx, -fy, ewx, ewy)
                    C.call_v_pdddd(fp[FP_APPLY_FORCE], ki[k, KI_BODY], fx, fy, ewx, ewy)
                    c = I[I_NCUT]
                    cutf[c, 0] = nch
                    cutf[c, 1] = rk
                    cutf[c, 2] = fx
                    cutf[c, 3] = fy
                    cutf[c, 4] = ewx
                    cutf[c, 5] = ewy
                    cutf[c, 6] = ftot
                    I[I_NCUT] = c + 1
                else:
                    I[I_NPART] = p0  # (no part is recorded without a force)
        # ---- step, then record every body and contact (in C) for the books
        C.call_v_pd(fp[FP_STEP], space, dt)
        C.call_v_ppp(fp[FP_EACH_BODY], space, fp[FP_BODY_FN], I[I_BDATA])
        C.call_v_ppp(fp[FP_EACH_ARB], space, fp[FP_ARB_FN], I[I_ADATA])
        ends[nch] = C.load_i32(I[I_AI])
        for j in range(nr):
            mj[nch, j] = C.call_d_p(fp[FP_GET_IMPULSE], ri[j, RI_MOTOR])
        bf = I[I_BF]
        num = C.load_i32(bf)
        last = carray(C.voidptr(C.load_i64(bf + 8) + 8 * (num - nbody * _BF)),
                      (nbody, _BF), dtype=np.float64)
        cur[:, :] = last
        I[I_NCHUNK] = nch + 1
        step += 1
        I[I_STEP] = step
        if step % ks:
            continue
        code = _sample(fp, I, F, cur, kf, ki, rf, ri, bfl, bin_, blist, blen, off, rad,
                       ad_d, ad_f, ad_c, seg, pts, sub_i, sub_f, body_ptrs, ends, sks, smat,
                       hist)
        if code >= 0:
            return code
    return DONE_TIME
