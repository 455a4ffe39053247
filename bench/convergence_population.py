"""Convergence of the simulated KPIs in the time step on the stems harvesters process.

Eight as-harvested oaks of the reference population (studies/reference_delimbing.yaml:
oak preset, 48 stems from seed 20261213, sweep class 2-4, two branch levels, harvested and
bucked into logs; stem 33 among them) are fed by the reference head at 4 m/s with each
drive, in each model, at the default step, half of it and a quarter of it. Printed: for
each model, drive and KPI the largest relative change from the default step to the
quarter over the stems (and its stem), and whether each stem's cannot-process and
first-attack outcomes are the same at half and a quarter of the step.

With ``--table`` it also prints, per model, the markdown table of docs/simulator.md: each
stem and drive, each KPI at the three steps and the largest change, and the outcomes
(cannot process / first attack stalled, 1 or 0) at each step.

Run: ``python bench/convergence_population.py [--fidelity planar|reduced|both]
[--stems 33,0,1,...] [--steps 1e-3,5e-4,2.5e-4] [--drives ideal,hydraulic] [--table]``
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from headopt.head import load_head
from headopt.sim import Settings, simulate
from headopt.sim.names import DRIVES
from headopt.trees import generate_population
from headopt.trees.api import resolve_spec

KPIS = ("energy_per_metre_kJ_m", "time_per_metre_s_m", "mean_power_kW",
        "peak_roller_torque_Nm", "peak_power_kW")
OUTCOMES = ("cannot_process", "first_attack_stall")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fidelity", default="both")
    ap.add_argument("--stems", default="33,0,1,2,3,4,5,6")
    ap.add_argument("--steps", default="1e-3,5e-4,2.5e-4")
    ap.add_argument("--drives", default=",".join(DRIVES))
    ap.add_argument("--table", action="store_true")
    args = ap.parse_args()
    stems = [int(s) for s in args.stems.split(",")]
    steps = [float(s) for s in args.steps.split(",")]
    fidelities = ("reduced", "planar") if args.fidelity == "both" else (args.fidelity,)
    print(f"load average {os.getloadavg()[0]:.2f}; stems {stems}; steps {steps}")
    trees = generate_population("oak", 48, 20261213, sweep_class="2-4", levels=2,
                                harvest=resolve_spec("oak").harvest)
    head = load_head("kesla25rh_like")
    for fid in fidelities:
        rows = []
        for drive in args.drives.split(","):
            t0 = time.perf_counter()
            got = {dt: [simulate(head, trees[i], feed_speed=4.0, fidelity=fid, drive=drive,
                                 settings=Settings(dt=dt)) for i in stems] for dt in steps}
            wall = time.perf_counter() - t0
            coarse, half, fine = (got[dt] for dt in steps)
            failed = sum(not r.ok for dt in steps for r in got[dt])
            cells = []
            for k in KPIS:
                rel = [_change(c.kpis[k], f.kpis[k])
                       for c, f in zip(coarse, fine, strict=True) if c.ok and f.ok]
                rel = [x if not math.isnan(x) else 0.0 for x in rel]  # (the table says)
                j = int(np.argmax(rel)) if rel else -1
                cells.append(f"{k} {max(rel):.1%} (stem {stems[j]})" if rel else f"{k} -")
            same = {o: sum(h.kpis[o] == f.kpis[o] for h, f in zip(half, fine, strict=True)
                           if h.ok and f.ok) for o in OUTCOMES}
            shares = {o: [sum(r.kpis[o] for r in got[dt] if r.ok) for dt in steps]
                      for o in OUTCOMES}
            print(f"\n{fid} / {drive} ({wall:.0f} s, {failed} failed runs): largest change "
                  f"{steps[0] * 1e3:g} -> {steps[-1] * 1e3:g} ms over {len(stems)} stems")
            print("  " + "; ".join(cells))
            print("  outcomes the same at half and a quarter of the step: "
                  + ", ".join(f"{o} {same[o]}/{len(stems)}" for o in OUTCOMES)
                  + "; stems with each outcome per step: "
                  + ", ".join(f"{o} {shares[o]}" for o in OUTCOMES), flush=True)
            rows += [_row(stem, drive, [got[dt][j] for dt in steps])
                     for j, stem in enumerate(stems)]
        if args.table:
            print(f"\n{fid}, {' / '.join(f'{dt * 1e3:g}' for dt in steps)} ms:\n")
            print("| stem | drive | " + " | ".join(_HEAD[k] for k in KPIS)
                  + " | largest change | cannot process / first attack stalled |")
            print("| --- | --- |" + " --- |" * (len(KPIS) + 2))
            print("\n".join(rows), flush=True)


#: the table's column heads
_HEAD = {"energy_per_metre_kJ_m": "energy [kJ/m]", "time_per_metre_s_m": "time [s/m]",
         "mean_power_kW": "mean power [kW]", "peak_roller_torque_Nm": "peak torque [N·m]",
         "peak_power_kW": "peak power [kW]"}


def _row(stem: int, drive: str, runs) -> str:
    """One table row: each KPI at each step, the largest change, the outcomes."""
    if not all(r.ok for r in runs):
        return f"| {stem} | {drive} | failed run |" + " |" * (len(KPIS) + 1)
    cells = [" / ".join(f"{r.kpis[k]:.4g}" for r in runs) for k in KPIS]
    rel = {k: _change(runs[0].kpis[k], runs[-1].kpis[k]) for k in KPIS}
    known = [k for k in KPIS if not math.isnan(rel[k])]
    worst = max(known, key=rel.get)
    outcome = " / ".join(f"{int(r.kpis['cannot_process'])}{int(r.kpis['first_attack_stall'])}"
                         for r in runs)
    note = "".join(f"; {_HEAD[k].split(' [')[0]} 0 at a step" for k in KPIS if k not in known)
    return (f"| {stem} | {drive} | " + " | ".join(cells)
            + f" | {rel[worst]:.1%} ({_HEAD[worst].split(' [')[0]}){note} | {outcome} |")


def _change(coarse: float, fine: float) -> float:
    """|coarse - fine| / |fine|; NaN where one of them is 0 and the other not (a peak of
    no branch-contact window: every contact of the run fell in a start-up)."""
    if (coarse == 0.0) != (fine == 0.0):
        return math.nan
    return abs(coarse - fine) / max(abs(fine), 1e-12)


if __name__ == "__main__":
    main()
