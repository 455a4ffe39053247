"""Write ``reduced_runs.json``: a regression fixture of the reduced model's outputs.

This is NOT a measurement and NOT an independent reference: it records what the reduced
(one-axis) model of ``headopt.sim`` produced for the planar fixture's cases
(``make_planar_fixture.py``: stall, operator policy, slip, both heads, ideal and
torque-limited drives, a 40-branch crooked trunk), plus the hydraulic drive and a bucked
as-harvested oak, so that a change to the reduced loop can be checked to give the same
runs. It was first written at the commit that moved the simulator into rooms by model
(sim/reduced/), whose refactors changed no number (compare_runs.py); regenerated when the
hydraulic drive's motors got one oil supply (``crooked_hydraulic`` moved, the other runs
were bit-identical); regenerated when the stall monitor and the end checks began to run
at every step (not at each sample) and the peaks and slip fraction became per-step
values, the peaks those of the branch contacts with the start-up's apart: the KPIs no
longer depend on the output rate; regenerated when a head's own re-attack became the
default stall policy and a harvested stem began to be fed as the head holds it (top and
crown attached, ground drag, braking to the log mark: the bucked oak moved);
regenerated when the reduced loop's feed began to advance by the mid-step speed, the
cutting law and the grip spring to be read mid-step, a log's feed to end at its mark
and a branch contact's window to open where the knife met the branch (every run moved,
its KPIs by < 0.7 %, the start-up peaks by up to 3.6 %); regenerated when the reduced
model's knives began to lift off the stem (quasi-static: the clamp's hold by moment
balance, the planar model's pass rule) and its roller arms to self-energise by their
traction (every run moved: the crooked trunk's knives let 6 of its 40 branches pass, its
slip fraction fell from 8 % to 0; the stalled 90 mm branch's energy per metre fell from
58.4 to 11.6 kJ/m, the rollers no longer slipping against it; the 4 MPa "slip" case
stalls and cannot back off, its rollers' grip pushing back, c_adh·N0 / (1 + c_adh·k),
below the knives' friction; every run gained the stub KPIs); and when a feed braking
to a log mark began to follow a curve at 0.9 of the drive's slew rate, which the slewed
command catches up with (the bucked oak moved: delimbing time +3.4 %, time per metre
+1.4 %, mean power -3.6 %, energy per metre -0.3 %; the other runs feed to no mark);
and when the grip's traction began to be read at the mid-step slip rate (the implicit
mid-point rule) and a cut carried over a bucking stop to keep its knife's lift (every run
moved: ``two_branches``' peak torque and power -5.2 %, 3,633 -> 3,443 N·m, the value at
0.125 ms being 3,413; the crooked ideal run's slip fraction 0.0216 -> 0.0204; the others'
KPIs by < 1 %); and when a back-off that cannot move the stem back began to end after its
own stall window (the 4 MPa "slip" case: its back-offs end and the head attacks again
until its attempts are spent, instead of backing off to the time limit; the other runs
are bit-identical); and when a lifted knife's quasi-static lift began to be followed
through stations 0.5 mm apart in the feed where the step's end would close it or a pass
lies within the step (``crooked_hydraulic``'s energy per metre and mean power +0.15 %,
``bucked_oak_seed_33``'s +0.16 % and its peak power -0.02 %, its cut branches' energies
and peaks at 1 ms nearer their values at 0.25 ms; the crooked trunk's passed branches
33, 37 and 39 are let pass 1 mm deeper, p = 13, 13 and 11 mm as at 0.25 ms, in
``crooked_torque_limited``, ``crooked_ideal`` and ``crooked_articulated`` (their other
numbers within 1e-11), two of them in ``crooked_hydraulic``; the other runs are
bit-identical).
Regenerate it only when a change of the results is intended::

    python tests/unit/sim/data/make_reduced_fixture.py

Stored as the planar fixture is (its ``record``): each time-series column by the SHA-256
of its float64 bytes, its sum and every 17th value in full precision; KPIs, energy books
and the event table in full.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / "reduced_runs.json"


def _planar_fixture():
    spec = importlib.util.spec_from_file_location("make_planar_fixture",
                                                  HERE / "make_planar_fixture.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


PLANAR = _planar_fixture()
record = PLANAR.record


def cases():
    """name -> zero-argument callable returning a reduced-model SimulationResult."""
    from headopt.sim import TrunkProfile, simulate
    from headopt.trees import generate_tree

    out = PLANAR.cases(fidelity="reduced")
    crooked = TrunkProfile.synthetic_crooked(15.0, 40, 5)
    out["crooked_hydraulic"] = lambda: simulate("kesla25rh_like", crooked, feed_speed=4.0,
                                                fidelity="reduced", drive="hydraulic", dt=1e-3)
    oak = generate_tree("oak", seed=33, levels=2).as_harvested()
    out["bucked_oak_seed_33"] = lambda: simulate("kesla25rh_like", oak, feed_speed=4.0,
                                            fidelity="reduced", dt=1e-3)
    return out


def main() -> int:
    return PLANAR.write_fixture(FIXTURE, __doc__, cases())


if __name__ == "__main__":
    sys.exit(main())
