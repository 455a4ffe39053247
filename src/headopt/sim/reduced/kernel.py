"""The step loop of the reduced axial model, compiled with numba.

One source, two ways to run it: :func:`step_loop` is compiled to machine code on first
use (and cached on disk next to this file), and :func:`interpreted_step_loop` is the very
same Python source run by the interpreter, helpers included, which the tests use as an
independent execution route. Its scalars are named records (:mod:`headopt.sim.core.records`):
the configuration :data:`CONFIG`, the cuts :data:`CUT`, the event log :data:`EVENT`, the
stall rows :data:`STALL_ROW` and the final state :data:`FINAL`.

Nothing here is a force law: the cutting force comes in as the tables of
:class:`headopt.sim.core.cutting.CuttingTable` (the law tabulated once per branch), read by
:func:`headopt.sim.core.cutting.table_force`; knife friction and roller adhesion as
quasi-static tables along the feed. The model is documented in :mod:`headopt.sim.reduced.
run`, whose :func:`~headopt.sim.reduced.run.run_reduced` turns the preallocated arrays the
loop fills (samples, per-step slip mode, event log, cuts, :data:`FINAL`) into tables.
"""

from __future__ import annotations

import functools
import math
import types
from collections import namedtuple

import numpy as np
from numba import njit, prange

from headopt.sim.core import control, hydraulics
from headopt.sim.core.control import STARTUP_SPEED_FRACTION, braked, slew, stall_clock, stalled
from headopt.sim.core.cutting import lifted_penetration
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
from headopt.sim.core.records import record_type
from headopt.sim.nrt import without_refcounts
from headopt.sim.reduced import lift
from headopt.sim.reduced.lift import _cut_forces, _meet_again, _table_at

__all__ = ["step_loop", "EV_BRANCH", "EV_PASSED", "EV_STALL", "EV_BACKOFF", "END_TIME_LIMIT",
           "END_DELIMBED", "END_STALLED", "END_BLOWUP", "SAMPLE_ROWS", "CONFIG", "FINAL",
           "CUT", "EVENT", "STALL_ROW", "FeedTables", "Outputs", "SLIP_ON", "SLIP_MET",
           "interpreted_step_loop", "step_loops_parallel"]

#: Event-log kinds: a branch cut through, let pass by its knife lifted off the stem, a
#: stall, an operator's back-off.
EV_BRANCH, EV_PASSED, EV_STALL, EV_BACKOFF = 0, 1, 2, 3
#: Codes of the per-step slip record: slipping, slipping until the surfaces met.
SLIP_ON, SLIP_MET = 1, 2
#: End codes.
END_TIME_LIMIT, END_DELIMBED, END_STALLED, END_BLOWUP = 0, 1, 2, 3
#: Rows of the sample array: time, feed X, speed V, command, torque per roller,
#: roller speed, slip speed, traction per roller, slipping flag (0/1), the hydraulic
#: drive's pressure difference [Pa] and displacement flow [m^3/s] per roller motor (their
#: mean over the motors), its pump's pressure [Pa] and flow [m^3/s] (0 for the other
#: drives).
SAMPLE_ROWS = 13

#: The run's configuration (read only).
CONFIG = record_type(
    floats=("dt", "v_feed", "radius", "inertia", "mass", "torque_max", "accel", "x_end",
            "slip_tol", "stall_dist", "stall_time", "stall_fraction", "back_speed",
            "back_distance", "inv_h", "ramp_cut", "grip_stiffness", "grip_damping",
            "ramp_time", "ground_drag", "inv_dy", "knife_mu", "mark_tolerance"),
    ints=("n_rollers", "n_steps_max", "k_sample", "n_window", "policy_max", "n_knives",
          "tail_steps"),
    flags=("hydraulic", "brake"))
"""``dt`` time step [s]; ``v_feed`` commanded feed speed [m/s]; ``radius``, ``inertia``
effective roller radius [m] and roller inertia [kg m^2]; ``mass`` trunk mass [kg];
``torque_max`` torque limit per roller [N m] (inf for the ideal drive); ``accel`` slew
rate of the command [m/s^2]; ``x_end`` feed at which delimbing ends [m]; ``slip_tol``
slip speed above which a sample is flagged slipping [m/s]; ``stall_dist`` progress
within the stall window below which the trunk is stalled [m]; ``stall_time`` the stall
window [s]; ``stall_fraction`` command fraction of the feed speed above which the stall
clock runs; ``back_speed`` (negative) [m/s], ``back_distance`` [m] of the operator
policy; ``grip_stiffness`` [N/m], ``grip_damping`` [N s/m] of each roller's stick
spring (:mod:`headopt.sim.core.grip`'s tangential law); ``inv_h`` 1 / spacing of the
quasi-static tables [1/m]; ``inv_dy`` 1 / spacing of the knives' hold tables in the
height of their edge [1/m]; ``knife_mu`` the knives' friction coefficient (a cutting
knife's clamp on the stem eases by the cut's moment, :func:`_cut_forces`); ``ramp_cut``
the give of a kerf re-entered below its deepest point
(:func:`headopt.sim.core.cutting.kerf_reentry`) [m]; ``n_steps_max``,
``k_sample`` step budget and steps per sample; ``n_window`` steps in the stall window;
``ramp_time`` the speed ramp from rest, the start-up of the peaks [s]; ``tail_steps``
steps a branch contact's window extends past the cut
(:func:`headopt.sim.core.grip.response_time`);
``policy_max`` operator attempts after a stall (-1: no policy, the first stall ends the
run); ``n_knives``; ``hydraulic``: the rollers are driven by the hydraulic drive
(:mod:`headopt.sim.core.hydraulics`, the loop's ``hyd`` circuit) instead of a speed loop
within ``torque_max``; ``ground_drag`` the Coulomb drag of the stem's part on the ground
[N] (resists like the knife friction, in both senses); ``brake``: the feed stops at
``x_end`` (:func:`headopt.sim.core.control.braked`); ``mark_tolerance`` [m]: stopped less
than this before ``x_end`` the feed has reached it (:func:`headopt.sim.core.control.
at_mark`)."""

