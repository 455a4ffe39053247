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
they close exactly in discrete time.

For speed (large Monte Carlo runs) the step loop is compiled with numba
(:mod:`headopt.sim.reduced_kernel`; ``Settings(compiled_reduced=False)`` runs the same
source in the interpreter). Each branch's cutting table is interpolated in the ellipse
angle, and the output columns that follow from the position (clamps, arm angles,
``c_adh``) are looked up from the quasi-static tables once at the end, for all samples
together.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from headopt.sim.control import FULL_COMMAND_FRACTION
from headopt.sim.reduced_kernel import (
    END_BLOWUP,
    END_DELIMBED,
    END_STALLED,
    END_TIME_LIMIT,
    EV_BRANCH,
    EV_SLIP,
    EV_STALL,
    SAMPLE_ROWS,
    step_loop,
)
from headopt.sim.result import (
    EVENT_COLUMNS,
    Settings,
    SimulationResult,
    StallPolicy,
    column_index,
    kpis_from_arrays,
)
from headopt.sim.setup import Scene, arm_angles_for_tip_y, stack_arms, static_clamps

__all__ = ["run_reduced"]


def _mirror_key(arm, roller_radius: float) -> tuple:
    """The arm's linkage with y mirrored to its +y side.

    Arms with equal keys are mirror images: the clamp is the same, the rotation opposite.
    """
    def m(p):
        return (float(p[0]), float(p[1]) * arm.side)

    c = arm.cylinder
    return (arm.kind, m(arm.pivot), m(arm.tip), m(c.frame_anchor), m(c.arm_anchor),
            float(c.force), max(arm.open_limit, arm.close_limit),
            roller_radius if arm.kind == "roller" else 0.0)


