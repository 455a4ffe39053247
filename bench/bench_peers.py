"""Peer engine: MuJoCo running the paper's check case beside headopt's planar simulator.

The check case (paper §4.2): a straight cylindrical trunk with one perpendicular
cylindrical branch, fed by two speed-controlled rollers (ideal speed control). Both
engines take the same inputs from ``headopt.sim.core.scene.build_scene``: trunk mass, roller
contact radius, nominal roller clamp force, c_adh at that clamp as the friction of the
roller/trunk contact, and the cutting law F(p) of the knife that headopt's run used.

MuJoCo model: the trunk is a box on a slide joint; each roller is a sphere of the
contact radius on a slide joint across the trunk (pushed by a constant clamp actuator)
and a hinge driven by a stiff velocity servo (ideal speed control). Since MuJoCo's
rollers sit on straight slides rather than on arms, whose motor reaction raises the
clamp during a cut, they are clamped with the largest clamp force headopt reached
(+20 %), so neither engine slips and the torque traces compare the drives, not the
clamp linkages. The cutting force F(p) is applied to the trunk as an external force,
with the penetration p measured from the trunk position at which headopt's run
started the cut (same geometry).

Figures: wall time of each engine for the same simulated time (ratio), and agreement
of the per-roller torque trace over the cut: the torque impulse ratio (target 0.9–1.1),
the peak ratio and the RMS difference relative to the peak. headopt's rollers ride on
arms whose dynamics add a short overshoot and a ring-down after the cut that the
slide-mounted MuJoCo rollers do not have; the last two figures show that difference.
Run ``python bench/bench_peers.py`` to print them.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from _report import main

FEED_SPEED = 4.0  # m/s
TRUNK_LENGTH = 6.0  # m
TRUNK_DIAMETER = 0.30  # m
BRANCH = dict(position=3.0, side=1.0, diameter=0.04, insertion_angle=np.pi / 2)
SAMPLE_RATE = 1000.0  # Hz (every step), to resolve a ~10 ms cut
HEAD = "kesla25rh_like"


def _headopt_run(dt: float):
    from headopt.params import load_parameter_set
    from headopt.sim import simulate
    from headopt.sim.result import Settings
    from headopt.sim.trunk import BranchSpec, TrunkProfile

    trunk = TrunkProfile.straight_cylinder(TRUNK_LENGTH, TRUNK_DIAMETER,
                                           branches=[BranchSpec(**BRANCH)])
    params = load_parameter_set("paper_reference")
    t0 = time.perf_counter()
    res = simulate(HEAD, trunk, feed_speed=FEED_SPEED, drive="ideal", fidelity="planar",
                   params=params, settings=Settings(dt=dt, sample_rate=SAMPLE_RATE))
    wall = time.perf_counter() - t0
    return trunk, params, res, wall


def _mujoco_xml(trunk_mass, roller_radius, friction, dt, trunk_radius, length):
    half_len = 2.0 * length  # long enough that the rollers never run off the box
    servo = 5e4  # N·m·s/rad: a stiff velocity servo, the ideal speed control
    rollers = ""
    for name, sign in (("left", 1.0), ("right", -1.0)):
        y = sign * (trunk_radius + roller_radius)
        rollers += f"""
    <body name="roller_{name}" pos="0 {y} 0">
      <joint name="slide_{name}" type="slide" axis="0 1 0"/>
      <joint name="spin_{name}" type="hinge" axis="0 0 1"/>
      <geom type="sphere" size="{roller_radius}" mass="60" friction="{friction} 0 0"
            solref="0.0005 1"/>
    </body>"""
    return f"""
<mujoco>
  <option timestep="{dt}" gravity="0 0 0" cone="elliptic" impratio="10"
          integrator="implicitfast"/>
  <worldbody>
    <body name="trunk">
      <joint name="feed" type="slide" axis="1 0 0"/>
      <geom type="box" size="{half_len} {trunk_radius} 0.2" mass="{trunk_mass}"
            friction="{friction} 0 0"/>
    </body>{rollers}
  </worldbody>
  <actuator>
    <velocity name="motor_left" joint="spin_left" kv="{servo}"/>
    <velocity name="motor_right" joint="spin_right" kv="{servo}"/>
    <motor name="clamp_left" joint="slide_left"/>
    <motor name="clamp_right" joint="slide_right"/>
  </actuator>