#: The final state of a run (written by the loop).
FINAL = record_type(
    floats=("X", "V", "omega", "motor_J", "cut_J", "friction_J", "slip_J", "peak_torque",
            "blowup_time", "delta", "peak_power", "peak_hydraulic_power", "startup_peak_torque",
            "startup_peak_power", "startup_peak_hydraulic_power", "ground_J"),
    ints=("n_samples", "n_events", "n_stall_rows", "steps", "end_code", "attempts",
          "n_slip"))
"""The peaks are per step: the roller torque [N m], the rollers' motor power and the
circuits' input power [W], in the branch contacts' windows (a knife in a branch and
``tail_steps`` after) after the start-up (``peak_*``) and over the start-up from rest
(``startup_peak_*``: the speed ramp, until the trunk has reached
:data:`~headopt.sim.core.control.STARTUP_SPEED_FRACTION` of the feed speed); ``n_slip``
the steps in which the rollers slip; ``ground_J`` the ground drag's work."""

#: One cut (a branch in its knife), sorted by start: its start feed ``x0`` and depth Φ//
#: ``a_par`` [m], the branch's diameter [m] and cot θ_b of its insertion angle, knife;
#: its deepest penetration [m], start and end [s], peak force [N], energy [J], the stub
#: it left (its knife's lift as it cut through or was let pass) [m], its knife's lift off
#: the stem [m] (input for a cut carried over a bucking stop, output for one in progress),
#: whether it is done with (``severed``: cut through or let pass, ``passed``) (outputs).
CUT = record_type(floats=("x0", "a_par", "diameter", "cot", "p_max", "t0", "t1", "peak",
                          "energy", "stub", "lift"),
                  ints=("knife",), flags=("severed", "passed"))
#: A row of the event log: kind (``EV_*``), cut index or attempt, the step it happened
#: in, times [s], peak force [N], energy [J]; a branch's deepest penetration and its
#: knife's lift off the stem [m] as it was cut through or let pass.
EVENT = record_type(floats=("t0", "t1", "peak", "energy", "depth", "lift"),
                    ints=("kind", "index", "step"))
#: A cut engaged at a stall: the stall's event row, the cut, its depth [m].
STALL_ROW = record_type(floats=("depth",), ints=("event", "cut"))

#: Knife friction and per-roller adhesion limit along the feed, pulling and pushing back
#: (the roller arms self-energised) [N]; each knife's stem radius (knives x stations) [m],
#: the cutting force it holds against its edge's height off the axis (knives x heights,
#: spacing ``1/inv_dy``; :func:`headopt.head.linkage.static_cut_holds`) and its clamp on
#: the stem (knives x stations) [N].
FeedTables = namedtuple("FeedTables", ["friction", "adhesion", "adhesion_back",
                                       "knife_radius", "hold", "knife_clamp"])
#: Sample rows (:data:`SAMPLE_ROWS`), force and penetration per knife (knives x samples;
#: where the sample's step read the cutting law, mid-step); per step, the slip mode (0,
#: :data:`SLIP_ON`, :data:`SLIP_MET`) and the slip speed (in the mode's steps only).
Outputs = namedtuple("Outputs", ["samples", "knife_force", "knife_depth", "slip_mode",
                                 "slip_speed"])


@njit(cache=True)
def _acceleration(drive, v, forward_resist, friction, mass, dt):
    """Acceleration under a drive force against Coulomb-like resistances.

    Moving forward the cut and the knife friction resist; moving back only the
    friction (the knife leaves its kerf); a stopped trunk stays stopped unless the drive
    overcomes the resistance of the direction it pushes. A step that would reverse the
    motion stops the trunk instead (returned as the acceleration that brings it to 0).
    Returns the acceleration and whether it follows the drive (False: the resistances
    stop or hold the trunk).
    """
    eps = 1e-9
    if v > eps:
        a = (drive - forward_resist) / mass
        if v + a * dt < 0.0:
            return -v / dt, False
        return a, True
    if v < -eps:
        a = (drive + friction) / mass
        if v + a * dt > 0.0:
            return -v / dt, False
        return a, True
    if drive > forward_resist:
        return (drive - forward_resist) / mass, True
    if drive < -friction:
        return (drive + friction) / mass, True
    return -v / dt, False


@njit(cache=True, inline="always")
def _log(log, ne, kind, index, step, t0, t1, peak, energy, depth=math.nan, lift=math.nan):
    row = log[ne]
    row.kind = kind
    row.index = index
    row.step = step
    row.t0 = t0
    row.t1 = t1
    row.peak = peak
    row.energy = energy
    row.depth = depth
    row.lift = lift
    return ne + 1


