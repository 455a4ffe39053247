"""The reduced model's knives lifted off the stem: the step loop's helpers.

A knife arm is held shut by its clamp cylinder only; the cutting force it holds on the
stem is tabulated against the height of its edge (:func:`headopt.sim.reduced.arms.
hold_tables`). Each step, :func:`_cut_forces` finds each knife's lift at which its cuts'
force is within that hold (:func:`_lift`, quasi-static: from the lift it had, up while the
force exceeds the hold, back towards the stem while it does not), with the planar model's
rules from :mod:`headopt.sim.core.cutting`: the lifted penetration, the kerf's re-entry,
the pass beyond the branch's diameter (and 5 cm).

The lift is a function of the feed, not of time, and beyond a section's middle (the hold
and the cut's force both falling as the knife rises) where the knife ends can turn on its
path: the balance it rides on may reach the pass lift and fold back below it, or vanish,
within one step's feed travel. Where a step could jump over such a window (a lifted knife
the step's end would close, or a knife whose cuts exceed its hold at the pass lift at a
station of the step) its path is followed through stations :data:`_PATH_STEP` apart in
the feed (:func:`_follow`), the same stations whatever the step. Compiled into
:func:`headopt.sim.reduced.kernel.step_loop`; its interpreted twin runs these from their
own source too.
"""

from __future__ import annotations

import math

from numba import njit

from headopt.sim.core.cutting import (
    PASS_LIFT_MIN,
    kerf_reentry,
    lifted_penetration,
    off_stem,
    table_force,
)
from headopt.sim.nrt import without_refcounts

