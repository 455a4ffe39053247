"""Speed of the simulator against the targets of issues 5 and 16.

Run: ``python bench/bench_sim.py`` (``--quick`` for fewer repetitions;
``--old DIR`` a checkout of an older headopt, e.g. made by
``git worktree add /tmp/sim-old d0b800b``, to time each drive of both side by side in
this one run: each version in its own subprocess on the same machine, one after the
other; ``--drives-only`` for that table alone).

Scene: a 15 m crooked, tapered oak-like trunk with 40 branches (deterministic, seed 5;
built directly as a TrunkProfile so the run delimbs it whole; labelled synthetic), fed
at 4 m/s by the reference head with its 2500 N*m drive. Real-time factor = simulated
time / wall time of ``simulate`` (set-up included, after one warm-up run that fills the
caches of head files, parameter sets and law tables). The Chipmunk comparison steps the
same pymunk space (the grip law's: no contact shapes, the compiled loop applies the
contacts) with nothing in Python but the step call.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from _report import header, line, parser

from headopt.head import load_head
from headopt.sim import Settings, TrunkProfile, simulate
from headopt.sim.api import _parameter_set
from headopt.sim.core.scene import build_scene
from headopt.sim.planar.run import build_space, run_planar

#: the step of the speed targets (1 ms, the step they were set at); the planar model's
#: default step (0.25 ms) is timed apart
BENCH_DT = 1e-3


def bench_trunk(length: float = 15.0, n_branches: int = 40, seed: int = 5) -> TrunkProfile:
    """Synthetic crooked oak-like trunk: taper, two-wave sweep, branches 15-45 mm."""
    return TrunkProfile.synthetic_crooked(length, n_branches, seed)


def _median_wall(fn, repeats: int) -> tuple[float, list[float], object]:
    out = fn()  # warm-up
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), walls, out


def _rt(fidelity: str, trunk: TrunkProfile, repeats: int, dt: float | None = BENCH_DT):
    med, walls, res = _median_wall(
        lambda: simulate("kesla25rh_like", trunk, feed_speed=4.0, fidelity=fidelity, dt=dt),
        repeats)
    sim_t = res.kpis["delimbing_time_s"]
    return sim_t / med, [sim_t / w for w in walls], res


def _step_costs(trunk: TrunkProfile, repeats: int) -> tuple[float, float]:
    head = load_head("kesla25rh_like")
    scene = build_scene(head, trunk, feed_speed=4.0, drive="torque_limited",
                        params=_parameter_set("paper_reference"), end_margin=0.1)
    settings = Settings(dt=BENCH_DT)
    # full headopt step: run_planar's wall per step (samples included), set-up excluded
    fulls, bares = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        built = build_space(scene, settings, grip=True)  # the run's scene (grip law)
        t_build = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = run_planar(scene, settings, None, {})
        wall = time.perf_counter() - t0 - t_build  # run_planar builds its own space
        n = round(res.kpis["delimbing_time_s"] / settings.dt)
        fulls.append(wall / n)
        # bare: the same space, motors at the feed rate, nothing but the step call
        space = built["space"]
        for a in built["arms"]:
            if a.motor is not None:
                a.motor.rate = -a.side * 4.0 / scene.roller_radius
        t0 = time.perf_counter()
        for _ in range(n):
            space.step(settings.dt)
        bares.append((time.perf_counter() - t0) / n)
    return statistics.median(fulls), statistics.median(bares)


def _uq_like(n: int) -> dict:
    """Per-sample cost of the reduced model as the UQ layer uses it.

    Each sample generates its own oak (a new tree seed) and perturbs sigma_perp by
    +-20 %, so the cutting tables and the roller's c_adh table are rebuilt every sample
    (nothing cached). Tree generation (trees layer) is timed separately.
    """
    from headopt.trees import generate_tree

    head = load_head("kesla25rh_like")
    base = dict(_parameter_set("paper_reference"))
    rng = np.random.default_rng(11)
    t_tree, t_sim, sim_time = [], [], []
    for k in range(n + 1):
        t0 = time.perf_counter()
        tree = generate_tree("oak", 1000 + k, levels=2)
        t1 = time.perf_counter()
        params = dict(base)
        params["stress_perpendicular"] = base["stress_perpendicular"] * rng.uniform(0.8, 1.2)
        res = simulate(head, tree, feed_speed=4.0, fidelity="reduced", params=params)
        t2 = time.perf_counter()
        if k:  # the first one warms the imports
            t_tree.append(t1 - t0)
            t_sim.append(t2 - t1)
            sim_time.append(res.kpis["delimbing_time_s"])
    per_sim = statistics.median(t_sim)
    per_tree = statistics.median(t_tree)
    total = per_sim + per_tree
    return {"name": "reduced model per UQ sample (new oak, perturbed stresses): tree + simulate",
            "value": total * 1e3, "unit": "ms", "target": 24.0, "meets_target": total < 0.024,
            "repeats": n,
            "peer": f"simulate {per_sim * 1e3:.1f} ms + tree generation {per_tree * 1e3:.1f} ms "
                    f"(trees layer); median simulated time {statistics.median(sim_time):.2f} s"}


def run(quick: bool = False) -> list[dict]:
    reps = 3
    trunk = bench_trunk()
    reps_p = 5 if quick else 11  # a planar run is ~60 ms: a median of several
    rt_p, rts_p, res_p = _rt("planar", trunk, reps_p)
    reps_r = 30  # a reduced run is ~3 ms: many repetitions for a stable median
    rt_r, rts_r, res_r = _rt("reduced", trunk, reps_r)
    rt_d, rts_d, _ = _rt("planar", trunk, reps_p, dt=None)
    full, bare = _step_costs(trunk, reps)
    records = [
        {"name": "planar model, 15 m crooked oak, 40 branches, 4 m/s, 1 ms: real-time factor",
         "value": rt_p, "unit": "x", "target": 50.0, "meets_target": rt_p >= 50.0,
         "spread": [min(rts_p), max(rts_p)], "repeats": reps_p,
         "peer": f"simulated {res_p.kpis['delimbing_time_s']:.2f} s, "
                 f"{res_p.kpis['branches_uncut']:.0f} branches uncut"},
        {"name": "planar model, same case, at its default step (0.25 ms): real-time factor",
         "value": rt_d, "unit": "x", "target": None, "meets_target": None,
         "spread": [min(rts_d), max(rts_d)], "repeats": reps_p,
         "peer": f"{rt_p:.3g}x at 1 ms"},
        {"name": "reduced model, same case: real-time factor", "value": rt_r, "unit": "x",
         "target": 1000.0, "meets_target": rt_r >= 1000.0,
         "spread": [min(rts_r), max(rts_r)], "repeats": reps_r,
         "peer": f"planar model {rt_p:.3g}x on the same case"},
        {"name": "full headopt step / bare Chipmunk step of the same scene",
         "value": full / bare, "unit": "x", "target": 3.0, "meets_target": full / bare <= 3.0,
         "repeats": reps,
         "peer": f"bare pymunk step {bare * 1e6:.1f} us, full step {full * 1e6:.1f} us"},
    ]
    records.append(_uq_like(4 if quick else 12))
    lengths = [6.0, 10.0, 15.0] if quick else [6.0, 10.0, 15.0, 20.0]
    walls = []
    for length in lengths:
        tr = bench_trunk(length, int(round(40 * length / 15.0)))
        med, _, _ = _median_wall(lambda tr=tr: simulate("kesla25rh_like", tr, feed_speed=4.0,
                                                        dt=BENCH_DT), 1 if quick else 2)
        walls.append(med)
    records.append({"name": "planar wall time vs trunk length (branches ~ length)",
                    "value": walls[-1], "unit": "s", "target": None, "meets_target": True,
                    "peer": None, "series": {"x": lengths, "y": walls,
                                             "x_name": "trunk length [m]",
                                             "y_name": "wall time [s]"}})
    counts = [0, 20, 40] if quick else [0, 20, 40, 80]
    walls = []
    for nb in counts:
        tr = bench_trunk(15.0, nb)
        med, _, _ = _median_wall(lambda tr=tr: simulate("kesla25rh_like", tr, feed_speed=4.0,
                                                        dt=BENCH_DT), 1 if quick else 2)
        walls.append(med)
    records.append({"name": "planar wall time vs branch count (15 m)", "value": walls[-1],
                    "unit": "s", "target": None, "meets_target": True, "peer": None,
                    "series": {"x": counts, "y": walls, "x_name": "branches",
                               "y_name": "wall time [s]"}})
    return records


#: Times each drive of both fidelity levels in the interpreter it runs in (a subprocess
#: with the version under test on its path); prints one JSON object.
_DRIVE_TIMER = """
import json, statistics, sys, time
from headopt.sim import TrunkProfile, simulate
from headopt.sim.names import DRIVES
trunk = TrunkProfile.synthetic_crooked(15, 40, 5)
reps = {"planar": int(sys.argv[1]), "reduced": int(sys.argv[2])}
out = {}
for fidelity in ("planar", "reduced"):
    for drive in DRIVES:
        run = lambda: simulate("kesla25rh_like", trunk, feed_speed=4.0, fidelity=fidelity,
                               drive=drive, dt=1e-3)
        res = run()  # warm-up (compilation, caches)
        walls = []
        for _ in range(reps[fidelity]):
            t0 = time.perf_counter()
            res = run()
            walls.append(time.perf_counter() - t0)
        sim_t = res.kpis["delimbing_time_s"]
        out[f"{fidelity}/{drive}"] = {"rt": sim_t / statistics.median(walls),
                                      "sim_s": sim_t, "ok": bool(res.ok)}