@njit(cache=True, inline="always")
def _stall_rows(cuts, stall_rows, nst, ne):
    """The cuts engaged at a stall (rows of event ``ne``); the first one and the peak."""
    first = -1
    peak = 0.0
    for c in range(cuts.x0.shape[0]):
        if not cuts.severed[c] and cuts.t0[c] == cuts.t0[c]:
            if first < 0:
                first = c
            peak = max(peak, cuts.peak[c])
            row = stall_rows[nst]
            row.event = ne
            row.cut = c
            row.depth = cuts.p_max[c]
            nst += 1
    return first, peak, nst


@njit(cache=True)
def step_loop(config, hyd, feed, cuts, cut_tables, out, log, stall_rows, final):
    """Step the reduced model from rest until delimbed, stalled, blown up or timed out.

    Its arrays are made here, the loop is :func:`_steps`: compiled without numba's reference
    counting (counting each array it reads in and out, every step, was most of its cost).

    Parameters
    ----------
    config : ndarray
        One :data:`CONFIG` record.
    hyd : Circuit
        The rollers' oil supply, a :data:`headopt.sim.core.hydraulics.Circuit` (read when
        ``config.hydraulic``; its motors at the one roller speed, advanced in place).
    feed : FeedTables
        Knife friction and per-roller adhesion limit along the feed [N].
    cuts : ndarray
        :data:`CUT` records, sorted by start (their outputs filled in).
    cut_tables : ndarray
        Cutting tables, one row per cut [N].
    out : Outputs
        Sample rows, force and penetration per knife, per-step slip mode and speed.
    log, stall_rows : ndarray
        :data:`EVENT` and :data:`STALL_ROW` records: the event log in order of
        occurrence, the cuts engaged at each stall.
    final : ndarray
        One :data:`FINAL` record: the final state and the books.
    """
    n_k, n_c = int(config[0].n_knives), max(cuts.shape[0], 1)
    # peaks, stall window, _window_start's; per knife force, depth, easing, lift, its read
    scratch = (np.zeros(6), np.zeros(int(config[0].n_window)), np.zeros(6), np.zeros(n_k),
               np.zeros(n_k), np.zeros(n_k), np.zeros(n_k), np.zeros(n_k),
               np.zeros(n_c, dtype=np.int64), np.zeros(n_c))
    _steps(config, hyd, feed, cuts, cut_tables, out, log, stall_rows, final, scratch)


