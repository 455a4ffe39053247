"""Peaks that belong to the head (issue #16): the KPIs converge in the time step.

For every drive and both fidelity levels, peak roller torque, peak power, mean power and
energy per metre change by less than 5 % from the model's default step to a quarter of it
(reduced: 1 -> 0.25 ms; planar: 0.25 -> 0.0625 ms, its default since a knife lifted off
the stem cuts the branch where its edge is, on bucked stems not converged at 1 ms), on the
benchmark trunk (``TrunkProfile.synthetic_crooked(15, 40, 5)``), on the reference case
(the paper_standard trunk) and on the crooked v1 oak of the issue
(``generate_tree("oak", seed=7, levels=2)``). With rigid contacts and an infinitely
stiff speed loop these peaks were impulse / dt (8.3 kN·m at 1 ms against 20.8 kN·m at
0.25 ms on the benchmark trunk, ideal drive).

Run as a script it prints the convergence table of ``docs/simulator.md``::

    PYTHONPATH=src python tests/unit/sim/test_convergence.py
"""

from __future__ import annotations

import functools
import sys

import pytest

from headopt.head import load_head
from headopt.sim import Settings, TrunkProfile, simulate
from headopt.sim.names import DRIVES
from headopt.trees import generate_tree, paper_standard_trunk

#: The issue's bound on the change between the two steps.
BOUND = 0.05
#: each model's default step and a quarter of it
STEPS = {"reduced": (1e-3, 2.5e-4), "planar": (2.5e-4, 6.25e-5)}
KPIS = ("peak_roller_torque_Nm", "peak_power_kW", "mean_power_kW", "energy_per_metre_kJ_m")
CASES = ("benchmark", "paper_standard", "oak_seed7")
FIDELITIES = ("reduced", "planar")
FEED_SPEED = 4.0


@functools.cache
def _trunk(case: str):
    if case == "benchmark":
        return TrunkProfile.synthetic_crooked(15, 40, 5)
    if case == "paper_standard":
        return paper_standard_trunk()
    return generate_tree("oak", seed=7, levels=2)


@functools.cache
def _head():
    return load_head("kesla25rh_like")


@functools.cache
def _run(case: str, fidelity: str, drive: str, dt: float):
    return simulate(_head(), _trunk(case), feed_speed=FEED_SPEED, fidelity=fidelity,
                    drive=drive, settings=Settings(dt=dt))


def changes(case: str, fidelity: str, drive: str) -> tuple[dict, dict, dict]:
    """KPIs at both steps and their relative change |k(dt) − k(dt / 4)| / |k(dt / 4)|."""
    coarse, fine = (_run(case, fidelity, drive, dt) for dt in STEPS[fidelity])
    for res in (coarse, fine):
        assert res.ok, res.failure_reason
    rel = {k: abs(coarse.kpis[k] - fine.kpis[k]) / max(abs(fine.kpis[k]), 1e-12)
           for k in KPIS}
    return coarse.kpis, fine.kpis, rel


