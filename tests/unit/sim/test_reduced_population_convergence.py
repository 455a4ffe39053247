"""The reduced model converges in the time step on the bucked stems of the reference oaks.

As-harvested oaks of the reference population (``studies/reference_delimbing.yaml``: oak
preset, 48 stems of seed 20261213, sweep class 2-4, two branch levels, bucked into
logs), the reference head at 4 m/s, the reduced model at 1 / 0.5 / 0.25 ms. The rows
here are those that did not converge before these changes of the step loop
(docs/simulator.md, "Convergence on populations"):

* the feed advanced by the step's end speed while the grip spring and the books used
  the mid-step speed: a trunk decelerating in a cut stopped short by dt/2 of its speed
  (1.8 mm at 1 ms from 3.7 m/s), which decided whether it stalled just before a
  branch's force fell off (stem 33, ideal drive: stalled at p = 41 of 44 mm at 1 and
  0.5 ms, cut through at 0.25 ms and below; stem 5: cannot process at 1 ms only);
* a log's feed ended at the first step end past its mark, so each log overshot by up to
  V·dt (1-3 mm at 1 ms on the hydraulic drive) and the later cross-cuts and the knife's
  distance to the branch at each restart moved with the step (stem 4, hydraulic: a
  first-attack stall at 1 ms only; stem 1: peak power 21.5 %, time 6.6 %);
* a branch contact's window opened at its first whole step, after the step in which the
  knife met the branch: on a steeply falling power that moved the peak by the slope
  times up to two steps (stem 4, hydraulic: peak power 71.1 / 75.9 / 75.8 kW);
* the cutting law and the grip springs were read at the step's start (the law is now
  read at X + V·dt/2, each spring half a step on: read at the start, the spring gained
  (ω·dt)²/2 of its energy per step);
* the grip's damping was read at the step's start slip rate (now the traction is the
  implicit mid-point rule's, spring and damping at the mid-step slip rate): where a cut's
  force falls off as it is cut through, the trunk's speed changes within a step and the
  damping lagged it by half a step (stem 1, ideal drive: the peak power at the end of
  branch 6's cut 164.8 / 157.0 / 152.9 kW, now 154.4 / 153.0 / 152.5 kW);
* a knife lifted off the stem was read once a step, its quasi-static lift a function of
  the feed: on stem 33 with the hydraulic drive the balance the upper right knife rode on
  over branch 12 (18 mm) reached the pass lift at 213.7 mm of the log's feed and vanished
  ~2.5 mm later, and the 1 ms step (3.6 mm of feed there) jumped the window, closed the
  knife onto the stem and cut the branch through, where 0.5 ms and below let it pass
  (cannot process at 1 ms only, 12.1 % in time per metre, 26.6 % in peak power); the
  lift's path is now followed through stations 0.5 mm apart in the feed where a step could
  jump such a window.

Since the knives lift off the stem, stem 33's branch 9 (ideal drive; before, a
near-tangency of a stall at p = 41 of 44 mm) is let pass at p = 8 mm at every step, the
trunk's slowest speed through it 3.09 / 3.09 / 3.08 m/s at 1 / 0.5 / 0.25 ms. One row is a
near-tangency of a re-attack, not an error of the step, and is not asserted here
(docs/simulator.md, "Convergence on populations"): stem 2 with the 2,500 N·m drive from
0.5 ms (its second attack on branch 8 stalls at 0.125 ms with the cut's force within
0.05 % of what lifts the knife off the branch).
"""

from __future__ import annotations

import functools

import pytest

from headopt.head import load_head
from headopt.sim import Settings, simulate
from headopt.trees import generate_population
from headopt.trees.api import resolve_spec

#: the issue's bound on the change from the default step to a quarter of it
BOUND = 0.05
STEPS = (1e-3, 5e-4, 2.5e-4)
KPIS = ("energy_per_metre_kJ_m", "time_per_metre_s_m", "mean_power_kW",
        "peak_roller_torque_Nm", "peak_power_kW")