@njit(**without_refcounts(cache=True))
def _steps(config, hyd, feed, cuts, cut_tables, out, log, stall_rows, final, scratch):
    """:func:`step_loop`'s loop, on its zeroed arrays ``scratch``.

    Over local state: scalar work (grip, drive, books, oil step) and rare work (cuts
    finished, a stall) are helpers compiled into it (``inline="always"``).
    """
    (dt, v_feed, R, J, m, tmax, accel, n, n_k, n_steps_max, k_sample, x_end, stall_dist,
     n_window, stall_time, stall_fraction, k_t, c_t, ramp_cut, inv_h, slip_tol,
     hydraulic, f_ground, brake) = _settings(config[0])
    t_h = 0.0
    fric, adh, adh_back = feed.friction, feed.adhesion, feed.adhesion_back
    inv_dy = float(config[0].inv_dy)
    mark_tol = float(config[0].mark_tolerance)
    slip_mode, slip_speed = out.slip_mode, out.slip_speed
    c_x0, severed = cuts.x0, cuts.severed
    cv = (c_x0, cuts.a_par, cuts.p_max, severed, cuts.knife, cuts.t0, cuts.t1, cuts.peak,
          cuts.energy, cuts.diameter, cuts.cot, cuts.stub, cuts.passed)
    c_peak, c_energy = cv[7], cv[8]
    n_cuts, ramp_time, tail_steps = c_x0.shape[0], config[0].ramp_time, config[0].tail_steps
    pk, ring, hist, per_knife, per_pen, per_ease, lift, lift_at, live_c, live_f = scratch
    met = -1.0  # where a knife met
    for c in range(n_cuts):  # a cut carried over a bucking stop: its knife's lift
        lift[cuts.knife[c]] = max(lift[cuts.knife[c]], cuts.lift[c])
    X = V = w = v_cmd = delta = stall_timer = back_from = w_motor = w_cut = 0.0
    w_fric = w_slip = w_ground = T = back_timer = 0.0
    target, back, slipping, attempts, startup = v_feed, False, False, 0, True
    end_code = END_TIME_LIMIT
    ptr = n_eng = ns = ne = nst = step = n_slip = contact_end = 0
    sgn, blowup_t = 1.0, math.nan
    while step < n_steps_max:
        t = step * dt
        v_cmd, v_goal = _command(v_cmd, target, brake and not back, v_feed, accel, x_end - X,
                                 dt)
        w_cmd = v_cmd / R
        p_in = 0.0  # the circuit's input power over the step [W]
        if hydraulic:
            e_in = hyd.books[B_INPUT]
            t_h = _oil_step(hyd, w_cmd, w, dt)
            p_in = (hyd.books[B_INPUT] - e_in) / dt
        # ---- cutting force, the law read mid-step at X + V dt / 2 (beyond the deepest),
        # each knife lifted off the stem as far as its clamp's hold needs
        half = 0.5 * V * dt if V > 0.0 else 0.0
        n_live = 0
        c = ptr
        while c < n_cuts and c_x0[c] < X + half:
            if not severed[c]:
                live_c[n_live] = c
                n_live += 1
            c += 1
        f_cut, eased = _cut_forces(cv, cut_tables, live_c, live_f, n_live, lift, lift_at,
                                   per_knife, per_pen, per_ease, feed, X, half, inv_h, inv_dy,
                                   ramp_cut)
        f_fr, f_adh = _feed_limits(X, inv_h, fric, adh, f_ground)  # knives and ground
        f_fr -= float(config[0].knife_mu) * eased  # the cutting knives' clamps eased
        f_adh_back = _table_at(adh_back, X * inv_h)
        # the knives resist like Coulomb friction: the cut (forward only) and the knife
        # friction oppose motion and hold a stopped trunk up to their value
        fwd = f_cut + f_fr
        slip_mode[step] = 0
        slip_speed[step] = 0.0
        delta_before, was_slipping = delta, slipping
        # ---- the grip, the drive and the trunk, driven by the rollers' traction against
        # the knives, over the step (the grip read at the step's mid-point)
        f_t, delta, slipping, sgn, T, w_new, v_new, u_mid = _grip_step(
            delta, sgn, k_t, c_t, f_adh, f_adh_back, dt, hydraulic, t_h, J, w_cmd, w, R, tmax,
            n, V, fwd, f_fr, m)
        if slipping:
            slip_mode[step] = SLIP_ON
            slip_speed[step] = abs(w_new * R - v_new)
        elif was_slipping:
            slip_mode[step] = SLIP_MET  # the episode's end: a detector's interval
        traction_now = f_t
        x_new = X + 0.5 * (V + v_new) * dt
        motor_step, fric_step, slip_step, dcut, cut_scale, v_fwd, ground_step = _step_books(
            n, m, J, T, V, v_new, w, w_new, f_t, f_fr, f_cut, k_t, delta, delta_before,
            u_mid, dt, f_ground)
        w_motor += motor_step
        w_fric, w_ground = w_fric + fric_step, w_ground + ground_step
        w_slip += slip_step
        w_cut += dcut
        # the start-up from rest; a branch contact's window: its cut and the response
        startup = startup and not (t >= ramp_time and v_new >= STARTUP_SPEED_FRACTION * v_feed)
        opened = n_live > 0 and step >= contact_end and not startup
        contact_end = step + 1 + tail_steps if n_live > 0 else contact_end
        _track_peaks(pk, step < contact_end and not startup, startup, abs(T), motor_step / dt,
                     p_in)
        _book_cuts(live_c, live_f, n_live, c_peak, c_energy, v_fwd, dt, cut_scale)
        ptr, n_eng, ne, met_now = _pass_cuts(cv, lift, log, ptr, n_eng, ne, X, x_new, t + dt,
                                             step) \
            if ptr < n_cuts and c_x0[ptr] < x_new else (ptr, n_eng, ne, -1.0)
        met = _window_start(pk, hist, opened, met, met_now, abs(T), motor_step / dt, p_in)
        X, V, w = min(x_new, x_end), v_new, w_new  # the end (a log's mark) met in the step
        step += 1
        if (X + V + w) * 0.0 != 0.0:  # NaN or infinity in the state
            end_code = END_BLOWUP
            blowup_t = t
            break
        slip_now = slipping and abs(w * R - V) > slip_tol
        n_slip += 1 if slip_now else 0
        t_now = step * dt
        if step % k_sample == 0:
            ns = _write_sample(out, ns, t_now, X, V, v_cmd, T, w, R, traction_now,
                               1.0 if slip_now else 0.0, hyd, per_knife, per_pen)
        # at full command: the feed speed, or the braking curve's towards a log mark
        stall_timer = stall_clock(stall_timer, not back, v_cmd, stall_fraction * v_goal,
                                  n_eng > 0, 1.0)  # counting steps
        prog = _progress(ring, step, X)
        if stalled(stall_timer, n_window, prog, stall_dist):
            if control.at_mark(brake, x_end - X, mark_tol):  # within the log's length window
                end_code = END_DELIMBED
                break
            stall_timer, ne, nst, attempts, back, target, back_from, stop = _on_stall(
                config[0], cuts, stall_rows, log, nst, ne, step, t_now,
                control.clock_time(stall_timer) * dt, attempts, X, back, target, back_from)
            if stop:
                end_code = END_STALLED
                break
        back_timer = control.back_clock(back_timer, back, v_cmd, target, 1.0)
        if back and (back_from - X >= float(config[0].back_distance)
                     or control.stuck_back(back_timer, n_window, prog, stall_dist)):
            back = False
            target = v_feed
            ptr = _meet_again(cv, X, ptr)
        if X >= x_end:
            end_code = END_DELIMBED
            break
    for c in range(n_cuts):  # the cuts in progress: their knives' lift
        if not severed[c] and cuts.t0[c] == cuts.t0[c]:
            cuts.lift[c] = lift[cuts.knife[c]]
    _write_final(final[0], (ns, ne, nst, step, end_code, attempts, n_slip),
                 (X, V, w, delta, blowup_t, w_ground), pk, (w_motor, w_cut, w_fric, w_slip))