print(json.dumps(out))
"""


def drive_speeds(src: str, reps_planar: int, reps_reduced: int) -> dict:
    """Real-time factor of each fidelity/drive of the headopt under ``src`` (its ``src/``)."""
    env = dict(os.environ, PYTHONPATH=os.path.join(src, "src"))
    done = subprocess.run([sys.executable, "-c", _DRIVE_TIMER, str(reps_planar),
                           str(reps_reduced)], env=env, capture_output=True, text=True,
                          check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def drives_side_by_side(old: str | None, quick: bool = False) -> list[dict]:
    """Each drive's real-time factor, this version and ``old`` (if given), one run."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    reps = (3, 10) if quick else (7, 30)
    new = drive_speeds(here, *reps)
    prev = drive_speeds(old, *reps) if old else {}
    records = []
    for key, rec in new.items():
        fidelity = key.split("/")[0]
        target = 50.0 if fidelity == "planar" else 1000.0
        was = prev.get(key)
        records.append({
            "name": f"{key}: real-time factor (15 m crooked oak, 40 branches, 4 m/s)",
            "value": rec["rt"], "unit": "x", "target": target,
            "meets_target": rec["ok"] and rec["rt"] >= target,
            "peer": (f"old {was['rt']:.4g}x" if was else "old: no such drive")
                    if old else None})
    return records


def main(argv: list[str] | None = None) -> int:
    """Each drive side by side (``--old``), then, unless ``--drives-only``, the figures."""
    cli = parser(__doc__)
    cli.add_argument("--old", metavar="DIR", help="a checkout of an older headopt to time "
                     "each drive of beside this one, in the same run")
    cli.add_argument("--drives-only", action="store_true",
                     help="only the real-time factor of each drive")
    args = cli.parse_args(argv)
    print(header("bench_sim", args.quick))
    recs = drives_side_by_side(args.old, quick=args.quick)
    if not args.drives_only:
        recs += run(quick=args.quick)
    for rec in recs:
        print(line(rec))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