</mujoco>"""


def _mujoco_run(scene, cut_start_position, component, duration, dt, clamp):
    import mujoco

    trunk = scene.trunk
    friction = float(scene.adhesion(2.0 * float(trunk.radius_at(BRANCH["position"])), clamp))
    R = scene.roller_radius
    model = mujoco.MjModel.from_xml_string(_mujoco_xml(
        trunk.mass, R, friction, dt, float(trunk.radius_at(0.0)), TRUNK_LENGTH))
    data = mujoco.MjData(model)
    table = scene.table(0, component)
    trunk_body = model.body("trunk").id
    omega = FEED_SPEED / R
    # the left roller (at +y) turning counter-clockwise feeds the trunk towards +x
    data.ctrl[:] = [omega, -omega, -clamp, clamp]
    data.qvel[0] = FEED_SPEED  # start at the feed speed (headopt ramps; compare the cut)
    data.qvel[2], data.qvel[4] = omega, -omega
    max_steps = int(round(duration / dt))
    times, torque, force, speed = [], [], [], []
    x0 = cut_start_position
    severed_at = None
    t0 = time.perf_counter()
    for _ in range(max_steps):
        travelled = float(data.qpos[0])
        p = travelled - x0
        f = table.force(p) if 0.0 < p < table.axis_parallel else 0.0
        if p >= table.axis_parallel and severed_at is None:
            severed_at = data.time
        data.xfrc_applied[trunk_body, 0] = -f  # resists the feed (which runs to +x)
        mujoco.mj_step(model, data)
        times.append(data.time)
        force.append(f)
        torque.append(np.abs(data.actuator_force[:2]))
        speed.append(float(data.qvel[0]))
        if severed_at is not None and data.time > severed_at + 0.02:
            break
    if severed_at is None:
        raise RuntimeError("MuJoCo check case: the branch was not cut within the run time")
    wall = time.perf_counter() - t0
    return (np.array(times), np.array(torque), np.array(force), wall, friction,
            np.array(speed))


def run(quick: bool = False) -> list[dict]:
    """Run both engines on the check case and return bench records."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return [{"name": "MuJoCo peer (check case)", "value": None, "unit": "", "target": None,
                 "meets_target": None, "peer": "mujoco not installed (pip install mujoco)"}]
    from headopt.head.model import load_head
    from headopt.sim.core.scene import build_scene

    dt = 1e-3
    repeats = 1 if quick else 3
    walls_h, walls_m = [], []
    for _ in range(repeats):
        trunk, params, res, wall_h = _headopt_run(dt)
        walls_h.append(wall_h)
    if not res.ok:
        raise RuntimeError(f"headopt check case failed: {res.failure_reason}")
    ev = res.events[res.events.kind == "branch"].iloc[0]
    head = load_head(HEAD)
    knife_arm = next(a for a in head.knives if a.name == ev.subject)
    component = knife_arm.component
    ts = res.timeseries
    start_pos = float(np.interp(ev.start_s, ts.time_s, ts.trunk_position_m))
    scene = build_scene(head, trunk, feed_speed=FEED_SPEED, drive="ideal", params=params,
                        end_margin=0.1)
    sim_time = float(ts.time_s.iloc[-1])
    # MuJoCo starts at speed, so it reaches the branch after start_pos / v
    mj_duration = 3.0 * start_pos / FEED_SPEED + 0.5  # upper bound; stops 20 ms after the cut
    # headopt's rollers sit on arms: the motor reaction adds to the clamp during the cut
    # (it rose from ~21 kN to ~40 kN here). MuJoCo's rollers are on straight slides, so
    # they get the largest clamp headopt reached, with a 20 % margin, and neither slips.
    clamp_cols = [c for c in ts.columns if c.startswith("clamp_roller_")]
    mj_clamp = 1.2 * float(ts[clamp_cols].to_numpy().max())
    mj_dt = 1e-4  # MuJoCo's soft contacts need a finer step for a stiff servo
    for _ in range(repeats):
        t_m, tq_m, f_m, wall_m, friction, _ = _mujoco_run(scene, start_pos, component,
                                                          mj_duration, mj_dt, mj_clamp)
        walls_m.append(wall_m * sim_time / t_m[-1])  # per the same simulated time
    side = "left" if ev.subject.endswith("left") else "right"
    # align both traces on their cut start and compare over the cut window
    h_mask = (ts.time_s >= ev.start_s - 0.005) & (ts.time_s <= ev.end_s + 0.005)
    th = ts.time_s[h_mask].to_numpy() - ev.start_s
    tq_h = ts[f"torque_roller_{side}_Nm"][h_mask].to_numpy()
    cut_idx = np.flatnonzero(f_m > 0)
    t_start_m = t_m[cut_idx[0]]
    tq_m_i = np.interp(th, t_m - t_start_m, tq_m[:, 0 if side == "left" else 1])
    peak_h, peak_m = float(np.max(tq_h)), float(np.max(tq_m_i))
    rms = float(np.sqrt(np.mean((tq_h - tq_m_i) ** 2)) / max(peak_h, 1e-9))
    # torque impulse of the cut above each engine's pre-cut level (headopt's rollers also
    # push against the knives' friction on the stem, which the MuJoCo scene has not)
    pre_h = (ts.time_s >= ev.start_s - 0.012) & (ts.time_s < ev.start_s - 0.002)
    base_h = float(np.median(ts[f"torque_roller_{side}_Nm"][pre_h]))
    t_rel_m = t_m - t_start_m
    base_m = float(np.median(tq_m[(t_rel_m >= -0.012) & (t_rel_m < -0.002),
                                  0 if side == "left" else 1]))
    imp_h = float(np.trapezoid(tq_h - base_h, th))
    imp_m = float(np.trapezoid(tq_m_i - base_m, th))
    # closed form for a rigid drive at constant speed: each roller delivers half the cut's
    # force impulse at its contact radius, (energy / speed) * R / 2
    table = scene.table(0, component)
    imp_law = table.energy / FEED_SPEED * scene.roller_radius / 2.0
    wh, wm = statistics.median(walls_h), statistics.median(walls_m)
    peer = f"MuJoCo {mujoco.__version__}, same scene, c_adh {friction:.3f} as friction"
    return [
        {"name": "check case: headopt planar wall time", "value": wh, "unit": "s",
         "target": None, "meets_target": None, "peer": None, "repeats": repeats,
         "spread": (max(walls_h) - min(walls_h)) if repeats > 1 else None},
        {"name": "check case: MuJoCo wall time (same simulated time)", "value": wm, "unit": "s",
         "target": None, "meets_target": None, "peer": peer, "repeats": repeats},
        {"name": "check case: MuJoCo / headopt wall-time ratio", "value": wm / wh, "unit": "x",
         "target": None, "meets_target": None, "peer": peer},
        {"name": "check case: roller torque impulse over the cut, headopt / MuJoCo",
         "value": imp_h / imp_m, "unit": "-", "target": "within 0.9-1.1",
         "meets_target": bool(0.9 <= imp_h / imp_m <= 1.1), "peer": peer},
        {"name": "check case: torque impulse, headopt / closed form (E/v)(R/2)",
         "value": imp_h / imp_law, "unit": "-", "target": None, "meets_target": None,
         "peer": "cut energy from headopt.laws.delimbing.cut_energy"},
        {"name": "check case: torque impulse, MuJoCo / closed form (E/v)(R/2)",
         "value": imp_m / imp_law, "unit": "-", "target": None, "meets_target": None,
         "peer": peer},
        {"name": "check case: peak roller torque, headopt / MuJoCo", "value": peak_h / peak_m,
         "unit": "-", "target": None, "meets_target": None, "peer": peer},
        {"name": "check case: torque trace RMS difference / peak", "value": rms, "unit": "-",
         "target": None, "meets_target": None, "peer": peer},
    ]


if __name__ == "__main__":
    raise SystemExit(main(run, __doc__))
