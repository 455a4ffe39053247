"""Write ``planar_runs.json``: a regression fixture of the planar model's outputs.

This is NOT a measurement and NOT an independent reference: it records what
``headopt.sim`` produced with the planar model for a few cases (stall, operator policy,
slip, both heads, ideal and torque-limited drives, a 40-branch crooked trunk) so that a
change to the step loop can be checked to give the same runs. It was first written by
this script at commit ed2c4de, with the step loop still in Python; the numba-compiled
loop (headopt.sim.planar.kernel) reproduced it bit for bit on the same machine. It was
regenerated on branch gripdefault (issue #16), when the grip law's compliant roller and
knife-edge contact became the default (``Settings.roller_contact="grip"``) and the
over-centre detector stopped flagging arms on their opening stop: both change the runs
on purpose. Regenerated again when a cut re-entered on a compliant edge began to unload
over the edge's own elastic give (f / k_edge) instead of a fixed 1 mm (the oak seed 7
peak power then converges within 5 %). Regenerated again when knife arming,
the outline window, the slip count, the subframe dampers' books, the stall monitor and
the operator policy began to run at every step (not at each output sample) and the
peaks became the per-step peaks of the branch contacts with the start-up's apart: the
KPIs no longer depend on the output rate; and when the compliant roller and knife-edge
contacts began to push along the outline's local normal (taper and crook give it an
axial part) with their traction on its tangent. Regenerated again when a head's own
re-attack became the default stall policy (the ``stall`` case sets ``NO_REATTACK``) and a
harvested stem began to be fed as the head holds it (top and crown attached, ground
drag, braking to the log mark). Regenerated again when, with the grip law, the arms'
rotation stops became compliant (a one-sided spring and dashpot, ``Settings.
stop_stiffness``, instead of Chipmunk's rigid limit joint, which stopped an arm and the
speed-held roller on it within one step) and the cutting law began to be read mid-way
along the edge's travel over the step (second order in dt). Regenerated again when a
knife lifted off the stem began to cut the branch where its edge is (the branch's section
that far up its axis, a stub as long as the lift) and to let it pass uncut beyond the
branch's diameter and 5 cm; the planar model's default step became 0.25 ms, and the
cases here pass 1 ms, the step they were recorded at. Regenerated again when the knife
edges' backward Euler began to carry the rest of the load on the tip from the last step
(an edge held on the stem by its cylinder no longer settled softer by the step) and a
branch contact's window for the peaks began to extend by the hydraulic drive's loop time
constant past its severing. Regenerated again when the cutting law (and its re-entry in
the kerf) began to be read where the edge is after the step's motion, a whole step's
travel and change of lift ahead (Chipmunk moves the bodies before it applies the forces),
not half of it: the cuts' energy rose by up to 6 % at the 1 ms of these cases, the
``policy_planar`` stem cannot be processed at 1 ms since. Regenerated again when the
rollers' compliant contacts began to be read there too (their depth where the step's
motion takes the roller and the trunk, not where they were before it, and their dampers
at the rates at the end of the step) and the cutting law at the edge moved by the
bodies' velocities, its moment at the edge turned with the arm: at the 1 ms of these
cases energy per metre moved by up to 3 %, peaks by up to 3.6 %, and the crooked
trunks let a branch more or fewer pass. Regenerated again when the arms' compliant stops
began to be read at the rotation the step's motion reaches (the spring there, the dashpot
at the mean of the step's two rates, solved on the arm's inertia with the rest of its load
carried from the last step), not by the knife edges' backward Euler on the arm taken as a
free mass at the state before the step (an arm held on its stop settled deeper by 1 + (k
dt + c) dt / m, 3.4 at 1 ms for a knife arm, and one striking it went in a step late): in
``compare_runs.py`` 76 of the 552 parts of 15 planar runs moved, every reduced run
bit-identical; at the 1 ms of these cases energy per metre moved by up to 4.6 %, the
slip case's peaks by 6.6 %, and the crooked trunk let up to three branches more or fewer
pass (the re-attack trunk of ``compare_runs.py``, ``policy``, stalled once, not three
times). Regenerated again when a log fed to its mark began to end at the mark (its
distance, and the cuts it ends in, without the last step's overshoot beyond it, up to
v·dt): in ``compare_runs.py`` 24 of the 552 parts of 14 planar runs moved, every reduced
run bit-identical; here only the KPIs of the distance moved, in 5 of the 7 cases (mean
speed, energy and time per metre, by up to 0.27 %, the slip case). Regenerate it only
when a change of the results is intended::

    python tests/unit/sim/data/make_planar_fixture.py

Each time-series column is stored with the SHA-256 of its float64 bytes, its sum and
every ``STEP``-th value in full ``repr`` precision; KPIs, energy books and the event
table in full.
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / "planar_runs.json"
STEP = 17


def cases(fidelity: str = "planar"):
    """name -> zero-argument callable returning a SimulationResult of model ``fidelity``."""
    from headopt.head import load_head
    from headopt.sim import BranchSpec, StallPolicy, TrunkProfile, simulate
    from headopt.sim.result import NO_REATTACK

    head = load_head("kesla25rh_like")
    perp = np.pi / 2

    def one(d):
        return TrunkProfile.straight_cylinder(5.0, 0.3, branches=[BranchSpec(1.8, 1.0, d, perp)])

    def run(*args, **kwargs):
        return simulate(*args, fidelity=fidelity, **{"dt": 1e-3, **kwargs})

    two = TrunkProfile.straight_cylinder(6.0, 0.3, branches=[
        BranchSpec(1.8, 1.0, 0.02, perp), BranchSpec(2.6, -1.0, 0.03, np.pi / 3)])
    crooked = TrunkProfile.synthetic_crooked(15.0, 40, 5)  # bench/bench_sim.py's trunk
    return {
        "crooked_torque_limited": lambda: run("kesla25rh_like", crooked, feed_speed=4.0),
        "crooked_ideal": lambda: run("kesla25rh_like", crooked, feed_speed=4.0,
                                     drive="ideal"),
        "crooked_articulated": lambda: run("articulated", crooked, feed_speed=4.0),
        "stall": lambda: run(head, one(0.09), feed_speed=4.0, drive="torque_limited",
                             stall_policy=NO_REATTACK),
        "operator_policy": lambda: run(
            head, one(0.09), feed_speed=4.0, drive="torque_limited",
            stall_policy=StallPolicy(back_distance=0.2, max_attempts=2)),
        "slip": lambda: run(head.with_cylinder_pressure("roller", 4e6), one(0.04),
                            feed_speed=2.0, drive="ideal"),
        "two_branches": lambda: run(head, two, feed_speed=5.0, drive="ideal"),
    }


def _num(v):
    v = float(v)
    return None if math.isnan(v) else v


def record(res) -> dict:
    ts = res.timeseries
    cols = {}
    for c in ts.columns:
        a = np.ascontiguousarray(ts[c].to_numpy(dtype=np.float64))
        cols[c] = {"sha256": hashlib.sha256(a.tobytes()).hexdigest(), "sum": float(a.sum()),
                   "sample": [repr(float(x)) for x in a[::STEP]]}
    ev = res.events
    events = [{k: (_num(v) if isinstance(v, float | np.floating) else
                   (int(v) if isinstance(v, int | np.integer) else str(v)))
               for k, v in row.items()} for row in ev.to_dict("records")]
    return {"ok": bool(res.ok), "kpis": {k: _num(v) for k, v in res.kpis.items()},
            "energy": {k: _num(v) for k, v in res.energy.items()}, "rows": len(ts),
            "columns": cols, "events": events}


def _close(a, b, rel=1e-9, abs_=1e-9) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return math.isclose(a, b, rel_tol=rel, abs_tol=abs_)


def differences(ref: dict, new: dict) -> list[str]:
    """Where a run's record departs from the stored one (empty: the same run).

    Time series sums and samples, KPIs and event times to 1e-9 relative; the energy books,
    summed per chunk of records, to 1e-9 relative or 1e-6 J; everything else exactly.
    """
    if new["ok"] != ref["ok"] or new["rows"] != ref["rows"]:
        return [f"ok/rows {new['ok']}/{new['rows']} != {ref['ok']}/{ref['rows']}"]
    if list(new["columns"]) != list(ref["columns"]):
        return ["columns differ"]
    out = []
    for col, rc in ref["columns"].items():
        nc = new["columns"][col]
        got = [float(x) for x in nc["sample"]]
        want = [float(x) for x in rc["sample"]]
        if not _close(nc["sum"], rc["sum"]) or not np.allclose(got, want, rtol=1e-9,
                                                                 atol=1e-12, equal_nan=True):
            out.append(f"column {col}")
    out += [f"kpi {k}" for k, v in ref["kpis"].items() if not _close(new["kpis"][k], v)]
    out += [f"energy {k}" for k, v in ref["energy"].items()
            if not _close(new["energy"][k], v, rel=1e-9, abs_=1e-6)]
    if len(new["events"]) != len(ref["events"]):
        return [*out, f"{len(new['events'])} events != {len(ref['events'])}"]
    for e_new, e_ref in zip(new["events"], ref["events"], strict=True):
        for k, v in e_ref.items():
            same = (_close(e_new[k], v, abs_=1e-6) if isinstance(v, float) or v is None
                    else e_new[k] == v)
            if not same:
                out.append(f"event {e_ref}: {k}")
    return out


def write_fixture(path: Path, about: str, runs: dict) -> int:
    """Run every case of ``runs`` (name -> callable) and write their records to ``path``."""
    out = {"about": about.split("\n\n")[1].replace("\n", " "),
           "machine": f"{platform.system()} {platform.machine()}, numpy {np.__version__}",
           "runs": {name: record(run()) for name, run in runs.items()}}
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}")
    return 0


def main() -> int:
    return write_fixture(FIXTURE, __doc__, cases())


if __name__ == "__main__":
    sys.exit(main())
