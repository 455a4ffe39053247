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
    cuts = []  # (branch index, knife arm, start X, a_par, table)
    for i, b in enumerate(trunk.branches):
        a_par, _ = branch_section_axes(b.diameter, b.insertion_angle)
        a_par = float(a_par)
        knife = first.get(b.side)
        if knife is None:
            continue
        x0 = b.position - 0.5 * a_par - scene.start_s
        cuts.append([i, knife, x0, a_par, scene.table(i, knife.component)])
    cuts.sort(key=lambda c: c[2])
    cut_x0 = [c[2] for c in cuts]
    ptr = [0]  # first cut not yet severed (cuts in order of their start)
    n_cuts = len(cuts)
    state = {"pmax": [0.0] * n_cuts, "severed": [False] * n_cuts, "t0": [math.nan] * n_cuts,
             "t1": [math.nan] * n_cuts, "peak": [0.0] * n_cuts, "energy": [0.0] * n_cuts}
    knife_index = {a.name: k for k, a in enumerate(knives)}

    fric_l = [float(v) for v in fric]
    adh_l = [float(v) for v in adh]
    n_x = len(x_grid)

    def interp(vals, x):
        u = x / h
        if u <= 0.0:
            return vals[0]
        i = int(u)
        if i >= n_x - 1:
            return vals[-1]
        return vals[i] + (u - i) * (vals[i + 1] - vals[i])

    per_pen = [0.0] * len(knives)
    live_f: list = []

    def cut_force(x, per_knife):
        """Total cutting force at feed X [m] (forward, beyond the deepest point)."""
        total = 0.0
        for c in range(ptr[0], n_cuts):
            x0 = cut_x0[c]
            if x0 >= x:
                break
            if state["severed"][c]:
                continue
            _, knife, _, a_par, tab = cuts[c]
            p = x - x0
            if p >= a_par:
                continue
            f = tab.force(p) if p >= state["pmax"][c] - 1e-3 else 0.0
            live_f.append((c, f))
            total += f
            per_knife[knife_index[knife.name]] += f
            per_pen[knife_index[knife.name]] = p
        return total

    events: list[dict] = []

    def event(kind, subject, branch, start, end, peak, energy, detail=""):
        events.append(dict(zip(EVENT_COLUMNS, (kind, subject, branch, start, end, peak,
                                               energy, detail), strict=True)))

    # ---- records
    cols: dict[str, list] = {k: [] for k in (
        "time_s", "trunk_position_m", "trunk_speed_m_s", "command_speed_m_s", "trunk_x_m",
        "trunk_y_m", "trunk_angle_rad", "total_power_kW", "slipping")}
    for a in head.arms:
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
    n_window = max(1, int(round(settings.stall_time / t_sample)))
    history: list[float] = [0.0] * (n_window + 1)
    T = 0.0
    merged = False
    per_knife = [0.0] * len(knives)

    def advance_cuts(x_new, t_now, f_tot_at):
        # start, deepen and finish cuts as X passes them
        while ptr[0] < n_cuts and state["severed"][ptr[0]]:
            ptr[0] += 1
        for c in range(ptr[0], n_cuts):
            x0 = cut_x0[c]
            if x0 >= x_new:
                break
            if state["severed"][c]:
                continue
            p = x_new - x0
            if state["t0"][c] != state["t0"][c]:
                state["t0"][c] = t_now
            if p > state["pmax"][c]:
                state["pmax"][c] = p
            if p >= cuts[c][3]:
                state["severed"][c] = True
                state["t1"][c] = t_now
                event("branch", cuts[c][1].name, cuts[c][0], state["t0"][c], t_now,
                      state["peak"][c], state["energy"][c],
                      f"diameter {trunk.branches[cuts[c][0]].diameter * 1e3:.0f} mm")

    def engaged():
        return [c for c in range(n_cuts) if not state["severed"][c]
                and state["t0"][c] == state["t0"][c]]

    x_grid_l = x_grid
    x_butt0 = scene.start_s + knives[0].tip[0]  # butt x when the upper knives are at start
    fast = settings.vectorised_reduced
    chunk = 25 * k_sample  # steps per vectorised stretch (a whole number of samples)

    while step < n_steps_max:
        t = step * dt
        if (fast and not slipping and mode == "forward" and v_cmd == target == V_feed
                and V == v_cmd and step % k_sample == 0 and V > 0.0):
            # ---- tracking stretch: V = command exactly while the limits hold
            n_try = min(chunk, n_steps_max - step)
            k = np.arange(n_try, dtype=float)
            x_start = X + V * dt * k  # feed at the start of each step
            x_after = x_start + V * dt
            f_cut_v = np.zeros(n_try)
            pen_v = np.zeros((len(knives), n_try))
            force_k = np.zeros((len(knives), n_try))
            live = []
            for c in range(ptr[0], n_cuts):
                x0 = cut_x0[c]
                if x0 >= x_after[-1]:
                    break
                if state["severed"][c]:
                    continue
                a_par = cuts[c][3]
                p = x_start - x0
                inside = (p > 0.0) & (p < a_par)
                if not inside.any() and not (x_after > x0).any():
                    continue
                fc = np.where(inside, cuts[c][4].force_array(np.clip(p, 0.0, a_par)), 0.0)
                f_cut_v += fc
                kk = knife_index[cuts[c][1].name]
                force_k[kk] += fc
                pen_v[kk] = np.where(inside, p, pen_v[kk])
                live.append((c, fc))
            f_fr_v = np.interp(x_start, x_grid_l, fric)
            f_adh_v = np.interp(x_start, x_grid_l, adh)
            fwd_v = f_cut_v + f_fr_v
            t_v = fwd_v * R / n
            bad = (t_v > t_max_torque) | (t_v / R > f_adh_v) | (x_start >= x_end)
            n_ok = int(np.argmax(bad)) if bad.any() else n_try
            n_ok -= n_ok % k_sample
            if n_ok > 0:
                sl = slice(0, n_ok)
                x_new_v = x_after[sl]
                w_motor += float(np.sum(n * t_v[sl] * (V / R) * dt))
                w_fric += float(np.sum(f_fr_v[sl] * V * dt))
                w_cut += float(np.sum(f_cut_v[sl] * V * dt))
                peak_torque = max(peak_torque, float(np.max(np.abs(t_v[sl]))))
                t_end_step = (step + 1 + np.arange(n_ok)) * dt
                for c, fc in live:
                    x0, a_par = cut_x0[c], cuts[c][3]
                    fcs = fc[sl]
                    state["peak"][c] = max(state["peak"][c], float(np.max(fcs)))
                    state["energy"][c] += float(np.sum(fcs * V * dt))
                    started = x_new_v > x0
                    if state["t0"][c] != state["t0"][c] and started.any():
                        state["t0"][c] = float(t_end_step[int(np.argmax(started))])
                    if started.any():
                        state["pmax"][c] = max(state["pmax"][c], float(x_new_v[-1] - x0))
                    done_c = x_new_v - x0 >= a_par
                    if done_c.any():
                        state["severed"][c] = True
                        state["t1"][c] = float(t_end_step[int(np.argmax(done_c))])
                        event("branch", cuts[c][1].name, cuts[c][0], state["t0"][c],
                              state["t1"][c], state["peak"][c], state["energy"][c],
                              f"diameter {trunk.branches[cuts[c][0]].diameter * 1e3:.0f} mm")
                while ptr[0] < n_cuts and state["severed"][ptr[0]]:
                    ptr[0] += 1
                # samples at the ends of steps k_sample, 2 k_sample, ...
                idx = np.arange(k_sample - 1, n_ok, k_sample)
                xs = x_new_v[idx]
                ix = np.clip(np.round(xs / h).astype(int), 0, len(x_grid) - 1)
                ns = len(idx)
                cols["time_s"].extend(t_end_step[idx].tolist())
                cols["trunk_position_m"].extend(xs.tolist())
                cols["trunk_speed_m_s"].extend([V] * ns)
                cols["command_speed_m_s"].extend([v_cmd] * ns)
                cols["trunk_x_m"].extend((x_butt0 + xs).tolist())
                cols["trunk_y_m"].extend([0.0] * ns)
                cols["trunk_angle_rad"].extend([0.0] * ns)
                cols["total_power_kW"].extend((n * t_v[idx] * (V / R) / 1e3).tolist())
                cols["slipping"].extend([False] * ns)
                for kk, a in enumerate(knives):
                    cols[f"force_{a.name}_N"].extend(force_k[kk][idx].tolist())
                    cols[f"penetration_{a.name}_m"].extend(pen_v[kk][idx].tolist())
                for a in head.arms:
                    clamp, angle, _ = poses[a.name]
                    cols[f"clamp_{a.name}_N"].extend(clamp[ix].tolist())
                    cols[f"angle_{a.name}_rad"].extend(angle[ix].tolist())
                    if a.kind == "roller":
                        cols[f"torque_{a.name}_Nm"].extend(t_v[idx].tolist())
                        cols[f"power_{a.name}_kW"].extend((t_v[idx] * (V / R) / 1e3).tolist())
                        cols[f"slip_{a.name}_m_s"].extend([0.0] * ns)
                        cols[f"c_adh_{a.name}"].extend(cadh_grid[ix].tolist())
                        cols[f"traction_{a.name}_N"].extend((t_v[idx] / R).tolist())
                        cols[f"omega_{a.name}_rad_s"].extend([V / R] * ns)
                history.extend(xs.tolist())
                stall_timer = 0.0  # tracking at full speed: progress rules a stall out
                X = float(x_new_v[-1])
                w = V / R
                T = float(t_v[n_ok - 1])
                step += n_ok
                if X >= x_end:
                    done_reason = "delimbed"
                    break
                continue
        t = step * dt
        if v_cmd != target:
            v_cmd = min(target, v_cmd + accel * dt) if v_cmd < target else \
                max(target, v_cmd - accel * dt)
        w_cmd = v_cmd / R
        per_knife = [0.0] * len(knives)
        per_pen = [0.0] * len(knives)
        live_f = []
        f_cut = cut_force(X, per_knife)
        f_fr = interp(fric_l, X)
        f_adh = interp(adh_l, X)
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
            T = max(-t_max_torque, min(t_max_torque, d_need * R / n))
            a_tr, fr_sign = _acceleration(n * T / R, V, fwd, f_fr, m_eff, dt)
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
            T = max(-t_max_torque, min(t_max_torque, t_need))
            w_new = w + dt * (T - f_adh * R * sgn) / J
            a_tr, fr_sign = _acceleration(n * f_adh * sgn, V, fwd, f_fr, m, dt)
            v_new = V + a_tr * dt
            if (w_new * R - v_new) * sgn <= 0.0:
                # surfaces meet: stick with the momentum of both
                v_common = (m * v_new + n * J / R * w_new) / m_eff
                v_new, w_new = v_common, v_common / R
                merged = True
                slipping = False
                event("slip", "rollers", -1, slip_start, t + dt, math.nan, math.nan,
                      f"peak slip speed {slip_peak:.3f} m/s")
            else:
                slip_peak = max(slip_peak, abs(w_new * R - v_new))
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
        dcut = f_cut * max(v_mid, 0.0) * dt
        slip_step = (n * f_adh * abs(w_mid * R - v_mid) * dt) if (slipping or merged) else 0.0
        ke_step = 0.5 * m * (v_new**2 - V**2) + 0.5 * n * J * (w_new**2 - w**2)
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
        for c, f in live_f:
            if f > state["peak"][c]:
                state["peak"][c] = f
            state["energy"][c] += f * max(v_mid, 0.0) * dt * cut_scale
        advance_cuts(x_new, t + dt, f_cut)
        peak_torque = max(peak_torque, abs(T))
        X, V, w = x_new, v_new, w_new
        step += 1
        if not (math.isfinite(X) and math.isfinite(V) and math.isfinite(w)):
            from headopt.sim.result import failed_result

            return failed_result(f"numerical blow-up: non-finite state at t = {t:.4f} s", meta)
        if step % k_sample:
            continue
        # ---- sample
        t_now = step * dt
        ix = min(max(int(round(X / h)), 0), len(x_grid) - 1)
        cols["time_s"].append(t_now)
        cols["trunk_position_m"].append(X)
        cols["trunk_speed_m_s"].append(V)
        cols["command_speed_m_s"].append(v_cmd)
        cols["trunk_x_m"].append(x_butt0 + X)
        cols["trunk_y_m"].append(0.0)
        cols["trunk_angle_rad"].append(0.0)
        cols["total_power_kW"].append(n * T * w / 1e3)
        is_slip = slipping and abs(w * R - V) > slip_tol
        cols["slipping"].append(is_slip)
        for k, a in enumerate(knives):
            cols[f"force_{a.name}_N"].append(per_knife[k])
            cols[f"penetration_{a.name}_m"].append(per_pen[k])
        for a in head.arms:
            clamp, angle, _ = poses[a.name]
            cols[f"clamp_{a.name}_N"].append(float(clamp[ix]))
            cols[f"angle_{a.name}_rad"].append(float(angle[ix]))
            if a.kind == "roller":
                cols[f"torque_{a.name}_Nm"].append(T)
                cols[f"power_{a.name}_kW"].append(T * w / 1e3)
                cols[f"slip_{a.name}_m_s"].append(w * R - V)
                cols[f"c_adh_{a.name}"].append(float(cadh_grid[ix]))
                cols[f"traction_{a.name}_N"].append(traction_now)
                cols[f"omega_{a.name}_rad_s"].append(w)
        eng = engaged()
        history.append(X)
        if mode == "forward" and v_cmd >= 0.99 * V_feed and eng:
            stall_timer += t_sample
        else:
            stall_timer = 0.0
        if stall_timer >= settings.stall_time and \
                X - history[-n_window - 1] < slow_speed * settings.stall_time:
            detail = ", ".join(f"branch {cuts[c][0]} at p = {state['pmax'][c] * 1e3:.0f}/"
                               f"{cuts[c][3] * 1e3:.0f} mm" for c in eng)
            event("stall", cuts[eng[0]][1].name, cuts[eng[0]][0], t_now - stall_timer, t_now,
                  max(state["peak"][c] for c in eng), math.nan, detail)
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
        if state["severed"][c]:
            n_cut += 1
        else:
            event("branch_uncut", cuts[c][1].name if state["t0"][c] == state["t0"][c] else "",
                  cuts[c][0], state["t0"][c], math.nan, state["peak"][c], state["energy"][c],
                  f"reached p = {state['pmax'][c] * 1e3:.0f} of {cuts[c][3] * 1e3:.0f} mm")
    for i, b in enumerate(trunk.branches):
        if b.side not in first:
            event("branch_uncut", "", i, math.nan, math.nan, 0.0, 0.0, "no knife on its side")
    event("end", "run", -1, t_end, t_end, math.nan, math.nan, done_reason)
    ts = pd.DataFrame(cols)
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