#: The lift's search: its step [m] and the bisection's halvings of a bracket.
_LIFT_STEP, _LIFT_HALVINGS = 1e-3, 30
#: The spacing in the feed of the stations the lift's path is followed through [m], and
#: the halvings of the search at each (a 1 mm bracket to 4 µm: where the next search
#: starts).
_PATH_STEP, _PATH_HALVINGS = 5e-4, 8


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
    off_stem`), one it has let pass already (at a station of the step's path,
    :func:`_follow`) or one whose section begins beyond ``X + half`` (a station before
    it). ``out`` (the live cuts' forces) is written when given, with each cut's deepest
    penetration and the cuts it lets pass (with the lift it lets them pass at, their
    ``stub``); returns the force and the knife's penetration (the last cut's, where it is
    read).
    """
    c_x0, c_apar, pmax, c_kk = cv[0], cv[1], cv[2], cv[4]
    c_diam, c_cot, c_stub, passed = cv[9], cv[10], cv[11], cv[12]
    tot = 0.0
    pen = 0.0
    for j in range(n_live):
        c = live_c[j]
        if c_kk[c] != kk:
            continue
        f = 0.0
        off = off_stem(g, c_diam[c])
        if passed[c] or not c_x0[c] < X + half:
            off = False  # (no force, and nothing to record)
        elif not off:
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
                c_stub[c] = g
        tot += f
    return tot, pen


@njit(cache=True, inline="always")
def _excess(a, g):
    """The cutting force beyond the clamp's hold at lift ``g`` (``a``: :func:`_lift`'s)."""
    cv, cut_tables, live_c, n_live, kk, X, half, ramp, hold_row, r, inv_dy = a
    return _knife_force(cv, cut_tables, live_c, n_live, kk, g, X, half, ramp, None)[0] \
        - _table_at(hold_row, (r + g) * inv_dy)


@njit(**without_refcounts(cache=True))
def _lift(cv, cut_tables, live_c, n_live, kk, g, e, X, half, ramp, hold_row, r, inv_dy,
          halvings):
    """The lift of knife ``kk`` off the stem at which its clamp holds its cut [m].

    Quasi-static: the cutting force F(g) the knife's cuts give at lift ``g``
    (:func:`_knife_force`) is at most the force its clamp holds with its edge that high
    (``hold_row``, against the edge's height ``r + g`` off the axis, ``r`` the stem's
    radius under it). From the lift ``g`` it had, the knife rides up while F(g) exceeds
    the hold and closes back towards the stem while it does not, to where they balance
    (searched in steps of :data:`_LIFT_STEP`, then bisected ``halvings`` times), or to the
    stem. ``e``: the excess F(g) - hold at ``g`` if the caller has it (NaN: read here).
    Compiled without numba's reference counting (it makes no array; each of the ~30
    evaluations of a search counted every array it reads in and out).
    """
    a = (cv, cut_tables, live_c, n_live, kk, X, half, ramp, hold_row, r, inv_dy)
    if e != e:  # not given
        e = _excess(a, g)
    if e > 0.0:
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
    for _ in range(halvings):
        mid = 0.5 * (lo + hi)
        if _excess(a, mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


@njit(cache=True, inline="always")
def _deepen(cv, live_c, n_live, kk, g, X, half):
    """Knife ``kk``'s cuts at a station of its path: their depths and passes.

    Each one's deepest penetration, and the cuts its lift ``g`` lets pass with that lift
    (:func:`_knife_force`'s records, without its force).
    """
    c_x0, c_apar, pmax, c_kk = cv[0], cv[1], cv[2], cv[4]
    c_diam, c_cot, c_stub, passed = cv[9], cv[10], cv[11], cv[12]
    for j in range(n_live):
        c = live_c[j]
        if c_kk[c] != kk or passed[c] or not c_x0[c] < X + half:
            continue
        if off_stem(g, c_diam[c]):
            passed[c] = True
            c_stub[c] = g
        else:
            q = max(min(lifted_penetration(X - c_x0[c], g, c_cot[c]) + half, c_apar[c]), 0.0)
            if q > pmax[c]:
                pmax[c] = q


@njit(cache=True, inline="always")
def _first_station(x_from, xe):
    """The index of the first station past ``x_from`` towards ``xe``, and that sense."""
    if xe > x_from:
        return math.floor(x_from / _PATH_STEP) + 1.0, 1.0
    return math.ceil(x_from / _PATH_STEP) - 1.0, -1.0


@njit(cache=True, inline="always")
def _pass_within(cv, cut_tables, live_c, n_live, kk, x_from, X, half, ramp, hold_row, r_row,
                 inv_h, inv_dy):
    """Whether knife ``kk``'s cuts could lift it to a pass at a station of the step.

    At the pass lift of its first cut to pass (the least of its cuts' diameters and 5 cm,
    :func:`headopt.sim.core.cutting.off_stem`), the force exceeding the hold at a station
    between ``x_from`` and ``X + half``: a balance the knife's path could follow to the
    pass there, which the step's end no longer shows (the balance folded back below the
    pass lift, or vanished). One force read a station.
    """
    c_kk, c_diam, passed = cv[4], cv[9], cv[12]
    thr = math.inf
    for j in range(n_live):
        c = live_c[j]
        if c_kk[c] == kk and not passed[c]:
            thr = min(thr, max(c_diam[c], PASS_LIFT_MIN))
    if thr == math.inf:
        return False
    xe = X + half
    k, sense = _first_station(x_from, xe)
    s = k * _PATH_STEP
    while (s < xe) if sense > 0.0 else (s > xe):
        xs = s - half
        r = _table_at(r_row, xs * inv_h)
        if _excess((cv, cut_tables, live_c, n_live, kk, xs, half, ramp, hold_row, r, inv_dy),
                   thr) > 0.0:
            return True
        k += sense
        s = k * _PATH_STEP
    return False


@njit(cache=True, inline="always")
def _follow(cv, cut_tables, live_c, n_live, kk, g, x_from, X, half, ramp, hold_row, r_row,
            inv_h, inv_dy):
    """Knife ``kk``'s lift followed from where it was read (``x_from``) to ``X + half``.

    The quasi-static lift is a function of the feed, not of time: where its balance is
    unstable (the hold and the cut's force both falling as the knife rises, beyond the
    section's middle) the balance it ends on, or the stem, or the pass beyond the branch's
    diameter, turns on the path through it. The path is followed through the stations
    k·:data:`_PATH_STEP` between the two reads (:func:`_lift` at each, from the lift at
    the last; each cut's deepest penetration and its pass recorded there), the same
    stations whatever the step; a step that crosses none reads the lift as before.
    Returns the lift at the last station (``g`` if none).
    """
    xe = X + half
    k, sense = _first_station(x_from, xe)
    s = k * _PATH_STEP
    while (s < xe) if sense > 0.0 else (s > xe):
        xs = s - half  # the station read as the step reads its end: half a step ahead
        r = _table_at(r_row, xs * inv_h)
        g = _lift(cv, cut_tables, live_c, n_live, kk, g, math.nan, xs, half, ramp, hold_row, r,
                  inv_dy, _PATH_HALVINGS)
        _deepen(cv, live_c, n_live, kk, g, xs, half)
        k += sense
        s = k * _PATH_STEP
    return g


@njit(cache=True, inline="always")
def _cut_forces(cv, cut_tables, live_c, live_f, n_live, lift, lift_at, per_knife, per_pen,
                per_ease, feed, X, half, inv_h, inv_dy, ramp):
    """The live cuts' forces over the step, each knife at its lift (:func:`_lift`).

    ``lift_at``: where in the feed each knife's lift was last read (``X + half``). A knife
    on the stem at both ends of the step is read at its end only (no lift within one step
    reaches the pass from the stem and comes back); a lifted knife the step's end would
    close (the balance it rode on may have moved past it, or folded, within the step), or
    one whose force at the pass lift exceeds its hold at a station of the step
    (:func:`_pass_within`), is followed from ``lift_at`` through the stations
    (:func:`_follow`) before the read at the step's end. A knife rising through the step
    to a balance below the pass lift is not: its search climbs from the lift it had to
    the first balance above it, the one its path rides on.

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
            lift_at[kk] = X + half
            continue
        g = lift[kk]
        r = _table_at(knife_r[kk], X * inv_h)
        e = _excess((cv, cut_tables, live_c, n_live, kk, X, half, ramp, hold[kk], r, inv_dy), g)
        if (g > 0.0 and not e > 0.0) or ((g > 0.0 or e > 0.0) and _pass_within(
                cv, cut_tables, live_c, n_live, kk, lift_at[kk], X, half, ramp, hold[kk],
                knife_r[kk], inv_h, inv_dy)):
            # a lifted knife the step's end would close, or a pass within the step: the
            # knife's path through the step decides where it ends
            g = _follow(cv, cut_tables, live_c, n_live, kk, g, lift_at[kk], X, half, ramp,
                        hold[kk], knife_r[kk], inv_h, inv_dy)
            e = math.nan
        g = _lift(cv, cut_tables, live_c, n_live, kk, g, e, X, half, ramp, hold[kk], r, inv_dy,
                  _LIFT_HALVINGS)
        lift[kk] = g
        lift_at[kk] = X + half
        f, pen = _knife_force(cv, cut_tables, live_c, n_live, kk, g, X, half, ramp, live_f)
        per_knife[kk] = f
        per_pen[kk] = pen
        f_cut += f
        n_static = _table_at(feed.knife_clamp[kk], X * inv_h)
        f_hold = _table_at(hold[kk], (r + g) * inv_dy)
        per_ease[kk] = n_static if f >= f_hold else n_static * (f / f_hold)
        eased += per_ease[kk]
    return f_cut, eased
