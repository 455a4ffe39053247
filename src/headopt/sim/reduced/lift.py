"""The reduced model's knives lifted off the stem: the step loop's helpers.

A knife arm is held shut by its clamp cylinder only; the cutting force it holds on the
stem is tabulated against the height of its edge (:func:`headopt.sim.reduced.arms.
hold_tables`). Each step, :func:`_cut_forces` finds each knife's lift at which its cuts'
force is within that hold (:func:`_lift`, quasi-static: from the lift it had, up while the
force exceeds the hold, back towards the stem while it does not), with the planar model's
rules from :mod:`headopt.sim.core.cutting`: the lifted penetration, the kerf's re-entry,
the pass beyond the branch's diameter (and 5 cm). Compiled into
:func:`headopt.sim.reduced.kernel.step_loop`; its interpreted twin runs these from their
own source too.
"""

from __future__ import annotations

import math

from numba import njit

from headopt.sim.core.cutting import kerf_reentry, lifted_penetration, off_stem, table_force
from headopt.sim.nrt import without_refcounts

#: The lift's search: its step [m] and the bisection's halvings of a bracket.
_LIFT_STEP, _LIFT_HALVINGS = 1e-3, 30


@njit(cache=True, inline="always")
def _meet_again(cv, X, ptr):
    """At a back-off's end: the cuts let pass whose section starts ahead of the knife.

    A branch a lifted knife let pass stays on the stem; fed back below it, the knife
    meets it anew on the re-attack, as on the first attack (from 0 at its base). Returns
    the first cut not done with.
    """
    c_x0, pmax, severed = cv[0], cv[2], cv[3]
    c_t0, c_t1, c_peak, c_energy, passed = cv[5], cv[6], cv[7], cv[8], cv[12]
    for c in range(c_x0.shape[0]):
        if passed[c] and c_x0[c] > X:
            passed[c] = False
            severed[c] = False
            pmax[c] = 0.0
            c_t0[c] = math.nan
            c_t1[c] = math.nan
            c_peak[c] = 0.0
            c_energy[c] = 0.0
            ptr = min(ptr, c)
    return ptr


@njit(cache=True, inline="always")
def _table_at(row, u):
    """A table's value at the fractional index ``u`` (linear, constant beyond its ends)."""
    n = row.shape[0]
    if u <= 0.0:
        return row[0]
    i = int(u)
    if i >= n - 1:
        return row[n - 1]
    return row[i] + (u - i) * (row[i + 1] - row[i])


@njit(cache=True, inline="always")
def _knife_force(cv, cut_tables, live_c, n_live, kk, g, X, half, ramp, out):
    """The cutting force on knife ``kk`` lifted ``g`` off the stem: the sum over its cuts.

    Each of its live cuts (``live_c``) at its penetration with the lift
    (:func:`headopt.sim.core.cutting.lifted_penetration`) half a step ahead, re-entering
    its kerf below its deepest point by :func:`headopt.sim.core.cutting.kerf_reentry`;
    none on a branch the lift is off the stem for (:func:`headopt.sim.core.cutting.
    off_stem`). ``out`` (the live cuts' forces) is written when given, with each cut's
    deepest penetration and the cuts it lets pass; returns the force and the knife's
    penetration (the last cut's, where it is read).
    """
    c_x0, c_apar, pmax, c_kk = cv[0], cv[1], cv[2], cv[4]
    c_diam, c_cot, passed = cv[9], cv[10], cv[12]
    tot = 0.0
    pen = 0.0
    for j in range(n_live):
        c = live_c[j]
        if c_kk[c] != kk:
            continue
        f = 0.0
        off = off_stem(g, c_diam[c])
        if not off:
            q = min(lifted_penetration(X - c_x0[c], g, c_cot[c]) + half, c_apar[c])
            q = max(q, 0.0)
            f = kerf_reentry(table_force(cut_tables[c], c_apar[c], q), q, pmax[c], ramp)
            pen = q
            if out is not None:
                if q > pmax[c]:
                    pmax[c] = q
        if out is not None:
            out[j] = f
            if off:
                passed[c] = True
        tot += f
    return tot, pen


