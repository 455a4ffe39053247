"""The step loop of the reduced axial model, compiled with numba.

One source, two ways to run it: :func:`step_loop` is compiled to machine code on first
use (and cached on disk next to this file), and ``step_loop.py_func`` is the very same
Python function run by the interpreter, which the tests use as an independent execution
route. Nothing here is a force law: the cutting force comes in as the tables of
:class:`headopt.sim.contact.CuttingTable` (the law tabulated once per branch) and is
interpolated by :func:`headopt.sim.contact.table_force`; knife friction and roller
adhesion come in as quasi-static tables along the feed (:mod:`headopt.sim.reduced`).

The model is documented in :mod:`headopt.sim.reduced`. The loop fills preallocated
arrays (samples, an event log, the state of each cut) and returns its final state as a
tuple; :func:`headopt.sim.reduced.run_reduced` turns them into the result tables.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from headopt.sim.contact import table_force
from headopt.sim.control import slew, stall_clock, stalled

__all__ = ["step_loop", "EV_BRANCH", "EV_SLIP", "EV_STALL", "EV_BACKOFF",
           "END_TIME_LIMIT", "END_DELIMBED", "END_STALLED", "END_BLOWUP", "SAMPLE_ROWS"]

#: Event-log kinds.
EV_BRANCH, EV_SLIP, EV_STALL, EV_BACKOFF = 0, 1, 2, 3
#: End codes.
END_TIME_LIMIT, END_DELIMBED, END_STALLED, END_BLOWUP = 0, 1, 2, 3
#: Rows of the sample array: time, feed X, speed V, command, torque per roller,
#: roller speed, slip speed, traction per roller, slipping flag (0/1).
SAMPLE_ROWS = 9


@njit(cache=True)
def _acceleration(drive, v, forward_resist, friction, mass, dt):
    """Acceleration under a drive force against Coulomb-like resistances.

    Moving forward the cut and the knife friction resist; moving back only the
    friction (the knife leaves its kerf); a stopped trunk stays stopped unless the drive
    overcomes the resistance of the direction it pushes. A step that would reverse the
    motion stops the trunk instead (returned as the acceleration that brings it to 0).
    """
    eps = 1e-9
    if v > eps:
        a = (drive - forward_resist) / mass
        if v + a * dt < 0.0:
            a = -v / dt
        return a
    if v < -eps:
        a = (drive + friction) / mass
        if v + a * dt > 0.0:
            a = -v / dt
        return a
    if drive > forward_resist:
        return (drive - forward_resist) / mass
    if drive < -friction:
        return (drive + friction) / mass
    return -v / dt


@njit(cache=True)
def step_loop(dt, v_feed, radius, inertia, n_rollers, mass, torque_max, accel, n_steps_max,
              k_sample, x_end, slip_tol, stall_dist, n_window, stall_time, stall_fraction,
              policy_max, back_speed, back_distance, inv_h, fric, adh,
              c_x0, c_apar, c_kk, c_tab, n_k, ramp_cut,
              samples, force_k, pen_k,
              pmax, severed, c_t0, c_t1, c_peak, c_energy,
              ev_kind, ev_idx, ev_t0, ev_t1, ev_peak, ev_energy,
              st_ev, st_cut, st_p):
    """Step the reduced model from rest until delimbed, stalled, blown up or timed out.

    Parameters
    ----------
    dt : float
        Time step [s].
    v_feed : float
        Commanded feed speed [m/s].
    radius, inertia : float
        Effective roller radius [m] and roller inertia [kg m^2].
    n_rollers : int
        Number of driven rollers.
    mass : float
        Trunk mass [kg].
    torque_max : float
        Torque limit per roller [N m] (inf for the ideal drive).
    accel : float
        Slew rate of the speed command [m/s^2].
    n_steps_max, k_sample : int
        Step budget; steps per sample.
    x_end : float
        Feed at which delimbing ends [m].
    slip_tol : float
        Slip speed above which a sample is flagged slipping [m/s].
    stall_dist : float
        Progress within the stall window below which the trunk is stalled [m].
    n_window : int
        Samples in the stall window.
    stall_time, stall_fraction : float
        Stall window [s]; command fraction of the feed speed above which it runs [-].
    policy_max : int
        Operator attempts after a stall (-1: no policy, the first stall ends the run).
    back_speed, back_distance : float
        Feed-back speed (negative) [m/s] and distance [m] of the operator policy.
    inv_h : float
        1 / spacing of the quasi-static tables [1/m].
    fric, adh : ndarray
        Knife friction and per-roller adhesion limit along the feed [N].
    c_x0, c_apar : ndarray
        Feed at which each cut starts and its depth Φ// [m] (cuts sorted by start).
    c_kk : ndarray of int
        Knife index of each cut.
    c_tab : ndarray
        Cutting tables, one row per cut [N].
    n_k : int
        Number of knives.
    ramp_cut : float
        Depth behind the deepest point within which a backed-off knife cuts again [m].
    samples, force_k, pen_k : ndarray
        Outputs: sample rows (:data:`SAMPLE_ROWS`), force and penetration per knife.
    pmax, severed, c_t0, c_t1, c_peak, c_energy : ndarray
        Outputs, per cut: deepest penetration [m], severed flag, start and end [s], peak
        force [N], energy [J].
    ev_kind, ev_idx, ev_t0, ev_t1, ev_peak, ev_energy : ndarray
        Outputs: the event log in order of occurrence.
    st_ev, st_cut, st_p : ndarray
        Outputs: the cuts engaged at each stall (event number, cut, depth [m]).

    Returns
    -------
    tuple
        ``(n_samples, n_events, n_stall_rows, steps, end_code, attempts, X, V, omega,
        motor_J, cut_J, friction_J, slip_J, peak_torque, blowup_time)``.
    """
    n = n_rollers
    R = radius
    J = inertia
    m = mass
    m_eff = m + n * J / R**2
    tmax = torque_max
    nJ_R = n * J / R
    n_cuts = c_x0.shape[0]
    n_x = fric.shape[0]
    t_sample = k_sample * dt
    per_knife = np.zeros(n_k)
    per_pen = np.zeros(n_k)
    live_c = np.zeros(max(n_cuts, 1), dtype=np.int64)
    live_f = np.zeros(max(n_cuts, 1))
    X = 0.0
    V = 0.0
    w = 0.0
    v_cmd = 0.0
    target = v_feed
    back = False
    slipping = False
    slip_start = math.nan
    slip_peak = 0.0
    attempts = 0
    stall_timer = 0.0
    back_from = 0.0
    end_code = END_TIME_LIMIT
    w_motor = 0.0
    w_cut = 0.0
    w_fric = 0.0
    w_slip = 0.0
    peak_torque = 0.0
    T = 0.0
    sgn = 1.0
    a_tr = 0.0
    merged = False
    ptr = 0
    n_eng = 0
    ns = 0
    ne = 0
    nst = 0
    step = 0
    blowup_t = math.nan
    v_new = 0.0
    w_new = 0.0
    while step < n_steps_max:
        t = step * dt
        if v_cmd != target:
            v_cmd = slew(v_cmd, target, accel * dt)
        w_cmd = v_cmd / R
        # ---- cutting force at X (forward, beyond the deepest point)
        f_cut = 0.0
        n_live = 0
        for kk in range(n_k):
            per_knife[kk] = 0.0
            per_pen[kk] = 0.0
        c = ptr
        while c < n_cuts and c_x0[c] < X:
            if not severed[c]:
                p = X - c_x0[c]
                if p < c_apar[c]:
                    f = table_force(c_tab[c], c_apar[c], p) if p >= pmax[c] - ramp_cut else 0.0
                    live_c[n_live] = c
                    live_f[n_live] = f
                    n_live += 1
                    f_cut += f
                    kk = c_kk[c]
                    per_knife[kk] += f
                    per_pen[kk] = p
            c += 1
        # ---- quasi-static friction and adhesion limit at X (linear in the table)
        u = X * inv_h
        if u <= 0.0:
            f_fr = fric[0]
            f_adh = adh[0]
        else:
            i = int(u)
            if i >= n_x - 1:
                f_fr = fric[n_x - 1]
                f_adh = adh[n_x - 1]
            else:
                fu = u - i
                f_fr = fric[i] + fu * (fric[i + 1] - fric[i])
                f_adh = adh[i] + fu * (adh[i + 1] - adh[i])
        # the knives resist like Coulomb friction: the cut (forward only) and the knife
        # friction oppose motion and hold a stopped trunk up to their value
        fwd = f_cut + f_fr
        if not slipping:
            if v_cmd > 0.0:
                d_need = m_eff * (v_cmd - V) / dt + fwd
            elif v_cmd < 0.0:
                d_need = m_eff * (v_cmd - V) / dt - f_fr
            else:
                d_need = m_eff * (0.0 - V) / dt
            T = max(-tmax, min(tmax, d_need * R / n))
            if V == v_cmd and v_cmd > 0.0 and -tmax < T < tmax:
                a_tr = 0.0  # tracking the command within the limit: exactly
            else:
                a_tr = _acceleration(n * T / R, V, fwd, f_fr, m_eff, dt)
            traction = T / R - J * a_tr / R**2
            if abs(traction) > f_adh:
                slipping = True
                slip_start = t
                slip_peak = 0.0
            else:
                v_new = V + a_tr * dt
                w_new = v_new / R
        if slipping:
            rel = w * R - V
            if rel > 0:
                sgn = 1.0
            elif rel < 0:
                sgn = -1.0
            else:
                sgn = 1.0 if T >= 0 else -1.0
            t_need = J * (w_cmd - w) / dt + f_adh * R * sgn
            T = max(-tmax, min(tmax, t_need))
            w_new = w + dt * (T - f_adh * R * sgn) / J
            a_tr = _acceleration(n * f_adh * sgn, V, fwd, f_fr, m, dt)
            v_new = V + a_tr * dt
            if (w_new * R - v_new) * sgn <= 0.0:
                # surfaces meet: stick with the momentum of both
                v_common = (m * v_new + nJ_R * w_new) / m_eff
                v_new = v_common
                w_new = v_common / R
                merged = True
                slipping = False
                ev_kind[ne] = EV_SLIP
                ev_idx[ne] = -1
                ev_t0[ne] = slip_start
                ev_t1[ne] = t + dt
                ev_peak[ne] = slip_peak
                ev_energy[ne] = math.nan
                ne += 1
            else:
                d_slip = abs(w_new * R - v_new)
                if d_slip > slip_peak:
                    slip_peak = d_slip
        traction_now = f_adh * sgn if slipping else T / R - J * a_tr / R**2
        # ---- books with the mid-step speeds. Semi-implicit Euler makes them close
        # exactly in discrete time, except in a step where the resistances stop the
        # trunk (they then do only the work that stops it) or where slipping surfaces
        # lock together (the inelastic loss of the lock is a slip loss): those steps
        # attribute the difference explicitly.
        v_mid = 0.5 * (V + v_new)
        w_mid = 0.5 * (w + w_new)
        x_new = X + v_new * dt
        motor_step = n * T * w_mid * dt
        fric_step = f_fr * abs(v_mid) * dt
        cut_scale = 1.0
        v_fwd = v_mid if v_mid > 0.0 else 0.0
        dcut = f_cut * v_fwd * dt
        slip_step = (n * f_adh * abs(w_mid * R - v_mid) * dt) if (slipping or merged) else 0.0
        ke_step = 0.5 * m * (v_new * v_new - V * V) + 0.5 * n * J * (w_new * w_new - w * w)
        rest = motor_step - ke_step - slip_step - fric_step - dcut
        if abs(rest) > 1e-12 * (abs(motor_step) + abs(ke_step) + 1.0):
            if merged:
                slip_step += rest
            elif fric_step + dcut > 0.0:
                cut_scale = (fric_step + dcut + rest) / (fric_step + dcut)
                fric_step *= cut_scale
                dcut *= cut_scale
            else:
                slip_step += rest
        merged = False
        w_motor += motor_step
        w_fric += fric_step
        w_slip += slip_step
        w_cut += dcut
        for j in range(n_live):
            c = live_c[j]
            f = live_f[j]
            if f > c_peak[c]:
                c_peak[c] = f
            c_energy[c] += f * v_fwd * dt * cut_scale
        # ---- start, deepen and finish cuts as X passes them
        if ptr < n_cuts and c_x0[ptr] < x_new:
            t_now = t + dt
            c = ptr
            while c < n_cuts and c_x0[c] < x_new:
                if not severed[c]:
                    p = x_new - c_x0[c]
                    if c_t0[c] != c_t0[c]:
                        c_t0[c] = t_now
                        n_eng += 1
                    if p > pmax[c]:
                        pmax[c] = p
                    if p >= c_apar[c]:
                        severed[c] = True
                        n_eng -= 1
                        c_t1[c] = t_now
                        ev_kind[ne] = EV_BRANCH
                        ev_idx[ne] = c
                        ev_t0[ne] = c_t0[c]
                        ev_t1[ne] = t_now
                        ev_peak[ne] = c_peak[c]
                        ev_energy[ne] = c_energy[c]
                        ne += 1
                c += 1
            while ptr < n_cuts and severed[ptr]:
                ptr += 1
        aT = T if T >= 0.0 else -T
        if aT > peak_torque:
            peak_torque = aT
        X = x_new
        V = v_new
        w = w_new
        step += 1
        if (X + V + w) * 0.0 != 0.0:  # NaN or infinity in the state
            end_code = END_BLOWUP
            blowup_t = t
            break
        if step % k_sample:
            continue
        # ---- sample
        t_now = step * dt
        samples[0, ns] = t_now
        samples[1, ns] = X
        samples[2, ns] = V
        samples[3, ns] = v_cmd
        samples[4, ns] = T
        samples[5, ns] = w
        samples[6, ns] = w * R - V
        samples[7, ns] = traction_now
        samples[8, ns] = 1.0 if (slipping and abs(w * R - V) > slip_tol) else 0.0
        for kk in range(n_k):
            force_k[kk, ns] = per_knife[kk]
            pen_k[kk, ns] = per_pen[kk]
        ns += 1
        stall_timer = stall_clock(stall_timer, not back, v_cmd, stall_fraction * v_feed,
                                  n_eng > 0, t_sample)
        i_then = ns - 1 - n_window
        x_then = samples[1, i_then] if i_then >= 0 else 0.0
        if stalled(stall_timer, stall_time, X - x_then, stall_dist):
            first = -1
            peak = 0.0
            for c in range(n_cuts):
                if not severed[c] and c_t0[c] == c_t0[c]:
                    if first < 0:
                        first = c
                    peak = max(peak, c_peak[c])
                    st_ev[nst] = ne
                    st_cut[nst] = c
                    st_p[nst] = pmax[c]
                    nst += 1
            ev_kind[ne] = EV_STALL
            ev_idx[ne] = first
            ev_t0[ne] = t_now - stall_timer
            ev_t1[ne] = t_now
            ev_peak[ne] = peak
            ev_energy[ne] = math.nan
            ne += 1
            stall_timer = 0.0
            if attempts < policy_max:
                attempts += 1
                back = True
                target = back_speed
                back_from = X
                ev_kind[ne] = EV_BACKOFF
                ev_idx[ne] = attempts
                ev_t0[ne] = t_now
                ev_t1[ne] = math.nan
                ev_peak[ne] = math.nan
                ev_energy[ne] = math.nan
                ne += 1
            else:
                end_code = END_STALLED
                break
        if back and back_from - X >= back_distance:
            back = False
            target = v_feed
        if X >= x_end:
            end_code = END_DELIMBED
            break
    if slipping and end_code != END_BLOWUP:
        ev_kind[ne] = EV_SLIP
        ev_idx[ne] = -1
        ev_t0[ne] = slip_start
        ev_t1[ne] = step * dt
        ev_peak[ne] = slip_peak
        ev_energy[ne] = math.nan
        ne += 1
    return (ns, ne, nst, step, end_code, attempts, X, V, w, w_motor, w_cut, w_fric, w_slip,
            peak_torque, blowup_t)
