"""A log fed to its mark ends at the mark, not where the step that crossed it ended.

The planar feed ends at the first step that takes the upper knives' station to the mark;
the step's motion overshoots it by up to v·dt, and when the hydraulic drive's oil drives
the rollers on past the braking command the feed crosses the mark at ~2 m/s. The next
log was cut where that step ended, the overshoot adding up over a bucked stem's logs: an
8 m cylinder bucked at 2.5 m was cut at 2.5022 and 5.0041 m at 1 ms and at 2.5006 and
5.0009 m at 0.25 ms (hydraulic drive), and as-harvested oak 1 of the reference
population started its seventh log up to 0.9 mm farther along the stem at 0.125 ms than
at 0.025 ms, enough to turn its last log's first attack (docs/simulator.md, Convergence
on populations). The distance fed stops at the mark, and the cuts a log ends in are
taken back to it.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

from headopt.head import load_head
from headopt.sim.api import simulate
from headopt.sim.planar.run import _in_progress
from headopt.sim.result import Settings
from headopt.sim.trunk import TrunkProfile

HEAD = load_head("kesla25rh_like")


@pytest.mark.parametrize("dt", [1e-3, 2.5e-4])
def test_a_bucked_stems_logs_are_cut_at_their_marks_at_any_step(dt):
    trunk = TrunkProfile.straight_cylinder(8.0, 0.30)
    trunk.meta["log_length_m"] = 2.5
    res = simulate(HEAD, trunk, feed_speed=4.0, fidelity="planar", drive="hydraulic",
                   settings=Settings(dt=dt))
    assert res.ok
    logs = res.meta["logs"]
    assert [lg["end_reason"] for lg in logs] == ["delimbed"] * 3
    assert [lg["cut_m"] for lg in logs] == pytest.approx([0.0, 2.5, 5.0], abs=1e-12)
    assert [lg["fed_m"] for lg in logs[:2]] == pytest.approx([2.5, 2.5], abs=1e-12)


def test_the_cuts_in_progress_are_taken_back_by_the_overshoot():
    fields = [("knife", "i8"), ("severed", "i8"), ("carry", "f8"), ("p", "f8"),
              ("p_max", "f8"), ("lift", "f8"), ("peak", "f8")]
    items = np.array([
        (0, 0, np.nan, 0.010, 0.010, 0.002, 9e3),  # deepening: both taken back
        (1, 0, np.nan, 0.008, 0.012, np.nan, 8e3),  # re-entering: its deepest kept
        (0, 0, np.nan, 0.0002, 0.0002, 0.0, 1e3),  # entered in the last step: at 0
        (1, 0, 0.005, 0.0, 0.0, 0.0, 5e3),  # a carried cut not met again: its own
        (0, 1, np.nan, 0.02, 0.02, 0.0, 2e4),  # cut through: not in progress
        (-1, 0, np.nan, 0.0, 0.0, 0.0, 0.0),  # not met
    ], dtype=fields)
    knives = [types.SimpleNamespace(name="upper_knife_left"),
              types.SimpleNamespace(name="upper_knife_right")]
    cuts = _in_progress(items, knives, 0.0004)
    assert [c["branch"] for c in cuts] == [0, 1, 2, 3]
    assert [c["p_m"] for c in cuts] == pytest.approx([0.0096, 0.0076, 0.0, 0.005],
                                                     abs=1e-15)
    assert [c["p_max_m"] for c in cuts] == pytest.approx([0.0096, 0.012, 0.0, 0.0],
                                                         abs=1e-15)
    assert [c["lift_m"] for c in cuts] == [0.002, 0.0, 0.0, 0.0]
    assert [c["knife"] for c in cuts] == ["upper_knife_left", "upper_knife_right",
                                          "upper_knife_left", "upper_knife_right"]
    plain = _in_progress(items, knives)
    assert [(c["p_m"], c["p_max_m"]) for c in plain] == [
        (0.010, 0.010), (0.008, 0.012), (0.0002, 0.0002), (0.005, 0.0)]