OUTCOMES = ("cannot_process", "first_attack_stall")
#: (stem, drive) of the rows that moved by more than the bound before
ROWS = ((33, "ideal"), (5, "ideal"), (5, "torque_limited"), (1, "hydraulic"),
        (4, "hydraulic"), (1, "ideal"), (33, "hydraulic"))


@functools.cache
def _stems():
    return generate_population("oak", 48, 20261213, sweep_class="2-4", levels=2,
                               harvest=resolve_spec("oak").harvest)


@functools.cache
def _run(stem: int, drive: str, dt: float):
    res = simulate(load_head("kesla25rh_like"), _stems()[stem], feed_speed=4.0,
                   fidelity="reduced", drive=drive, settings=Settings(dt=dt))
    assert res.ok, res.failure_reason
    return res


@pytest.mark.parametrize("stem,drive", ROWS)
def test_reduced_kpis_and_outcomes_converge_on_a_bucked_oak(stem, drive):
    runs = [_run(stem, drive, dt) for dt in STEPS]
    outcomes = [tuple(r.kpis[o] for o in OUTCOMES) for r in runs]
    assert len(set(outcomes)) == 1, f"stem {stem}/{drive}: outcomes {outcomes} at {STEPS}"
    coarse, fine = runs[0].kpis, runs[-1].kpis
    assert fine["peak_roller_torque_Nm"] > 100.0 and fine["mean_power_kW"] > 1.0
    bad = {k: f"{coarse[k]:.4g} -> {fine[k]:.4g}" for k in KPIS
           if not abs(coarse[k] - fine[k]) < BOUND * abs(fine[k])}
    assert not bad, f"stem {stem}/{drive}: changes >= {BOUND:.0%} from 1 to 0.25 ms: {bad}"


def test_the_knives_cut_and_let_pass_the_same_branches_at_every_step():
    """Stem 33, ideal drive: its knives lift off the stem and let the same branches pass
    (and cut the same ones) at every step, and no branch stalls the head (before the
    knife lift it stalled on branch 11 at every step, and on branch 9 at 1 ms before the
    mid-step feed)."""
    seen = []
    for dt in STEPS:
        ev = _run(33, "ideal", dt).events
        assert not (ev.kind == "stall").any()
        seen.append((sorted(ev.branch[ev.kind == "branch_passed"].astype(int)),
                     sorted(ev.branch[ev.kind == "branch"].astype(int))))
    assert all(x == seen[0] for x in seen), seen
    assert len(seen[0][0]) >= 5  # the reference head's knives do let branches pass


@pytest.mark.parametrize("dt", STEPS)
def test_each_log_is_fed_to_its_mark_whatever_the_step(dt):
    """Every log but the last ends at its mark, not past it by up to V·dt."""
    res = _run(4, "hydraulic", dt)
    logs = res.meta["logs"]
    length = float(res.meta["log_length_m"])
    fed = [lg["fed_m"] for lg in logs[:-1] if lg.get("end_reason") == "delimbed"]
    assert len(fed) >= 5
    for f in fed:
        assert f == pytest.approx(length, abs=1e-9)


def test_a_knife_riding_to_the_pass_lets_the_branch_pass_at_every_step():
    """Stem 33, hydraulic drive: the upper right knife lets branch 12 (18 mm) pass at
    p = 13 of 23 mm at its first meeting at every step (at 1 ms it cut it through before
    its lift's path was followed in the feed)."""
    for dt in STEPS:
        ev = _run(33, "hydraulic", dt).events
        first = ev[(ev.branch == 12) & ev.kind.isin(("branch", "branch_passed"))].iloc[0]
        assert first["kind"] == "branch_passed", dt
        assert first["subject"] == "upper_knife_right"
        assert first["detail"].startswith("reached p = 13 of 23 mm"), first["detail"]
