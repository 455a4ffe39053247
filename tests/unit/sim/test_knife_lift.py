"""A knife lifted off the stem (planar model): it cuts the branch where its edge is.

A branch whose peak cutting force exceeds what the rollers transmit stands the trunk, and
the cutting force's moment about the knife's pivot (30 mm outboard of the edge on the
reference head) opens the arm against its clamp. The edge then meets the branch that far
up its axis, its section shifted along the stem by lift·cot θ_b: the cut there leaves a
stub as long as the lift, and farther off the stem than the branch's diameter (and 5 cm)
the knife lets the branch pass uncut. Before, the edge went on cutting the branch at its
base wherever it was, each swing of the arm moving it along the stem, and whether a
stalled cut got through within the stall window changed with the step (as-harvested oak
33, ideal drive: no stall at 1 ms, first attack stalled at 0.5 and 0.25 ms).
"""

from __future__ import annotations

import functools

import pytest

from headopt.sim import Settings, simulate
from headopt.sim.api import as_trunk
from headopt.sim.core.cutting import off_stem

_off = off_stem.py_func


def test_off_the_stem_is_beyond_the_branch_diameter_and_five_centimetres():
    thin, thick = 0.02, 0.08  # the branches' diameters [m]
    assert not _off(-0.003, thin)  # pressed into the stem
    assert not _off(0.05, thin) and _off(0.0501, thin)
    assert not _off(0.08, thick) and _off(0.0801, thick)


@functools.cache
def _oak33():
    from headopt.trees import generate_population
    from headopt.trees.api import resolve_spec

    trees = generate_population("oak", 48, 20261213, sweep_class="2-4", levels=2,
                                harvest=resolve_spec("oak").harvest)
    return trees[33]


@functools.cache
def _run(drive: str, dt: float):
    return simulate("kesla25rh_like", _oak33(), feed_speed=4.0, drive=drive,
                    fidelity="planar", settings=Settings(dt=dt))


@pytest.mark.slow
@pytest.mark.parametrize("drive", ["ideal", "torque_limited", "hydraulic"])
def test_oak_33_has_the_same_outcome_at_half_and_a_quarter_of_the_step(drive):
    """Cannot process and first attack stalled are the same at half and a quarter of the
    planar model's default step, 0.125 and 0.0625 ms. (At 0.5 ms, twice the default, the
    hydraulic drive's first attack no longer stalls since the knife edges carry the rest
    of their load from the last step; it stalls at 0.25 ms and below.) The count of
    stalls is not asserted: with the hydraulic drive the second re-attack on branch 14
    (33 mm) gets through it at 0.1 ms and above and stalls at 29-30 mm of 33 at 0.08 ms
    and below, the rollers' capacity and the cut's force at a balance (docs/simulator.md,
    Convergence on populations)."""
    half, quarter = _run(drive, 1.25e-4), _run(drive, 6.25e-5)
    assert half.ok and quarter.ok
    for k in ("cannot_process", "first_attack_stall"):
        assert half.kpis[k] == quarter.kpis[k], k


@pytest.mark.slow
@pytest.mark.parametrize("dt", [5e-4, 2.5e-4])
def test_stubs_and_passed_branches_are_recorded_by_the_knife_lift(dt):
    """Ideal drive on oak 33: every branch is severed (its stub, the edge's lift as it cut
    through, within the branch's diameter and 5 cm), passed (its knife lifted beyond
    them) or left uncut; the count of the ones not severed is ``branches_uncut``."""
    res = _run("ideal", dt)
    ev = res.events
    trunk = as_trunk(_oak33()).held()  # the stem simulate() feeds
    severed = ev[ev["kind"] == "branch"]
    passed = ev[ev["kind"] == "branch_passed"]
    uncut = ev[ev["kind"] == "branch_uncut"]
    ids = [set(x["branch"].astype(int)) for x in (severed, passed, uncut)]
    assert not (ids[0] & ids[1]) and not (ids[0] & ids[2]) and not (ids[1] & ids[2])
    assert ids[0] | ids[1] | ids[2] == set(range(len(trunk.branches)))
    assert res.kpis["branches_uncut"] == len(ids[1]) + len(ids[2])
    assert len(passed) > 0  # the reference head's 4 kN knives do open on this stem
    for _, row in severed.iterrows():
        d = trunk.branches[int(row["branch"])].diameter
        stub = 0.0
        if "stub" in row["detail"]:
            stub = float(row["detail"].split("stub ")[1].split(" mm")[0]) * 1e-3
        assert 0.0 <= stub <= max(d, 0.05) + 1e-3
    for _, row in passed.iterrows():
        d = trunk.branches[int(row["branch"])].diameter
        lift = float(row["detail"].split("the knife ")[1].split(" mm")[0]) * 1e-3
        assert lift >= max(d, 0.05) - 1e-3
        assert row["end_s"] >= row["start_s"]