@njit(cache=True, parallel=True)
def step_loops_parallel(runs):
    """:func:`step_loop` on each run of a batch, shared among numba's threads (``prange``).

    ``runs``: a ``numba.typed.List`` of each run's arguments as one tuple (in
    :func:`step_loop`'s order).

    The runs share no state, so each one's numbers are those of :func:`step_loop`
    whatever the number of threads.
    """
    for i in prange(len(runs)):
        a = runs[np.int64(i)]  # prange's index is unsigned; the list's is signed
        step_loop(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8])


@njit(cache=True, inline="always")
def _command(v_cmd, target, brake, v_feed, accel, remaining, dt):
    """The speed command after one step and its target.

    The command slews towards the target at ``accel`` [m/s²]. ``brake``: forward towards
    a mark ``remaining`` ahead [m], the target is the braking curve's
    (:func:`headopt.sim.core.control.braked`), else ``target``. The stall
    clock runs while the command is at its target (a stem stuck on a branch while
    braking to a mark stalls too).
    """
    if brake:
        target = braked(v_feed, accel, remaining)
    if v_cmd != target:
        v_cmd = slew(v_cmd, target, accel * dt)
    return v_cmd, target


@njit(cache=True, inline="always")
def _settings(cfg):
    """The loop's settings from its :data:`CONFIG` record, as local scalars."""
    return (float(cfg.dt), float(cfg.v_feed), float(cfg.radius), float(cfg.inertia),
            float(cfg.mass), float(cfg.torque_max), float(cfg.accel), int(cfg.n_rollers),
            int(cfg.n_knives), int(cfg.n_steps_max), int(cfg.k_sample), float(cfg.x_end),
            float(cfg.stall_dist), int(cfg.n_window), float(cfg.stall_time),
            float(cfg.stall_fraction), float(cfg.grip_stiffness), float(cfg.grip_damping),
            float(cfg.ramp_cut), float(cfg.inv_h), float(cfg.slip_tol), bool(cfg.hydraulic),
            float(cfg.ground_drag), bool(cfg.brake))


@njit(cache=True, inline="always")
def _on_stall(cfg, cuts, stall_rows, log, nst, ne, step, t_now, stall_timer, attempts, X,
              back, target, back_from):
    """A stall: its event and engaged cuts, then the operator policy's back-off or the end.

    Returns the reset stall clock, the event log's and the stall rows' lengths, the
    attempts, the back-off state (backing, target speed, where it started) and whether
    the run ends here.
    """
    first, peak, nst = _stall_rows(cuts, stall_rows, nst, ne)
    ne = _log(log, ne, EV_STALL, first, step - 1, t_now - stall_timer, t_now, peak,
              math.nan)
    if attempts < int(cfg.policy_max):
        attempts += 1
        ne = _log(log, ne, EV_BACKOFF, attempts, step - 1, t_now, math.nan, math.nan,
                  math.nan)
        return 0.0, ne, nst, attempts, True, float(cfg.back_speed), X, False
    return 0.0, ne, nst, attempts, back, target, back_from, True


@njit(cache=True, inline="always")
def _oil_step(hyd, w_cmd, w, dt):
    """The rollers' oil supply over one step, every motor at the roller speed ``w``.

    With the roller's speed at the step's start; the new pressures' torques act over the
    step (semi-implicit: see :mod:`headopt.sim.core.hydraulics`); the circuit books its
    energy. Returns the motors' mean torque (in series their pressures may differ).
    """
    motors = hyd.motors
    n_m = motors.shape[0]
    for i in range(n_m):
        motors[i, M_SPEED] = w
    circuit_step(hyd, w_cmd, dt)
    t_sum = 0.0
    for i in range(n_m):
        t_sum += motors[i, M_TORQUE]
    return t_sum / n_m


@njit(cache=True, inline="always")
def _feed_limits(X, inv_h, fric, adh, ground):
    """Coulomb resistance and adhesion limit at X (linear in the tables).

    The resistance is the quasi-static knife friction plus the ground's drag ``ground``
    [N] (both resist in either sense and hold a stopped trunk).
    """
    n_x = fric.shape[0]
    u = X * inv_h
    if u <= 0.0:
        return fric[0] + ground, adh[0]
    i = int(u)
    if i >= n_x - 1:
        return fric[n_x - 1] + ground, adh[n_x - 1]
    fu = u - i
    return (fric[i] + fu * (fric[i + 1] - fric[i])) + ground, \
        adh[i] + fu * (adh[i + 1] - adh[i])


@njit(cache=True, inline="always")
def _grip(u_rel, delta, sgn, k_t, c_t, f_adh, f_back, dt):
    """The grip: a stick spring per roller with its damping, capped at the adhesion limit.

    ``f_adh`` the limit pulling, ``f_back`` pushing back [N]. The loop's trial traction
    (:func:`_grip_step` solves the mid-step one from it).

    The spring is read mid-step: its travel at the step's start plus half a step at the
    start's slip rate ``u_rel`` (the loop advances the travel by the mid-step slip rate;
    read at the step's start, the undamped spring gained a factor 1 + (ω dt)²/2 of its
    energy per step, a damping ratio lower by ~ω dt / 4; read mid-step it neither gains
    nor loses). Beyond the cap it slides and the spring is reset to the cap. Returns the
    traction per roller, the spring's travel, whether it slides and the sliding sense.
    """
    f_t = k_t * (delta + 0.5 * u_rel * dt) + c_t * u_rel
    if f_t > f_adh or f_t < -f_back:
        sgn = 1.0 if f_t > 0.0 else -1.0
        f_t = f_adh if f_t > 0.0 else -f_back
        delta = f_t / k_t if k_t > 0.0 else 0.0
        return f_t, delta, True, sgn
    return f_t, delta, False, sgn


