"""Does the robust study's verdict hold with a stronger knife clamp?

The robust study's optimum (read from a report's ``summary.json``: the ``robust_ending``
design) and, with ``--reference``, the reference design, run on the study's 128 held-out
as-harvested oaks (seed study seed + 7919, wood drawn per stem with seed + 1, the
verification's draws) in the planar model at 0.25 ms, with the knife cylinders' pressure
``knife_clamp_pressure`` set to each value given (the head's is an assumption, 16 MPa on
``kesla25rh_like``). Printed per pressure: the stems the head cannot process, the
one-sided 95 % Clopper-Pearson upper bound of that share, the branches left uncut per
stem, the cuts carried over a bucking stop (a knife in the branch when its log reached
the mark: how many, how many of them with the branch's far edge behind where the edge
was, on the stem surface, which only a lifted knife's cut can be, and how many of those
were then cut through), and the branches the knives of a log went over without a cut
(``branch_uncut`` rows "gone over by the knives": a knife off the stem over them, left
behind at the stop).
Run from the repository root after ``headopt run studies/robust.yaml --reports-dir DIR``:

    python bench/robust_knife_clamp.py DIR/robust/summary.json --mpa 16 24 32
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

from headopt.opt import load_design_problem
from headopt.opt.simrun import TreeSet, simulate_one
from headopt.opt.verify import _wood_draws
from headopt.uq.intervals import clopper_pearson_upper

#: the robust study's root seed, its verification's offset and its trees
STUDY_SEED, HELD_OUT, TREES = 20261213, 7919, 128


def _one(problem, design, trunk, wood):
    res = simulate_one(problem, design, trunk, fidelity="planar", dt=2.5e-4, wood=wood)
    ev = res.events
    gone = carried = behind = finished = 0
    if len(ev):
        detail = ev["detail"].fillna("").astype(str)
        gone = int(((ev["kind"] == "branch_uncut") & detail.str.contains("gone over")).sum())
        cut = set(ev.loc[ev["kind"] == "branch", "branch"].astype(int))
        for log in res.meta.get("logs", []):
            for c in log.get("carried_cuts", ()):
                carried += 1
                b = trunk.branches[c["branch"]]
                # the edge past the far edge of the branch's section at the stem surface,
                # inside it only by its lift: p + g cot θ_b >= Φ// (= 2 (upper - centre))
                if c["p_m"] + c["lift_m"] / math.tan(b.insertion_angle) >= \
                        2.0 * (b.upper_end - b.position):
                    behind += 1
                    finished += c["branch"] in cut
    return (res.kpis["cannot_process"], res.kpis["branches_uncut"], gone, carried, behind,
            finished)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("summary", type=Path, help="the robust report's summary.json")
    parser.add_argument("--mpa", type=float, nargs="+", default=[16.0, 32.0],
                        help="knife cylinders' pressures [MPa]")
    parser.add_argument("--reference", action="store_true", help="run the reference too")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    summary = json.loads(args.summary.read_text())
    problem = load_design_problem("harvester_head_sized")
    designs = {"optimum": summary["robust_ending"]["design"]}
    if args.reference:
        designs["reference"] = problem.reference_design()
    seed = STUDY_SEED + HELD_OUT
    trunks = TreeSet("oak", TREES, seed).trunks()
    draws, _ = _wood_draws(problem, TREES, seed + 1, "calibrated_oak")
    woods = [{k: float(v[i]) for k, v in draws.items()} for i in range(TREES)]
    for mpa in args.mpa:
        for name, d in designs.items():
            t0 = time.perf_counter()
            design = dict(d, knife_clamp_pressure=mpa * 1e6)
            rows = np.array(Parallel(n_jobs=args.workers)(
                delayed(_one)(problem, design, trunks[i], woods[i]) for i in range(TREES)))
            k = int(rows[:, 0].sum())
            print(f"{name}, knife clamp {mpa:g} MPa: cannot process {k} of {TREES} "
                  f"(stems {np.flatnonzero(rows[:, 0] > 0.5).tolist()}), upper bound "
                  f"{clopper_pearson_upper(k, TREES):.4f}; uncut {rows[:, 1].mean():.2f} "
                  f"per stem; cuts carried over a stop {int(rows[:, 3].sum())}, "
                  f"{int(rows[:, 4].sum())} of them behind the edge on the stem, "
                  f"{int(rows[:, 5].sum())} of those cut through; "
                  f"{int(rows[:, 2].sum())} gone over uncut; "
                  f"{time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()