@njit(cache=True, inline="always")
def _excess(a, g):
    """The cutting force beyond the clamp's hold at lift ``g`` (``a``: :func:`_lift`'s)."""
    cv, cut_tables, live_c, n_live, kk, X, half, ramp, hold_row, r, inv_dy = a
    return _knife_force(cv, cut_tables, live_c, n_live, kk, g, X, half, ramp, None)[0] \
        - _table_at(hold_row, (r + g) * inv_dy)


@njit(**without_refcounts(cache=True))
def _lift(cv, cut_tables, live_c, n_live, kk, g, X, half, ramp, hold_row, r, inv_dy):
    """The lift of knife ``kk`` off the stem at which its clamp holds its cut [m].

    Quasi-static: the cutting force F(g) the knife's cuts give at lift ``g``
    (:func:`_knife_force`) is at most the force its clamp holds with its edge that high
    (``hold_row``, against the edge's height ``r + g`` off the axis, ``r`` the stem's
    radius under it). From the lift ``g`` it had, the knife rides up while F(g) exceeds
    the hold and closes back towards the stem while it does not, to where they balance
    (searched in steps of :data:`_LIFT_STEP`, then bisected), or to the stem. Compiled
    without numba's reference counting (it makes no array; each of the ~30 evaluations
    of a search counted every array it reads in and out).
    """
    a = (cv, cut_tables, live_c, n_live, kk, X, half, ramp, hold_row, r, inv_dy)
    if _excess(a, g) > 0.0:
        lo = g
        hi = g + _LIFT_STEP
        while _excess(a, hi) > 0.0:
            lo = hi
            hi = hi + _LIFT_STEP
    else:
        hi = g
        lo = max(g - _LIFT_STEP, 0.0)
        while hi > 0.0 and _excess(a, lo) <= 0.0:
            hi = lo
            lo = max(lo - _LIFT_STEP, 0.0)
        if hi <= 0.0:
            return 0.0
    for _ in range(_LIFT_HALVINGS):
        mid = 0.5 * (lo + hi)
        if _excess(a, mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


@njit(cache=True, inline="always")
def _cut_forces(cv, cut_tables, live_c, live_f, n_live, lift, per_knife, per_pen, per_ease,
                feed, X, half, inv_h, inv_dy, ramp):
    """The live cuts' forces over the step, each knife at its lift (:func:`_lift`).

    Writes each live cut's force (``live_f``), each knife's force, penetration, lift and
    how much its clamp on the stem eases: by the same moment balance as its hold
    (:func:`headopt.head.linkage.static_cut_holds`), N = N_static·(1 - F / F_hold), 0
    lifted off the stem. Returns the total cutting force and the clamps' easing [N].
    """
    c_kk = cv[4]
    knife_r, hold = feed.knife_radius, feed.hold
    f_cut = 0.0
    eased = 0.0
    for kk in range(per_knife.shape[0]):
        per_ease[kk] = 0.0
        per_knife[kk] = 0.0
        per_pen[kk] = 0.0
        mine = False
        for j in range(n_live):
            if c_kk[live_c[j]] == kk:
                mine = True
                break
        if not mine:
            lift[kk] = 0.0  # no branch in it: the clamp closes it on the stem
            continue
        r = _table_at(knife_r[kk], X * inv_h)
        g = _lift(cv, cut_tables, live_c, n_live, kk, lift[kk], X, half, ramp, hold[kk], r,
                  inv_dy)
        lift[kk] = g
        f, pen = _knife_force(cv, cut_tables, live_c, n_live, kk, g, X, half, ramp, live_f)
        per_knife[kk] = f
        per_pen[kk] = pen
        f_cut += f
        n_static = _table_at(feed.knife_clamp[kk], X * inv_h)
        f_hold = _table_at(hold[kk], (r + g) * inv_dy)
        per_ease[kk] = n_static if f >= f_hold else n_static * (f / f_hold)
        eased += per_ease[kk]
    return f_cut, eased