@njit(cache=True, inline="always")
def _step_response(f_t, hydraulic, t_h, J, w_cmd, w, dt, R, tmax, n, V, fwd, f_fr, m):
    """The roller's and the trunk's step under a traction ``f_t`` per roller.

    Returns the roller torque, the new roller and trunk speeds, the mid-step slip rate and
    its slope in ``f_t`` (the roller free of its speed loop: its limit, or the hydraulic
    drive; the trunk free of its resistances' hold).
    """
    T, w_new = _drive_torque(hydraulic, t_h, J, w_cmd, w, dt, f_t, R, tmax)
    a_tr, free = _acceleration(n * f_t, V, fwd, f_fr, m, dt)
    v_new = V + a_tr * dt
    slope = n * dt / (2.0 * m) if free else 0.0
    if hydraulic or not (T < tmax and T > -tmax):
        slope += R * R * dt / (2.0 * J)
    return T, w_new, v_new, 0.5 * (w + w_new) * R - 0.5 * (V + v_new), slope


@njit(cache=True, inline="always")
def _grip_step(delta, sgn, k_t, c_t, f_adh, f_back, dt, hydraulic, t_h, J, w_cmd, w, R,
               tmax, n, V, fwd, f_fr, m):
    """The grip (:func:`_grip`) with the drive and the trunk over one step, read mid-step.

    The traction is the spring at its mid-step travel and the damping at the mid-step slip
    rate u_mid: ``f = k_t (delta + u_mid dt / 2) + c_t u_mid`` (the implicit mid-point rule:
    the spring neither gains nor loses energy and the damping dissipates ``c_t u_mid²``
    per unit time). u_mid depends on ``f`` through the roller's and the trunk's step,
    linearly within a branch of their laws (:func:`_step_response`): from the traction
    the slip rate at the step's start gives, one linear solve. Read at the step's start,
    the damping lagged a trunk whose load changes within a step (a cut's force falling
    off as it is cut through) by half a step, first order in the step. Returns the
    traction per roller, the spring's travel at the step's end, whether it slides, its
    sense, the roller torque, the new roller and trunk speeds and the mid-step slip rate.
    """
    f0, _, _, _ = _grip(w * R - V, delta, sgn, k_t, c_t, math.inf, math.inf, dt)
    _, _, _, u0, slope = _step_response(f0, hydraulic, t_h, J, w_cmd, w, dt, R, tmax, n, V,
                                        fwd, f_fr, m)
    kappa = 0.5 * k_t * dt + c_t
    f_t = (k_t * delta + kappa * (u0 + slope * f0)) / (1.0 + kappa * slope)
    slipping = False
    if f_t > f_adh or f_t < -f_back:
        slipping = True
        sgn = 1.0 if f_t > 0.0 else -1.0
        f_t = f_adh if f_t > 0.0 else -f_back
        delta = f_t / k_t if k_t > 0.0 else 0.0
    T, w_new, v_new, u_mid, _ = _step_response(f_t, hydraulic, t_h, J, w_cmd, w, dt, R, tmax,
                                               n, V, fwd, f_fr, m)
    return f_t, delta + u_mid * dt, slipping, sgn, T, w_new, v_new, u_mid


@njit(cache=True, inline="always")
def _drive_torque(hydraulic, t_h, J, w_cmd, w, dt, f_t, R, tmax):
    """The roller torque (hydraulic, or the speed loop within its limit) and new speed."""
    if hydraulic:
        T = t_h
    else:
        T = J * (w_cmd - w) / dt + f_t * R
        if T > tmax:
            T = tmax
        elif T < -tmax:
            T = -tmax
    w_new = w + dt * (T - f_t * R) / J
    if not hydraulic and T < tmax and T > -tmax:
        w_new = w_cmd  # the speed loop holds the command exactly within its limit
    return T, w_new