def _pose_tables(scene: Scene, s_grid: np.ndarray):
    """Clamp force and arm angle of every arm at each station of the trunk (quasi-static).

    The trunk's axis is straight in this model, so an arm that is the mirror image of
    another one at the same station sees the same stem: its clamp is the same and its
    rotation the opposite (the tests check this against the scalar linkage route arm by
    arm). The distinct arms are evaluated at once, one row each
    (:func:`headopt.sim.setup.stack_arms`).
    """
    trunk = scene.trunk
    arms = scene.head.arms
    R = scene.roller_radius
    x_first = scene.head.knives[0].tip[0]
    rows: dict[tuple, int] = {}
    unique = []
    for a in arms:
        key = _mirror_key(a, R)
        if key not in rows:
            rows[key] = len(unique)
            unique.append(a)
    stack = stack_arms(unique)
    lead = np.array([[a.tip[0] - x_first] for a in unique])
    rr = np.array([[R if a.kind == "roller" else 0.0] for a in unique])
    lim = np.array([[max(a.open_limit, a.close_limit)] for a in unique])
    r = trunk.radius_at(s_grid[None, :] - lead)  # the stem under each arm
    ang = arm_angles_for_tip_y(stack, stack.side * (r + rr))
    inside = np.abs(np.nan_to_num(ang, nan=10.0)) <= lim
    ang_c = np.clip(np.nan_to_num(ang, nan=0.0), -lim, lim)
    clamp = np.where(inside, np.maximum(static_clamps(stack, ang_c, rr), 0.0), 0.0)
    d = 2.0 * r
    out = {}
    for a in arms:
        k = rows[_mirror_key(a, R)]
        sign = 1.0 if a.side == unique[k].side else -1.0
        out[a.name] = (clamp[k], ang_c[k] if sign > 0 else -ang_c[k], d[k])
    return out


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
    rollers = head.rollers
    knives = head.knives
    n = len(rollers)
    n_k = len(knives)
    max_time = settings.max_time or (3.0 * (scene.end_s - scene.start_s) / V_feed + 5.0)
    k_sample = settings.steps_per_sample
    t_sample = k_sample * dt

    # ---- quasi-static tables along the feed (X = distance fed)
    h = 0.02
    x_grid = np.arange(0.0, scene.end_s - scene.start_s + 0.5, h)
    s_grid = scene.start_s + x_grid
    poses = _pose_tables(scene, s_grid)
    fric = head.knife_friction * sum(poses[a.name][0] for a in knives)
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
    c_branch = [c[1] for c in cut_specs]
    c_knife = [c[2] for c in cut_specs]
    c_x0 = np.array([c[0] for c in cut_specs], dtype=float)
    c_apar = np.array([c[3] for c in cut_specs], dtype=float)
    c_kk = np.array([knife_index[c[2].name] for c in cut_specs], dtype=np.int64)
    c_tab = (np.stack([scene.table(c[1], c[2].component).values_array for c in cut_specs])
             if n_cuts else np.zeros((0, 2)))

    # ---- the step loop (compiled; the same source interpreted on request)
    n_steps_max = int(math.ceil(max_time / dt))
    policy_max = -1 if stall_policy is None else int(stall_policy.max_attempts)
    slow_speed = settings.stall_speed_fraction * V_feed
    n_window = max(1, int(round(settings.stall_time / t_sample)))
    ns_max = n_steps_max // k_sample + 1
    n_ev_max = n_steps_max + n_cuts + 2 * max(policy_max, 0) + 4
    n_st_max = max(n_cuts, 1) * (max(policy_max, 0) + 2)
    samples = np.empty((SAMPLE_ROWS, ns_max))
    force_k = np.empty((n_k, ns_max))
    pen_k = np.empty((n_k, ns_max))
    pmax = np.zeros(n_cuts)
    severed = np.zeros(n_cuts, dtype=np.bool_)
    c_t0 = np.full(n_cuts, math.nan)
    c_t1 = np.full(n_cuts, math.nan)
    c_peak = np.zeros(n_cuts)
    c_energy = np.zeros(n_cuts)
    ev_kind = np.empty(n_ev_max, dtype=np.int64)
    ev_idx = np.empty(n_ev_max, dtype=np.int64)
    ev_t = np.empty((4, n_ev_max))
    st_ev = np.empty(n_st_max, dtype=np.int64)
    st_cut = np.empty(n_st_max, dtype=np.int64)
    st_p = np.empty(n_st_max)
    loop = step_loop if settings.compiled_reduced else step_loop.py_func
    back_speed = -stall_policy.back_speed_fraction * V_feed if stall_policy else 0.0
    back_distance = stall_policy.back_distance if stall_policy else 0.0
    (ns, ne, nst, step, end_code, attempts, X, V, w, w_motor, w_cut, w_fric, w_slip,
     peak_torque, blowup_t) = loop(
        float(dt), float(V_feed), float(R), float(head.drive.roller_inertia), n,
        float(trunk.mass), float(scene.max_torque), float(V_feed / settings.ramp_time),
        n_steps_max, int(k_sample), float(scene.end_s - scene.start_s),
        float(max(settings.slip_speed_fraction * V_feed, settings.slip_speed_floor)),
        float(slow_speed * settings.stall_time), n_window, float(settings.stall_time),
        FULL_COMMAND_FRACTION,
        policy_max, float(back_speed), float(back_distance), 1.0 / h,
        np.ascontiguousarray(fric, dtype=float), np.ascontiguousarray(adh, dtype=float),
        c_x0, c_apar, c_kk, c_tab, n_k, 1e-3,
        samples, force_k, pen_k, pmax, severed, c_t0, c_t1, c_peak, c_energy,
        ev_kind, ev_idx, ev_t[0], ev_t[1], ev_t[2], ev_t[3], st_ev, st_cut, st_p)
    if end_code == END_BLOWUP:
        from headopt.sim.result import failed_result

        return failed_result(f"numerical blow-up: non-finite state at t = {blowup_t:.4f} s",
                             meta)
    done_reason = {END_TIME_LIMIT: "time limit", END_DELIMBED: "delimbed",
                   END_STALLED: "stalled"}[end_code]

    # ---- the event table, in the order the loop logged the events
    events: list[tuple] = []
    ev_rows = ev_t[:, :ne].T.tolist()
    kinds = ev_kind[:ne].tolist()
    idxs = ev_idx[:ne].tolist()
    for e in range(ne):
        kind, idx = kinds[e], idxs[e]
        t0, t1, peak, energy = ev_rows[e]
        if kind == EV_BRANCH:
            events.append(("branch", c_knife[idx].name, c_branch[idx], t0, t1, peak, energy,
                           f"diameter {trunk.branches[c_branch[idx]].diameter * 1e3:.0f} mm"))
        elif kind == EV_SLIP:
            events.append(("slip", "rollers", -1, t0, t1, math.nan, math.nan,
                           f"peak slip speed {peak:.3f} m/s"))
        elif kind == EV_STALL:
            rows = [k for k in range(nst) if st_ev[k] == e]
            detail = ", ".join(f"branch {c_branch[int(st_cut[k])]} at p = "
                               f"{st_p[k] * 1e3:.0f}/{c_apar[int(st_cut[k])] * 1e3:.0f} mm"
                               for k in rows)
            events.append(("stall", c_knife[idx].name if idx >= 0 else "",
                           c_branch[idx] if idx >= 0 else -1, t0, t1, peak, math.nan, detail))
        else:
            events.append(("backoff", "operator", -1, t0, math.nan, math.nan, math.nan,
                           f"attempt {idx} of {policy_max}"))
    t_end = step * dt
    n_cut = int(severed.sum())
    for c in np.flatnonzero(~severed).tolist():
        started = c_t0[c] == c_t0[c]
        events.append(("branch_uncut", c_knife[c].name if started else "", c_branch[c],
                       float(c_t0[c]), math.nan, float(c_peak[c]), float(c_energy[c]),
                       f"reached p = {pmax[c] * 1e3:.0f} of {c_apar[c] * 1e3:.0f} mm"))
    for i, b in enumerate(trunk.branches):
        if b.side not in first:
            events.append(("branch_uncut", "", i, math.nan, math.nan, 0.0, 0.0,
                           "no knife on its side"))
    events.append(("end", "run", -1, t_end, t_end, math.nan, math.nan, done_reason))
    x_butt0 = scene.start_s + knives[0].tip[0]  # butt x when the upper knives are at start
    ts = _timeseries(head, poses, cadh_grid, h, n, R, x_butt0, samples[:, :ns],
                     force_k[:, :ns], pen_k[:, :ns])
    ev = _event_table(events)
    J = head.drive.roller_inertia
    ke = 0.5 * trunk.mass * V**2 + 0.5 * n * J * w**2
    energy = {"motor_J": w_motor, "cylinders_J": 0.0, "cutting_J": w_cut,
              "contact_losses_J": w_fric + w_slip, "knife_friction_J": w_fric,
              "slip_losses_J": w_slip, "damper_losses_J": 0.0, "kinetic_change_J": ke,
              "spring_change_J": 0.0}
    energy["residual_J"] = w_motor - w_cut - w_fric - w_slip - ke
    meta = dict(meta)
    meta.update(end_reason=done_reason, stalled=end_code == END_STALLED, attempts=attempts,
                roller_radius_m=R, nominal_roller_clamp_N=scene.nominal_roller_clamp)
    n_stalls = int(np.count_nonzero(ev_kind[:ne] == EV_STALL))
    total_kW = n * samples[4, :ns] * samples[5, :ns] / 1e3
    kpis = kpis_from_arrays(total_kW, samples[8, :ns] > 0.5, n_stalls,
                            motor_work=w_motor, duration=t_end, distance=max(X, 0.0),
                            peak_torque=peak_torque, n_branches=len(trunk.branches),
                            n_cut=n_cut)
    geometry = {"outline": (trunk.s, trunk.offset, trunk.radius), "arms": [
        {"name": a.name, "kind": a.kind, "pivot": a.pivot, "tip": a.tip, "side": a.side,
         "station": a.station} for a in head.arms], "roller_radius": R, "saw": head.saw,
        "placement": ((x_butt0, 0.0), 0.0), "subframes": []}
    return SimulationResult(ok=True, failure_reason=None, kpis=kpis, timeseries=ts, events=ev,
                            energy=energy, meta=meta, geometry=geometry)


