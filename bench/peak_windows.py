"""Where a run's branch-contact peak torque lies in its window, at several steps.

The peak KPIs (:class:`headopt.sim.result.RunPeaks`) are the largest per-step value over
the steps of the branch-contact windows after the start-up (a knife in a branch, and the
feed's response after it, ``tail_steps``). This prints, for each step, the peak torque
KPI, the window that holds it (times in its log's own clock, from 0 at each restart),
whether the peak is at the window's first or last step (on a flank the window cuts) or
inside it, and the largest torque within 10 ms either side of the window (outside it).
It records the per-step torque and masks by wrapping the planar recorder's peak and
start-up reductions (the reduction itself is unchanged).

Run: ``PYTHONPATH=src python bench/peak_windows.py --stem 4 --drive hydraulic
[--steps 2.5e-4,1.25e-4,6.25e-5]`` (``--stem paper_standard`` for that trunk).
"""

from __future__ import annotations

import argparse

import numpy as np

import headopt.sim.planar.books as books
from headopt.head import load_head
from headopt.sim import Settings, simulate
from headopt.trees import generate_population, paper_standard_trunk
from headopt.trees.api import resolve_spec


def _record(store: dict) -> None:
    """Wrap the recorder's reductions to keep every step's torque, window and start-up."""
    peaks, startup = books.StepRecorder._peaks, books.StepRecorder._startup

    def _peaks(self, m, steps, torque, power):
        k0 = int(self.state[0]["step"]) - m
        store["t"].append((k0 + np.arange(m)) * self.dt)
        store["torque"].append(np.array(torque[:m]))
        store["contact"].append(self.contact[:m].copy())
        return peaks(self, m, steps, torque, power)

    def _startup(self, m, k0, steps):
        mask = startup(self, m, k0, steps)
        store["startup"].append(mask.copy())
        return mask

    books.StepRecorder._peaks, books.StepRecorder._startup = _peaks, _startup


def _windows(mask: np.ndarray) -> list[tuple[int, int]]:
    """First and last index of each run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    return list(zip(edges[::2], edges[1::2] - 1, strict=True))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--stem", default="4")
    ap.add_argument("--drive", default="hydraulic")
    ap.add_argument("--steps", default="2.5e-4,1.25e-4,6.25e-5")
    args = ap.parse_args()
    if args.stem == "paper_standard":
        trunk = paper_standard_trunk()
    else:
        trunk = generate_population("oak", 48, 20261213, sweep_class="2-4", levels=2,
                                    harvest=resolve_spec("oak").harvest)[int(args.stem)]
    head = load_head("kesla25rh_like")
    store: dict[str, list] = {}
    _record(store)
    for dt in (float(s) for s in args.steps.split(",")):
        for key in ("t", "torque", "contact", "startup"):
            store[key] = []
        res = simulate(head, trunk, feed_speed=4.0, fidelity="planar", drive=args.drive,
                       settings=Settings(dt=dt))
        t, tq = np.concatenate(store["t"]), np.concatenate(store["torque"])
        live = np.concatenate(store["contact"]) & ~np.concatenate(store["startup"])
        kpi = res.kpis["peak_roller_torque_Nm"]
        print(f"dt {dt:.4g} s: peak torque {kpi:.1f} N·m")
        for a, b in _windows(live):
            j = a + int(np.argmax(tq[a:b + 1]))
            if abs(tq[j] - kpi) > 1e-6 * max(kpi, 1.0):
                continue
            where = "first step" if j == a else "last step" if j == b else "inside"
            n = int(round(0.01 / dt))
            before = tq[max(a - n, 0):a].max(initial=0.0)
            after = tq[b + 1:b + 1 + n].max(initial=0.0)
            print(f"  window {t[a]:.4f}-{t[b]:.4f} s (log clock), peak at {t[j]:.4f} s "
                  f"({where}); outside it within 10 ms: {before:.0f} before, "
                  f"{after:.0f} after")


if __name__ == "__main__":
    main()