@njit(cache=True, inline="always")
def _step_books(n, m, J, T, V, v_new, w, w_new, f_t, f_fr, f_cut, k_t, delta, delta_before,
                u_mid, dt, f_ground):
    """One step of the energy books, with the mid-step speeds.

    The motor's work goes to the kinetic energies, the grip (its spring's stored energy,
    and what it dissipates: the traction's work on the relative motion less the spring's
    change, sliding and damping alike) and the knives. They close exactly in discrete
    time, except in a step where the resistances stop the trunk (they then do only the
    work that stops it): that step attributes the difference explicitly. Returns the
    motor's, the knife friction's, the slip's and the cut's work, the cut's scale, the
    forward mid-step speed and the ground drag's work (``f_ground`` [N] of the
    resistance ``f_fr``: its share of the friction's work).
    """
    v_mid = 0.5 * (V + v_new)
    w_mid = 0.5 * (w + w_new)
    motor_step = n * T * w_mid * dt
    fric_step = f_fr * abs(v_mid) * dt
    cut_scale = 1.0
    v_fwd = v_mid if v_mid > 0.0 else 0.0
    dcut = f_cut * v_fwd * dt
    spring_step = 0.5 * n * k_t * (delta * delta - delta_before * delta_before)
    slip_step = n * f_t * u_mid * dt - spring_step
    ke_step = 0.5 * m * (v_new * v_new - V * V) + 0.5 * n * J * (w_new * w_new - w * w)
    rest = motor_step - ke_step - spring_step - slip_step - fric_step - dcut
    if abs(rest) > 1e-12 * (abs(motor_step) + abs(ke_step) + 1.0):
        if fric_step + dcut > 0.0:
            cut_scale = (fric_step + dcut + rest) / (fric_step + dcut)
            fric_step *= cut_scale
            dcut *= cut_scale
        else:
            slip_step += rest
    ground_step = fric_step * (f_ground / f_fr) if f_fr > 0.0 else 0.0
    return motor_step, fric_step - ground_step, slip_step, dcut, cut_scale, v_fwd, ground_step


@njit(cache=True, inline="always")
def _pass_cuts(cv, lift, log, ptr, n_eng, ne, x_old, x_new, t_now, step):
    """Start and finish the cuts the feed passes on its way from ``x_old`` to ``x_new``.

    ``cv``: the cuts' fields; ``lift``: each knife's lift off the stem over the step. A
    cut is through where its penetration with its knife's lift
    (:func:`headopt.sim.core.cutting.lifted_penetration`) reaches Φ// (the stub it leaves:
    the lift), and a cut its knife was lifted off (``passed``, at the lift in its ``stub``)
    is let pass. Returns the first cut not done with, the number engaged, the event log's
    length and where in the step a knife first met a branch (a fraction of its travel; -1:
    none did).
    """
    c_x0, c_apar, pmax, severed, c_kk = cv[0], cv[1], cv[2], cv[3], cv[4]
    c_t0, c_t1, c_peak, c_energy = cv[5], cv[6], cv[7], cv[8]
    c_cot, c_stub, passed = cv[10], cv[11], cv[12]
    n_cuts = c_x0.shape[0]
    c = ptr
    met = -1.0
    while c < n_cuts and c_x0[c] < x_new:
        if not severed[c]:
            g = lift[c_kk[c]]
            p = lifted_penetration(x_new - c_x0[c], g, c_cot[c])
            if c_t0[c] != c_t0[c]:
                c_t0[c] = t_now
                n_eng += 1
                theta = (c_x0[c] - x_old) / (x_new - x_old) if x_new > x_old else 0.0
                theta = min(max(theta, 0.0), 1.0)
                met = theta if met < 0.0 else min(met, theta)
            if passed[c]:
                severed[c] = True
                n_eng -= 1
                c_t1[c] = t_now
                ne = _log(log, ne, EV_PASSED, c, step, c_t0[c], t_now, c_peak[c],
                          c_energy[c], pmax[c], c_stub[c])
            elif p >= c_apar[c]:
                severed[c] = True
                n_eng -= 1
                c_t1[c] = t_now
                c_stub[c] = g
                ne = _log(log, ne, EV_BRANCH, c, step, c_t0[c], t_now, c_peak[c],
                          c_energy[c], c_apar[c], g)
        c += 1
    while ptr < n_cuts and severed[ptr]:
        ptr += 1
    return ptr, n_eng, ne, met


@njit(cache=True, inline="always")
def _write_sample(out, ns, t_now, X, V, v_cmd, T, w, R, traction, slipping, hyd,
                  per_knife, per_pen):
    """Sample ``ns``: its rows (:data:`SAMPLE_ROWS`) and each knife's force and depth.

    Returns the number of samples written.
    """
    samples = out.samples
    samples[0, ns] = t_now
    samples[1, ns] = X
    samples[2, ns] = V
    samples[3, ns] = v_cmd
    samples[4, ns] = T
    samples[5, ns] = w
    samples[6, ns] = w * R - V
    samples[7, ns] = traction
    samples[8, ns] = slipping
    motors = hyd.motors
    dp = flow = 0.0
    for i in range(motors.shape[0]):
        dp += motors[i, M_DP]
        flow += motors[i, M_FLOW]
    samples[9, ns] = dp / motors.shape[0]
    samples[10, ns] = flow / motors.shape[0]
    samples[11, ns] = hyd.state[S_PUMP_P]
    samples[12, ns] = hyd.state[S_PUMP_Q]
    for kk in range(per_knife.shape[0]):
        out.knife_force[kk, ns] = per_knife[kk]
        out.knife_depth[kk, ns] = per_pen[kk]
    return ns + 1


@njit(cache=True, inline="always")
def _book_cuts(live_c, live_f, n_live, c_peak, c_energy, v_fwd, dt, cut_scale):
    """The live cuts' peak force and energy over a step at forward speed ``v_fwd``."""
    for j in range(n_live):
        c = live_c[j]
        f = live_f[j]
        if f > c_peak[c]:
            c_peak[c] = f
        c_energy[c] += f * v_fwd * dt * cut_scale


