"""Reduced one-degree-of-freedom axial model of feeding and delimbing.

The trunk is a mass moving along its axis (position ``X`` of the upper knives along
the stem, speed ``V``), driven by ``n`` identical rollers of inertia ``J`` and effective
radius ``R`` whose motors hold the commanded speed within their torque limit (the same
semantics as the planar model's :class:`pymunk.SimpleMotor`: the torque is whatever
makes the speed reach the command in one step, clipped to the limit). Forces along the
axis: the cutting law of every branch in a knife (branches are cut by the first knife of
their side, as in the planar model when that knife is on the stem), Coulomb friction of
the knives ``μ Σ N_k`` with the quasi-static clamp ``N_k`` of each knife's linkage at the
local diameter, and the adhesion limit of each roller ``c_adh(d, N_r) N_r`` (feeding
law) beyond which it slips.

What it leaves out against the planar model: lateral and rotational motion of the
trunk (crook), arm dynamics and the self-energising of roller arms by the traction
(the clamp is the cylinder's quasi-static value), and contact compliance.

Time stepping is semi-implicit Euler with a fixed step; the books (motor work,
cutting work, friction and slip losses, kinetic energy) use the mid-step speed so that
they close exactly in discrete time. While the trunk tracks a constant command with
the rollers sticking below their limits, the state is known in closed form (``V`` =
command), and whole stretches are evaluated at once with numpy, the laws included;
the step-by-step loop runs only through ramps, saturations, slips and stalls.

For speed (large Monte Carlo runs) the hot loop uses plain Python floats and lists
(no numpy scalars, no per-step allocations), each branch's cutting table is a list
interpolated in the ellipse angle, and the output columns that follow from the
position (clamps, arm angles, ``c_adh``) are looked up from the quasi-static tables
once at the end, for all samples together.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from headopt.sim.result import EVENT_COLUMNS, Settings, SimulationResult, StallPolicy, compute_kpis
from headopt.sim.setup import Scene, arm_angles_for_tip_y, static_clamps

__all__ = ["run_reduced"]


def _pose_tables(scene: Scene, s_grid: np.ndarray):
    """Clamp force and arm angle of every arm at each station of the trunk (quasi-static)."""
    trunk = scene.trunk
    R = scene.roller_radius
    out = {}
    x_first = scene.head.knives[0].tip[0]
    for arm in scene.head.arms:
        r = trunk.radius_at(s_grid - (arm.tip[0] - x_first))  # the stem under this arm
        rr = R if arm.kind == "roller" else 0.0
        ang = arm_angles_for_tip_y(arm, arm.side * (r + rr))
        lim = max(arm.open_limit, arm.close_limit)
        inside = np.isfinite(ang) & (np.abs(np.nan_to_num(ang, nan=10.0)) <= lim)
        ang_c = np.clip(np.nan_to_num(ang, nan=0.0), -lim, lim)
        clamp = np.where(inside, np.maximum(static_clamps(arm, ang_c, rr), 0.0), 0.0)
        out[arm.name] = (clamp, ang_c, 2.0 * r)
    return out


#: Shortest tracking stretch evaluated at once [steps]; shorter ones are stepped.
_MIN_STRETCH = 4


def _acceleration(drive: float, v: float, forward_resist: float, friction: float,
                  mass: float, dt: float) -> tuple[float, float]:
    """Acceleration under a drive force against Coulomb-like resistances.

    Moving forward the cut and the knife friction resist; moving back only the
    friction (the knife leaves its kerf); a stopped trunk stays stopped unless the drive
    overcomes the resistance of the direction it pushes. A step that would reverse the
    motion stops the trunk instead (returned as the acceleration that brings it to 0).
    Returns ``(acceleration, direction)``.
    """
    eps = 1e-9
    if v > eps:
        a = (drive - forward_resist) / mass
        if v + a * dt < 0.0:
            a = -v / dt
        return a, 1.0
    if v < -eps:
        a = (drive + friction) / mass
        if v + a * dt > 0.0:
            a = -v / dt
        return a, -1.0
    if drive > forward_resist:
        return (drive - forward_resist) / mass, 1.0
    if drive < -friction:
        return (drive + friction) / mass, -1.0
    return -v / dt, 0.0


def run_reduced(scene: Scene, settings: Settings, stall_policy: StallPolicy | None,
                meta: dict[str, Any]) -> SimulationResult:
    """Run the reduced axial model on a resolved scene.

    Parameters
    ----------
    scene : Scene
    settings : Settings
    stall_policy : StallPolicy or None
    meta : dict

    Returns
    -------
    SimulationResult
    """
    from headopt.laws.delimbing import branch_section_axes

    head, trunk = scene.head, scene.trunk
    dt = settings.dt
    V_feed = scene.feed_speed
    R = scene.roller_radius
    J = head.drive.roller_inertia
    rollers = head.rollers
    knives = head.knives
    n = len(rollers)
    n_k = len(knives)
    m = trunk.mass
    m_eff = m + n * J / R**2
    t_max_torque = scene.max_torque
    mu = head.knife_friction
    accel = V_feed / settings.ramp_time
    max_time = settings.max_time or (3.0 * (scene.end_s - scene.start_s) / V_feed + 5.0)
    k_sample = settings.steps_per_sample
    t_sample = k_sample * dt

    # ---- quasi-static tables along the feed (X = distance fed)
    h = 0.02
    x_grid = np.arange(0.0, scene.end_s - scene.start_s + 0.5, h)
    s_grid = scene.start_s + x_grid
    poses = _pose_tables(scene, s_grid)
    fric = mu * sum(poses[a.name][0] for a in knives)
    roll_clamp = poses[rollers[0].name][0]
    roll_d = poses[rollers[0].name][2]
    cadh_grid = scene.adhesion.evaluate(roll_d, np.maximum(roll_clamp, 1.0))
    adh = np.where(roll_clamp > 0, cadh_grid * roll_clamp, 0.0)

    # ---- branches: cut by the first knife of their side
    first = {}
    for a in knives:
        first.setdefault(a.side, a)
    knife_index = {a.name: k for k, a in enumerate(knives)}
    cut_specs = []  # (start X, branch index, knife, a_par)
    if trunk.branches:
        b_all = trunk.branches
        a_par_all = np.asarray(branch_section_axes(
            np.array([b.diameter for b in b_all]), np.array([b.insertion_angle for b in b_all])
        )[0], dtype=float).reshape(-1)
        a_par_all = np.broadcast_to(a_par_all, (len(b_all),)).tolist()
        for i, b in enumerate(b_all):
            knife = first.get(b.side)
            if knife is None:
                continue
            a_par = a_par_all[i]
            cut_specs.append((b.position - 0.5 * a_par - scene.start_s, i, knife, a_par))
    cut_specs.sort(key=lambda c: c[0])
    scene.prepare_tables([(c[1], c[2].component) for c in cut_specs])
    n_cuts = len(cut_specs)
    c_x0 = [c[0] for c in cut_specs]
    c_branch = [c[1] for c in cut_specs]
    c_knife = [c[2] for c in cut_specs]
    c_kk = [knife_index[c[2].name] for c in cut_specs]
    c_apar = [c[3] for c in cut_specs]
    c_tab = [scene.table(c[1], c[2].component) for c in cut_specs]
    c_force = [t.force for t in c_tab]
    pmax = [0.0] * n_cuts
    severed = [False] * n_cuts
    c_t0 = [math.nan] * n_cuts
    c_t1 = [math.nan] * n_cuts
    c_peak = [0.0] * n_cuts
    c_energy = [0.0] * n_cuts
    ptr = 0  # first cut not yet severed (cuts in order of their start)
    n_eng = 0  # cuts started and not severed

    fric_l = fric.tolist()
    adh_l = adh.tolist()
    n_x = len(x_grid)
    inv_h = 1.0 / h

    events: list[dict] = []

    def event(kind, subject, branch, start, end, peak, energy, detail=""):
        events.append(dict(zip(EVENT_COLUMNS, (kind, subject, branch, start, end, peak,
                                               energy, detail), strict=True)))

    def branch_event(c):
        event("branch", c_knife[c].name, c_branch[c], c_t0[c], c_t1[c], c_peak[c],
              c_energy[c], f"diameter {trunk.branches[c_branch[c]].diameter * 1e3:.0f} mm")

    # ---- samples: the state only; columns that follow from X are looked up at the end
    r_t: list[float] = []
    r_x: list[float] = []
    r_v: list[float] = []
    r_vc: list[float] = []
    r_T: list[float] = []
    r_w: list[float] = []
    r_sv: list[float] = []
    r_tr: list[float] = []
    r_slip: list[bool] = []
    r_fk: list[list[float]] = [[] for _ in knives]
    r_pk: list[list[float]] = [[] for _ in knives]
    zeros_k = [0.0] * n_k

    X = 0.0
    V = 0.0
    w = 0.0
    v_cmd = 0.0
    target = V_feed
    mode = "forward"
    slipping = False
    slip_start = math.nan
    slip_peak = 0.0
    attempts = 0
    stall_timer = 0.0
    back_from = 0.0
    done_reason = "time limit"
    stalled_final = False
    w_motor = w_cut = w_fric = w_slip = 0.0
    peak_torque = 0.0
    n_steps_max = int(math.ceil(max_time / dt))
    step = 0
    x_end = scene.end_s - scene.start_s
    slip_tol = max(settings.slip_speed_fraction * V_feed, settings.slip_speed_floor)
    slow_speed = settings.stall_speed_fraction * V_feed
    stall_dist = slow_speed * settings.stall_time
    n_window = max(1, int(round(settings.stall_time / t_sample)))
    history: list[float] = [0.0] * (n_window + 1)
    T = 0.0
    sgn = 1.0
    a_tr = 0.0
    merged = False
    per_knife = zeros_k
    per_pen = zeros_k
    live_c: list[int] = []
    live_f: list[float] = []
    x_butt0 = scene.start_s + knives[0].tip[0]  # butt x when the upper knives are at start
    fast = settings.vectorised_reduced
    chunk = 25 * k_sample  # steps per vectorised stretch at most
    ramp_cut = 1e-3
    nJ_R = n * J / R
    tmax = t_max_torque

    while step < n_steps_max:
        if (fast and not slipping and mode == "forward" and v_cmd == target == V_feed
                and V == v_cmd and V > 0.0):
            # ---- tracking stretch: V = command exactly while the limits hold
            n_try = min(chunk, n_steps_max - step)
            # cuts the stretch would reach: if the largest force they can give (their
            # tables' peaks plus the knife friction) may break a limit, the stretch stops
            # before the first of them and the step loop takes the cut
            x_reach = X + V * dt * (n_try + 1)
            c = ptr
            f_bound = 0.0
            x_first_cut = math.inf
            while c < n_cuts and c_x0[c] < x_reach:
                if not severed[c]:
                    f_bound += c_tab[c].peak
                    if x_first_cut == math.inf:
                        x_first_cut = c_x0[c]
                c += 1
            if x_first_cut < math.inf:
                i_lo = min(max(int(X * inv_h), 0), n_x - 1)
                i_hi = min(max(int(x_reach * inv_h) + 2, i_lo + 1), n_x)
                f_bound += max(fric_l[i_lo:i_hi])
                if f_bound * R / n > tmax or f_bound / n > min(adh_l[i_lo:i_hi]):
                    n_free = int((x_first_cut - X) / (V * dt)) - 1
                    n_try = min(n_try, max(n_free, 0))
            if n_try < _MIN_STRETCH:
                vector_ok = False
            else:
                vector_ok = True
        else:
            vector_ok = False
        if vector_ok:
            k = np.arange(n_try, dtype=float)
            x_start = X + V * dt * k  # feed at the start of each step
            x_after = x_start + V * dt
            x_last = float(x_after[-1])
            f_fr_v = np.interp(x_start, x_grid, fric)
            f_cut_v = None
            live = []
            force_k = pen_v = None
            c = ptr
            while c < n_cuts and c_x0[c] < x_last:
                if severed[c]:
                    c += 1
                    continue
                x0 = c_x0[c]
                a_par = c_apar[c]
                p = x_start - x0
                inside = (p > 0.0) & (p < a_par)
                fc = np.where(inside, c_tab[c].force_array(np.clip(p, 0.0, a_par)), 0.0)
                if force_k is None:
                    force_k = np.zeros((n_k, n_try))
                    pen_v = np.zeros((n_k, n_try))
                    f_cut_v = np.zeros(n_try)
                f_cut_v += fc
                kk = c_kk[c]
                force_k[kk] += fc
                pen_v[kk] = np.where(inside, p, pen_v[kk])
                live.append((c, fc))
                c += 1
            fwd_v = f_fr_v if f_cut_v is None else f_cut_v + f_fr_v
            t_v = fwd_v * R / n
            bad = (t_v > tmax) | (t_v / R > np.interp(x_start, x_grid, adh)) | (x_start >= x_end)
            n_ok = int(np.argmax(bad)) if bad.any() else n_try
            if n_ok > 0:
                sl = slice(0, n_ok)
                x_new_v = x_after[sl]
                t_ok = t_v[sl]
                w_motor += float(np.sum(n * t_ok * (V / R) * dt))
                w_fric += float(np.sum(f_fr_v[sl] * V * dt))
                if live:
                    w_cut += float(np.sum(f_cut_v[sl] * V * dt))
                peak_torque = max(peak_torque, float(np.max(np.abs(t_ok))))
                t_end_step = (step + 1 + np.arange(n_ok)) * dt
                for c, fc in live:
                    x0, a_par = c_x0[c], c_apar[c]
                    fcs = fc[sl]
                    c_peak[c] = max(c_peak[c], float(np.max(fcs)))
                    c_energy[c] += float(np.sum(fcs * V * dt))
                    started = x_new_v > x0
                    if started.any():
                        if c_t0[c] != c_t0[c]:
                            c_t0[c] = float(t_end_step[int(np.argmax(started))])
                            n_eng += 1
                        pmax[c] = max(pmax[c], float(x_new_v[-1] - x0))
                    done_c = x_new_v - x0 >= a_par
                    if done_c.any():
                        severed[c] = True
                        n_eng -= 1
                        c_t1[c] = float(t_end_step[int(np.argmax(done_c))])
                        branch_event(c)
                while ptr < n_cuts and severed[ptr]:
                    ptr += 1
                # samples at the ends of steps k_sample, 2 k_sample, ... of the run
                idx = slice((-(step + 1)) % k_sample, n_ok, k_sample)
                xs = x_new_v[idx].tolist()
                ns = len(xs)
                r_t.extend(t_end_step[idx].tolist())
                r_x.extend(xs)
                r_v.extend([V] * ns)
                r_vc.extend([v_cmd] * ns)
                ts_T = t_ok[idx]
                r_T.extend(ts_T.tolist())
                r_w.extend([V / R] * ns)
                r_sv.extend([0.0] * ns)
                r_tr.extend((ts_T / R).tolist())
                r_slip.extend([False] * ns)
                for kk in range(n_k):
                    if force_k is None:
                        r_fk[kk].extend([0.0] * ns)
                        r_pk[kk].extend([0.0] * ns)
                    else:
                        r_fk[kk].extend(force_k[kk][idx].tolist())
                        r_pk[kk].extend(pen_v[kk][idx].tolist())
                history.extend(xs)
                stall_timer = 0.0  # tracking at full speed: progress rules a stall out
                X = float(x_new_v[-1])
                w = V / R
                T = float(t_ok[-1])
                step += n_ok
                if X >= x_end and step % k_sample == 0:
                    done_reason = "delimbed"
                    break
                continue
        t = step * dt
        if v_cmd != target:
            v_cmd = min(target, v_cmd + accel * dt) if v_cmd < target else \
                max(target, v_cmd - accel * dt)
        w_cmd = v_cmd / R
        # ---- cutting force at X (forward, beyond the deepest point)
        f_cut = 0.0
        if live_c:
            live_c = []
            live_f = []
        per_knife = per_pen = zeros_k
        c = ptr
        while c < n_cuts and c_x0[c] < X:
            if not severed[c]:
                p = X - c_x0[c]
                if p < c_apar[c]:
                    f = c_force[c](p) if p >= pmax[c] - ramp_cut else 0.0
                    if per_knife is zeros_k:
                        per_knife = [0.0] * n_k
                        per_pen = [0.0] * n_k
                    live_c.append(c)
                    live_f.append(f)
                    f_cut += f
                    kk = c_kk[c]
                    per_knife[kk] += f
                    per_pen[kk] = p
            c += 1
        # ---- quasi-static friction and adhesion limit at X (linear in the 2 cm table)
        u = X * inv_h
        if u <= 0.0:
            f_fr, f_adh = fric_l[0], adh_l[0]
        else:
            i = int(u)
            if i >= n_x - 1:
                f_fr, f_adh = fric_l[-1], adh_l[-1]
            else:
                f = u - i
                f_fr = fric_l[i] + f * (fric_l[i + 1] - fric_l[i])
                f_adh = adh_l[i] + f * (adh_l[i + 1] - adh_l[i])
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
                a_tr = 0.0  # tracking the command within the limit: exactly, as stretches
            elif V > 1e-9:  # moving forward: _acceleration's first case, inlined
                a_tr = (n * T / R - fwd) / m_eff
                if V + a_tr * dt < 0.0:
                    a_tr = -V / dt
            else:
                a_tr, _ = _acceleration(n * T / R, V, fwd, f_fr, m_eff, dt)
            traction = T / R - J * a_tr / R**2
            if abs(traction) > f_adh:
                slipping = True
                slip_start, slip_peak = t, 0.0
            else:
                v_new = V + a_tr * dt
                w_new = v_new / R
        if slipping:
            rel = w * R - V
            sgn = 1.0 if rel > 0 else (-1.0 if rel < 0 else (1.0 if T >= 0 else -1.0))
            t_need = J * (w_cmd - w) / dt + f_adh * R * sgn
            T = max(-tmax, min(tmax, t_need))
            w_new = w + dt * (T - f_adh * R * sgn) / J
            a_tr, _ = _acceleration(n * f_adh * sgn, V, fwd, f_fr, m, dt)
            v_new = V + a_tr * dt
            if (w_new * R - v_new) * sgn <= 0.0:
                # surfaces meet: stick with the momentum of both
                v_common = (m * v_new + nJ_R * w_new) / m_eff
                v_new, w_new = v_common, v_common / R
                merged = True
                slipping = False
                event("slip", "rollers", -1, slip_start, t + dt, math.nan, math.nan,
                      f"peak slip speed {slip_peak:.3f} m/s")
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
        if live_c:
            for c, f in zip(live_c, live_f, strict=True):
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
                        branch_event(c)
                c += 1
            while ptr < n_cuts and severed[ptr]:
                ptr += 1
        aT = T if T >= 0.0 else -T
        if aT > peak_torque:
            peak_torque = aT
        X, V, w = x_new, v_new, w_new
        step += 1
        if (X + V + w) * 0.0 != 0.0:  # NaN or infinity in the state
            from headopt.sim.result import failed_result

            return failed_result(f"numerical blow-up: non-finite state at t = {t:.4f} s", meta)
        if step % k_sample:
            continue
        # ---- sample
        t_now = step * dt
        r_t.append(t_now)
        r_x.append(X)
        r_v.append(V)
        r_vc.append(v_cmd)
        r_T.append(T)
        r_w.append(w)
        r_sv.append(w * R - V)
        r_tr.append(traction_now)
        r_slip.append(slipping and abs(w * R - V) > slip_tol)
        for kk in range(n_k):
            r_fk[kk].append(per_knife[kk])
            r_pk[kk].append(per_pen[kk])
        history.append(X)
        if mode == "forward" and v_cmd >= 0.99 * V_feed and n_eng:
            stall_timer += t_sample
        else:
            stall_timer = 0.0
        if stall_timer >= settings.stall_time and X - history[-n_window - 1] < stall_dist:
            eng = [c for c in range(n_cuts) if not severed[c] and c_t0[c] == c_t0[c]]
            detail = ", ".join(f"branch {c_branch[c]} at p = {pmax[c] * 1e3:.0f}/"
                               f"{c_apar[c] * 1e3:.0f} mm" for c in eng)
            event("stall", c_knife[eng[0]].name, c_branch[eng[0]], t_now - stall_timer, t_now,
                  max(c_peak[c] for c in eng), math.nan, detail)
            stall_timer = 0.0
            if stall_policy is not None and attempts < stall_policy.max_attempts:
                attempts += 1
                mode = "back"
                target = -stall_policy.back_speed_fraction * V_feed
                back_from = X
                event("backoff", "operator", -1, t_now, math.nan, math.nan, math.nan,
                      f"attempt {attempts} of {stall_policy.max_attempts}")
            else:
                stalled_final = True
                done_reason = "stalled"
                break
        if mode == "back" and stall_policy is not None and \
                back_from - X >= stall_policy.back_distance:
            mode = "forward"
            target = V_feed
        if X >= x_end:
            done_reason = "delimbed"
            break
    t_end = step * dt
    if slipping:
        event("slip", "rollers", -1, slip_start, t_end, math.nan, math.nan,
              f"peak slip speed {slip_peak:.3f} m/s")
    n_cut = 0
    for c in range(n_cuts):
        if severed[c]:
            n_cut += 1
        else:
            event("branch_uncut", c_knife[c].name if c_t0[c] == c_t0[c] else "",
                  c_branch[c], c_t0[c], math.nan, c_peak[c], c_energy[c],
                  f"reached p = {pmax[c] * 1e3:.0f} of {c_apar[c] * 1e3:.0f} mm")
    for i, b in enumerate(trunk.branches):
        if b.side not in first:
            event("branch_uncut", "", i, math.nan, math.nan, 0.0, 0.0, "no knife on its side")
    event("end", "run", -1, t_end, t_end, math.nan, math.nan, done_reason)
    ts = _timeseries(head, poses, cadh_grid, h, n, R, x_butt0, r_t, r_x, r_v, r_vc, r_T, r_w,
                     r_sv, r_tr, r_slip, r_fk, r_pk)
    ev = pd.DataFrame(events, columns=list(EVENT_COLUMNS))
    ke = 0.5 * m * V**2 + 0.5 * n * J * w**2
    energy = {"motor_J": w_motor, "cylinders_J": 0.0, "cutting_J": w_cut,
              "contact_losses_J": w_fric + w_slip, "knife_friction_J": w_fric,
              "slip_losses_J": w_slip, "damper_losses_J": 0.0, "kinetic_change_J": ke,
              "spring_change_J": 0.0}
    energy["residual_J"] = w_motor - w_cut - w_fric - w_slip - ke
    meta = dict(meta)
    meta.update(end_reason=done_reason, stalled=stalled_final, attempts=attempts,
                roller_radius_m=R, nominal_roller_clamp_N=scene.nominal_roller_clamp)
    kpis = compute_kpis(ts, ev, motor_work=w_motor, duration=t_end, distance=max(X, 0.0),
                        peak_torque=peak_torque, n_branches=len(trunk.branches), n_cut=n_cut)
    geometry = {"outline": (trunk.s, trunk.offset, trunk.radius), "arms": [
        {"name": a.name, "kind": a.kind, "pivot": a.pivot, "tip": a.tip, "side": a.side,
         "station": a.station} for a in head.arms], "roller_radius": R, "saw": head.saw,
        "placement": ((x_butt0, 0.0), 0.0), "subframes": []}
    return SimulationResult(ok=True, failure_reason=None, kpis=kpis, timeseries=ts, events=ev,
                            energy=energy, meta=meta, geometry=geometry)


def _timeseries(head, poses, cadh_grid, h, n, R, x_butt0, r_t, r_x, r_v, r_vc, r_T, r_w,
                r_sv, r_tr, r_slip, r_fk, r_pk) -> pd.DataFrame:
    """The sampled state as the documented columns (position-derived ones looked up)."""
    x = np.array(r_x, dtype=float)
    ns = x.size
    ix = np.clip(np.round(x / h).astype(int), 0, len(cadh_grid) - 1) if ns else \
        np.zeros(0, dtype=int)
    torque = np.array(r_T, dtype=float)
    omega = np.array(r_w, dtype=float)
    zeros = np.zeros(ns)
    cols: dict[str, Any] = {
        "time_s": np.array(r_t, dtype=float), "trunk_position_m": x,
        "trunk_speed_m_s": np.array(r_v, dtype=float),
        "command_speed_m_s": np.array(r_vc, dtype=float), "trunk_x_m": x_butt0 + x,
        "trunk_y_m": zeros, "trunk_angle_rad": zeros,
        "total_power_kW": n * torque * omega / 1e3,
        "slipping": np.array(r_slip, dtype=bool)}
    power = torque * omega / 1e3
    slip = np.array(r_sv, dtype=float)
    traction = np.array(r_tr, dtype=float)
    cadh = cadh_grid[ix]
    k = 0
    for a in head.arms:
        if a.kind == "knife":
            cols[f"force_{a.name}_N"] = np.array(r_fk[k], dtype=float)
            cols[f"penetration_{a.name}_m"] = np.array(r_pk[k], dtype=float)
            k += 1
        else:
            cols[f"torque_{a.name}_Nm"] = torque
            cols[f"power_{a.name}_kW"] = power
            cols[f"slip_{a.name}_m_s"] = slip
            cols[f"c_adh_{a.name}"] = cadh
            cols[f"traction_{a.name}_N"] = traction
            cols[f"omega_{a.name}_rad_s"] = omega
        clamp, angle, _ = poses[a.name]
        cols[f"clamp_{a.name}_N"] = clamp[ix]
        cols[f"angle_{a.name}_rad"] = angle[ix]
    return pd.DataFrame(cols)