#: The string dtype pandas infers for text columns (``str`` in pandas 3, object before).
_STR = pd.Series(["text"]).dtype


def _event_table(events: list[tuple]) -> pd.DataFrame:
    """The event rows as the documented table (columns built with their dtypes)."""
    cols = list(zip(*events, strict=True))
    data = {}
    for name, values in zip(EVENT_COLUMNS, cols, strict=True):
        if name == "branch":
            data[name] = np.array(values, dtype=np.int64)
        elif name in ("start_s", "end_s", "peak_force_N", "energy_J"):
            data[name] = np.array(values, dtype=float)
        else:
            data[name] = pd.array(values, dtype=_STR)
    return pd.DataFrame(data)


def _timeseries(head, poses, cadh_grid, h, n, R, x_butt0, samples, force_k, pen_k
                ) -> pd.DataFrame:
    """The sampled state as the documented columns (position-derived ones looked up).

    The float columns go into one block (one allocation), the slip flags after.
    """
    x = samples[1]
    ns = x.size
    ix = np.clip(np.round(x / h).astype(int), 0, len(cadh_grid) - 1)
    torque, omega = samples[4], samples[5]
    zeros = np.zeros(ns)
    power = torque * omega / 1e3
    names = ["time_s", "trunk_position_m", "trunk_speed_m_s", "command_speed_m_s",
             "trunk_x_m", "trunk_y_m", "trunk_angle_rad", "total_power_kW", "slipping"]
    cols = [samples[0], x, samples[2], samples[3], x_butt0 + x, zeros, zeros, n * power,
            zeros]
    cadh = cadh_grid[ix]
    k = 0
    for a in head.arms:
        if a.kind == "knife":
            names += [f"force_{a.name}_N", f"penetration_{a.name}_m"]
            cols += [force_k[k], pen_k[k]]
            k += 1
        else:
            names += [f"torque_{a.name}_Nm", f"power_{a.name}_kW", f"slip_{a.name}_m_s",
                      f"c_adh_{a.name}", f"traction_{a.name}_N", f"omega_{a.name}_rad_s"]
            cols += [torque, power, samples[6], cadh, samples[7], omega]
        clamp, angle, _ = poses[a.name]
        names += [f"clamp_{a.name}_N", f"angle_{a.name}_rad"]
        cols += [clamp[ix], angle[ix]]
    df = pd.DataFrame(np.stack(cols).T, columns=column_index(tuple(names)))
    df.isetitem(8, samples[8] > 0.5)
    return df