@njit(cache=True, inline="always")
def _progress(ring, step, X):
    """The feed over the stall window, the last ``ring.shape[0]`` steps; keeps ``X``."""
    q = step % ring.shape[0]
    before = ring[q]
    ring[q] = X
    return X - before


@njit(cache=True, inline="always")
def _track_peaks(pk, contact, startup, torque, power, hydraulic_power):
    """A step's torque and powers into the peaks ``pk``.

    ``pk``: torque, power, hydraulic power while a knife is in a branch (``contact``),
    then the same over the speed ramp (``startup``).
    """
    if contact:
        pk[0] = max(pk[0], torque)
        pk[1] = max(pk[1], power)
        pk[2] = max(pk[2], hydraulic_power)
    if startup:
        pk[3] = max(pk[3], torque)
        pk[4] = max(pk[4], power)
        pk[5] = max(pk[5], hydraulic_power)


@njit(cache=True, inline="always")
def _window_start(pk, hist, opened, met_before, met_now, torque, power, hydraulic_power):
    """The peaks at the start of a branch contact's window that ``opened`` in this step.

    The knife met the branch within a step (a fraction ``met_now`` into this one, or
    ``met_before`` into the last one), not at a step's end: over a steep torque or power
    (the feed's response to the previous branch) a window's first whole step would move
    its peak with the step. Each step's value is read as the value at its midpoint,
    linear between midpoints, and the window's start is interpolated between the last
    step's and this step's (``hist``: their torque and powers, shifted here). Returns
    ``met_now``, the next step's ``met_before``.
    """
    hist[3], hist[4], hist[5] = torque, power, hydraulic_power
    s = met_before - 1.0 if met_before >= 0.0 else met_now  # start, in steps from this one
    if opened and s >= -1.0:
        u = min(max(s + 0.5, 0.0), 1.0)
        for q in range(3):
            pk[q] = max(pk[q], hist[q] + u * (hist[3 + q] - hist[q]))
    hist[0], hist[1], hist[2] = torque, power, hydraulic_power
    return met_now


@njit(cache=True, inline="always")
def _write_final(fin, counts, state, pk, books):
    """The :data:`FINAL` record: counts, final state, the peaks and the books."""
    fin.n_samples, fin.n_events, fin.n_stall_rows, fin.steps, fin.end_code, \
        fin.attempts, fin.n_slip = counts
    fin.X, fin.V, fin.omega, fin.delta, fin.blowup_time, fin.ground_J = state
    fin.peak_torque, fin.peak_power, fin.peak_hydraulic_power = pk[0], pk[1], pk[2]
    fin.startup_peak_torque, fin.startup_peak_power = pk[3], pk[4]
    fin.startup_peak_hydraulic_power = pk[5]
    fin.motor_J, fin.cut_J, fin.friction_J, fin.slip_J = books


_HELPERS = ("_steps", "_acceleration", "_step_response", "_grip_step", "_log",
            "_stall_rows", "_settings", "_command", "_on_stall", "_oil_step", "_feed_limits",
            "_grip", "_drive_torque", "_step_books", "_pass_cuts", "_meet_again", "_table_at",
            "_cut_forces", "_write_sample", "_book_cuts", "_progress", "_track_peaks",
            "_window_start", "_write_final", "lifted_penetration", "circuit_step")
#: The shared cutting helpers, which call no other compiled function (run as they are).
_LEAF_HELPERS = ("off_stem", "lifted_penetration", "kerf_reentry", "table_force")
#: The lift's helpers (interpreted in their module's namespace).
_LIFT_HELPERS = ("_meet_again", "_table_at", "_knife_force", "_excess", "_lift", "_deepen",
                 "_first_station", "_pass_within", "_follow", "_cut_forces")
#: The circuit step's own helpers (interpreted in its module's namespace).
_HYDRAULIC_HELPERS = ("valve_flow", "motor_torque", "oil_energy", "_ends", "_node_step")


@functools.lru_cache(maxsize=1)
def interpreted_step_loop():
    """:func:`step_loop`'s own source, run by the interpreter.

    Its helpers (and the cutting tables' :func:`~headopt.sim.core.cutting.table_force`) are
    interpreted too: the tests' second execution route, independent of numba's code
    generation.
    """
    space = dict(globals())
    hyd_space = dict(vars(hydraulics))
    lift_space = dict(vars(lift))
    for name in _LEAF_HELPERS:
        lift_space[name] = lift_space[name].py_func
    for name in _LIFT_HELPERS:
        fn = lift_space[name].py_func
        lift_space[name] = types.FunctionType(fn.__code__, lift_space, name, fn.__defaults__)
    for name in _HYDRAULIC_HELPERS:
        fn = hyd_space[name].py_func
        hyd_space[name] = types.FunctionType(fn.__code__, hyd_space, name, fn.__defaults__)
    for name in _HELPERS:
        fn = space[name].py_func
        if name in _LEAF_HELPERS:  # they call no helper: run in their own module
            space[name] = fn
            continue
        if name in _LIFT_HELPERS:
            space[name] = lift_space[name]
            continue
        home = hyd_space if name == "circuit_step" else space
        space[name] = types.FunctionType(fn.__code__, home, name, fn.__defaults__)
    fn = step_loop.py_func
    return types.FunctionType(fn.__code__, space, "step_loop", fn.__defaults__)