#: Known open: the parallel oil supply's peaks on paper_standard (planar) move from 1 to
#: 0.25 ms: the branch contacts' peak torque and power 21 % and 19 % (1,435 -> 1,187 N·m,
#: 61.7 -> 52.0 kW; docs/simulator.md, Drives). The ideal drive's branch-contact peak on
#: the whole generated oak (planar), 3,808 -> 4,279 N·m before, converges since the arms'
#: stops are compliant and the cutting law is read mid-way along the edge's travel
#: (3,871 -> 3,729 N·m, peak power 153.6 -> 146.5 kW: 4.8 %).
#: From the planar default 0.25 ms to 0.0625 ms they move 12 % and 9 % (1,177 -> 1,049 N·m,
#: 51.4 -> 46.6 kW). Where the steps part: at 0.345 s the stem's sideways drift drives it
#: into the lower right knife (clamp 57.0 / 63.0 kN at 0.25 / 0.0625 ms, 4.2 kN with the
#: ideal drive), an impact that converges at first order; after it the runs' branch
#: contacts differ (docs/simulator.md, Drives). The peak is the first step of branch
#: 12's window (1.789 s), where the torque carried in from before it is larger than
#: anything in the window (1,187 / 1,041 / 1,081 N·m in the 10 ms before, at 0.25 /
#: 0.125 / 0.0625 ms; bench/peak_windows.py); a second-order stop and edge update left
#: it unconverged (883 / 983 / 1,052 N·m) and blew the case up at 1 ms. Since the knife
#: edges carry the rest of their load from the last step and the hydraulic drive's windows
#: extend by its loop time constant past a cut, the peak is 1,298 / 1,233 / 1,199 N·m and
#: 59.5 / 56.9 / 55.5 kW at 0.25 / 0.125 / 0.0625 ms (8.2 % and 7.2 %; mean power and
#: energy 2.2 %): the first step of the window that opens at 0.438 s, where the torque
#: carried in (1,397 / 1,340 / 1,311 N·m in the 10 ms before it) is the response to the
#: 0.345 s impact, still first order in the step.
#: Since the arms' stops are read at the rotation the step's motion reaches, 1,174 / 872 /
#: 848 / 843 N·m and 54.6 / 40.5 / 39.6 / 39.4 kW at 0.25 / 0.125 / 0.0625 / 0.03125 ms
#: (38 % from 0.25 to 0.0625 ms; mean power 19.04 / 18.80 / 18.80 / 18.80 kW, 1.3 %).
#: Up to 1.3 s the runs stay close (the stem's sideways position within 1.8 / 0.34 mm of
#: the 0.03125 ms run's at 0.25 / 0.125 ms; the 0.345 s impact converges, the lower right
#: knife's clamp peaking at 65.7 / 65.4 / 65.3 / 65.3 kN), and the 0.25 ms run falls on the
#: other side of two thresholds. (1) The start-up ends where the trunk first reaches 99 % of the
#: feed speed (3.96 m/s): the speed's maximum after the impact, at 0.443 s, where the upper
#: right knife strikes its opening stop (0.4390 / 0.4380 / 0.4379 / 0.4378 s), is 3.968 /
#: 3.957 / 3.954 / 3.954 m/s, so only at 0.25 ms does the start-up end there (0.440 s;
#: 0.487 s at the finer steps), and the tail of branch 1's window to 0.447 s, where the
#: circuit carries 1,174 N·m in from its response to the impact, counts as a branch
#: contact. (2) Without it the 0.25 ms peak is 1,043 N·m (at the finer steps 872 / 848 / 843,
#: the peak itself): the first step of branch 12's window (1.788 s), on the falling flank of
#: the response to the upper left knife striking its opening stop at 1.704 s at 0.25 ms and
#: 1.686 / 1.685 / 1.684 s at the finer steps. The runs part between 1.3 and 1.6 s (the
#: lower right knife is on its stop at 1.32-1.36 s at the finer steps, not at 0.25 ms; the
#: stem's sideways position at 1.6 s is 6.2 / 1.2 mm off the 0.03125 ms run's at 0.25 /
#: 0.125 ms), and at 0.25 ms branch 11 meets the upper right knife on its opening stop 50 mm
#: off the stem (passed at p = 2 mm, 1.664 s) instead of being cut by the lower right knife
#: at 1.908 s (bench/peak_windows.py; the arms' stops from the loop's stop torques).
#: Tried, not kept: the knife edges' crushing contact read at the depth the step's motion
#: reaches with the stops' central dashpot (``_stop_force``) halves the 0.25 ms run's
#: differences (the speed's maximum 3.963 m/s, the upper left knife's strike at 1.691 s,
#: branch 11 cut by the lower knife) but leaves 1,154 / 862 / 847 / 840 N·m (925 N·m at
#: 0.25 ms without the start-up's tail); the valve's command at mid-step, the meter-out
#: orifice at the implicit midpoint and 10-30 solver iterations leave the peaks as they are.
#: The hydraulic drive's peaks on the v1 oak (planar) scatter with the step, in no order:
#: the peak is the drive's recovery after a knife rides off branches 48 and 49, and how
#: deep a knife gets before it rides off a branch (the lift's balance) moves with the
#: step (branch 48: p = 25 / 16 of 38 mm at 0.25 / 0.0625 ms). Peak torque 1,241 / 1,190
#: / 1,108 / 1,173 N·m at 0.5 / 0.25 / 0.125 / 0.0625 ms with the cutting law read half a
#: step's travel ahead (1.5 % from 0.25 to 0.0625 ms, 7 % to 0.125 ms), 1,197 / 1,252 /
#: 1,167 / 1,129 / 1,184 N·m at 0.5 / 0.25 / 0.125 / 0.0625 / 0.03125 ms since it is read
#: where the edge is after the step's motion (10.9 % from 0.25 to 0.0625 ms, 5.7 % to
#: 0.03125 ms; mean power and energy 1.5 %). Since the arms' stops are read at the
#: rotation the step's motion reaches (the knife arms' opening stops, which an arm riding
#: off a branch strikes, went in a step late before) it converges: 1,153 / 1,134 N·m at
#: 0.25 / 0.0625 ms (1.7 %).
_OPEN = {("planar", "hydraulic", "paper_standard"): "one supply's peaks"}


@pytest.mark.slow
@pytest.mark.parametrize("fidelity,drive,case", [
    pytest.param(f, d, c, marks=pytest.mark.xfail(strict=True, reason=_OPEN[f, d, c]))
    if (f, d, c) in _OPEN else (f, d, c)
    for f in FIDELITIES for d in DRIVES for c in CASES])
def test_kpis_converge_in_the_time_step(fidelity, drive, case):
    coarse, fine, rel = changes(case, fidelity, drive)
    # the runs do something: power and torque are those of a head feeding a stem
    assert fine["peak_roller_torque_Nm"] > 100.0 and fine["mean_power_kW"] > 1.0
    bad = {k: f"{coarse[k]:.4g} -> {fine[k]:.4g} ({rel[k]:.1%})" for k in KPIS
           if not rel[k] < BOUND}
    assert not bad, f"{fidelity}/{drive}/{case}: changes >= {BOUND:.0%}: {bad}"


def table() -> str:
    """The convergence table (markdown) over every case, fidelity and drive."""
    rows = ["| case | fidelity | drive | peak torque [N·m] dt / dt/4 | "
            "peak power [kW] | mean power [kW] | energy [kJ/m] | largest change |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for case in CASES:
        for fidelity in FIDELITIES:
            for drive in DRIVES:
                try:
                    coarse, fine, rel = changes(case, fidelity, drive)
                except AssertionError as exc:
                    rows.append(f"| {case} | {fidelity} | {drive} | failed: {exc} | | | | |")
                    continue
                cells = [f"{coarse[k]:.4g} / {fine[k]:.4g}" for k in KPIS]
                worst = max(KPIS, key=rel.get)
                rows.append(f"| {case} | {fidelity} | {drive} | " + " | ".join(cells)
                            + f" | {rel[worst]:.2%} ({worst}) |")
    return "\n".join(rows)


if __name__ == "__main__":
    fidelities = sys.argv[1:] or FIDELITIES
    FIDELITIES = tuple(fidelities)
    print(table())
