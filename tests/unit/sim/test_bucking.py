"""Feeding a harvested stem log by log (headopt.sim.bucking, issue #17).

Closed forms for the stem above a cross-cut, the one-log case equal to the one-pass run
bit for bit, the accounting of a bucked run (time, distance, branches, events), and the
physics the stops add: the stem the head accelerates after a stop is lighter, so a
branch that the whole stem's momentum carries the knives through stalls the lighter rest.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.head import load_head
from headopt.sim.api import as_trunk, simulate
from headopt.sim.core.scene import knife_start
from headopt.sim.result import NO_REATTACK, Settings
from headopt.sim.trunk import BranchSpec, TrunkProfile
from headopt.trees import HarvestRule, generate_tree

HEAD = load_head("kesla25rh_like")


@given(length=st.floats(3.0, 20.0), diameter=st.floats(0.1, 0.6),
       fraction=st.floats(0.05, 0.95))
@settings(max_examples=40, deadline=None)
def test_the_stem_above_a_cut_of_a_cylinder_has_the_closed_form_mass_and_inertia(
        length, diameter, fraction):
    whole = TrunkProfile.straight_cylinder(length, diameter, density=1080.0)
    cut = fraction * length
    rest = whole.above(cut, [])
    ell = length - cut
    mass = 1080.0 * math.pi * diameter ** 2 / 4.0 * ell
    assert rest.mass == pytest.approx(mass, rel=1e-12)
    # a uniform cylinder about a diameter through its centre: m (l²/12 + r²/4)
    assert rest.inertia == pytest.approx(mass * (ell ** 2 / 12.0 + diameter ** 2 / 16.0),
                                         rel=1e-9)
    assert rest.length == pytest.approx(ell, rel=1e-12)
    assert rest.s[0] == 0.0 and np.all(rest.offset == 0.0)


def test_the_stem_above_a_cut_lies_on_its_own_chord_and_keeps_its_branches():
    s = np.linspace(0.0, 10.0, 101)
    offset = 0.02 * s ** 1.5 / 10.0  # a swept stem
    radius = 0.2 - 0.01 * s
    branches = [BranchSpec(p, 1.0, 0.03, math.pi / 3) for p in (2.0, 6.0, 8.0)]
    trunk = TrunkProfile.from_arrays(s, offset, radius, branches, density=1000.0)
    rest = trunk.above(5.0, [b for b in trunk.branches if b.position > 5.0])
    assert rest.offset[0] == 0.0 and rest.offset[-1] == pytest.approx(0.0, abs=1e-12)
    chord = math.hypot(5.0, offset[-1] - float(np.interp(5.0, s, offset)))
    assert rest.length == pytest.approx(chord, rel=1e-12)
    assert [b.diameter for b in rest.branches] == [0.03, 0.03]
    # branch positions along the new chord: within the chord's tilt of the old distances
    assert [b.position for b in rest.branches] == pytest.approx([1.0, 3.0], abs=2e-4)
    with pytest.raises(ValueError, match="must lie inside the trunk"):
        trunk.above(10.0, [])


def _harvested_oak(seed: int, log_length: float | None):
    rule = HarvestRule(0.133, 0.06, True, log_length, source="test")
    return generate_tree("oak", seed, levels=2, sweep_class="2-4").as_harvested(rule)


def _same_result(a, b) -> None:
    assert a.kpis == b.kpis
    pd.testing.assert_frame_equal(a.events.reset_index(drop=True),
                                  b.events.reset_index(drop=True))
    cols = [c for c in a.timeseries.columns if c != "log"]
    pd.testing.assert_frame_equal(a.timeseries[cols], b.timeseries[cols])
    assert a.energy == b.energy


def test_one_log_longer_than_the_stem_is_the_one_pass_run_bit_for_bit():
    # one log longer than the stem: the stem fed to its end in one pass, braking there
    tree = _harvested_oak(3, 100.0)
    bucked = simulate(HEAD, tree, feed_speed=4.0, fidelity="reduced", dt=1e-3)
    rest = float(as_trunk(tree).s[-1]) - knife_start(HEAD)
    one = simulate(HEAD, tree, feed_speed=4.0, fidelity="reduced",
                   settings=Settings(feed_length=rest, dt=1e-3))
    assert len(bucked.meta["logs"]) == 1 and "logs" not in one.meta
    _same_result(bucked, one)
    # and a stem without a log length is fed in one pass whatever the settings say
    plain = simulate(HEAD, _harvested_oak(3, None), feed_speed=4.0, fidelity="reduced", dt=1e-3)
    _same_result(plain, simulate(HEAD, tree, feed_speed=4.0, fidelity="reduced",
                                 settings=Settings(bucking=False, dt=1e-3)))


@pytest.mark.parametrize("seed", [1, 5, 9])
def test_a_bucked_run_accounts_for_every_log_and_every_branch(seed):
    tree = _harvested_oak(seed, 2.545)
    trunk = as_trunk(tree)
    res = simulate(HEAD, tree, feed_speed=4.0, fidelity="reduced", dt=1e-3)
    assert res.ok
    logs = res.meta["logs"]
    ran = [lg for lg in logs if "skipped" not in lg]
    k = res.kpis
    # one clock, one axis: times and distances add up over the logs
    assert k["delimbing_time_s"] == pytest.approx(sum(lg["time_s"] for lg in ran), abs=1e-12)
    fed = sum(lg["fed_m"] for lg in ran)
    assert k["mean_speed_m_s"] * k["delimbing_time_s"] == pytest.approx(fed, rel=1e-12)
    t = res.timeseries["time_s"].to_numpy()
    assert np.all(np.diff(t) > 0)
    assert np.all(np.diff(res.timeseries["log"].to_numpy()) >= 0)
    # the logs start where the last one ended: cut k+1 = cut k + fed k (same knife start)
    for a, b in zip(ran, ran[1:], strict=False):
        assert b["cut_m"] == pytest.approx(a["cut_m"] + a["fed_m"]
                                           + (res.meta["feed_start_m"] - knife_start(HEAD)
                                              if a["log"] == 0 else 0.0), abs=1e-9)
    # lighter after every stop
    masses = [lg["mass_kg"] for lg in ran]
    assert all(m1 < m0 for m0, m1 in zip(masses, masses[1:], strict=False))
    ev = res.events
    cut = ev.loc[ev["kind"] == "branch", "branch"].to_numpy(dtype=int)
    uncut = ev.loc[ev["kind"] == "branch_uncut", "branch"].to_numpy(dtype=int)
    passed = ev.loc[ev["kind"] == "branch_passed", "branch"].to_numpy(dtype=int)
    # every branch of the stem is cut once, let pass by a lifted knife or reported uncut
    # once, never cut and uncut both
    assert len(set(cut)) == len(cut) and len(set(uncut)) == len(uncut)
    assert set(cut).isdisjoint(uncut)
    assert set(cut) | set(uncut) | set(passed) == set(range(len(trunk.branches)))
    assert k["branches_uncut"] == len(trunk.branches) - len(cut)
    assert (ev["kind"] == "buck").sum() == len(ran) - 1
    assert (ev["kind"] == "end").sum() == 1
    assert sum(lg["severed"] for lg in ran) == len(cut)
    # the motor work of the joined run is the sum of the logs' (mean power x time)
    work = k["mean_power_kW"] * k["delimbing_time_s"]
    assert work == pytest.approx(k["energy_per_metre_kJ_m"] * fed, rel=1e-12)
    assert res.energy and all(math.isfinite(v) for v in res.energy.values())


def _cylinder_with_a_top_branch(branch_diameter: float) -> TrunkProfile:
    trunk = TrunkProfile.straight_cylinder(
        12.0, 0.30, branches=[BranchSpec(10.3, 1.0, branch_diameter, math.pi / 2)])
    trunk.meta["log_length_m"] = 2.5
    return trunk


@pytest.mark.parametrize("fidelity, dt", [("reduced", 1e-3), ("planar", 2.5e-4)])
def test_the_lighter_stem_after_a_stop_stalls_where_the_whole_stem_cuts_through(fidelity, dt):
    """A 65 mm branch 10.3 m up a 12 m x 300 mm cylinder (916 kg): fed in one pass, the
    whole stem's momentum carries the knives through it; bucked at 2.5 m, the last
    piece (343 kg) meets it after a restart and the 2,500 N·m motors stall on it. A
    45 mm branch is cut either way."""
    big = _cylinder_with_a_top_branch(0.065)
    once = {"stall_policy": NO_REATTACK}  # the first attack's physics
    one = simulate(HEAD, big, feed_speed=4.0, fidelity=fidelity,
                   settings=Settings(dt=dt, bucking=False), **once)
    bucked = simulate(HEAD, big, feed_speed=4.0, fidelity=fidelity, settings=Settings(dt=dt),
                      **once)
    assert one.ok and bucked.ok
    assert one.kpis["stalls"] == 0 and one.kpis["branches_uncut"] == 0
    assert bucked.kpis["stalls"] == 1 and bucked.kpis["branches_uncut"] == 1
    last = bucked.meta["logs"][-1]
    assert last["mass_kg"] == pytest.approx(big.mass * (12.0 - last["cut_m"]) / 12.0,
                                            rel=1e-9)
    small = _cylinder_with_a_top_branch(0.045)
    ok = simulate(HEAD, small, feed_speed=4.0, fidelity=fidelity, settings=Settings(dt=dt),
                  **once)
    assert ok.kpis["stalls"] == 0 and ok.kpis["branches_uncut"] == 0


def test_harvest_rule_log_length_is_validated_and_read_from_a_preset_block():
    from headopt.trees.harvest import harvest_rule_from_mapping

    with pytest.raises(ValueError, match="log_length_m: expected a finite length > 0"):
        HarvestRule(0.1, log_length_m=-2.0)
    base = {"top_diameter": {"value": 0.1, "unit": "m"},
            "crown_break_branch_diameter": {"value": None},
            "stop_at_fork": {"value": True}}
    assert harvest_rule_from_mapping(base, where="t").log_length_m is None
    rule = harvest_rule_from_mapping(base | {"log_length": {"value": 3.1, "unit": "m",
                                                            "citation": "c"}}, where="t")
    assert rule.log_length_m == 3.1 and rule.citations["log_length_m"] == "c"
    with pytest.raises(ValueError, match="did you mean 'log_length'"):
        harvest_rule_from_mapping(base | {"log_lenght": {"value": 3.1}}, where="t")


@pytest.mark.slow
def test_the_planar_stall_outcome_of_bucked_oaks_converges_at_a_quarter_millisecond():
    """The reference study's step (0.25 ms) on 12 of its bucked oaks: halving it again
    changes no tree's stall outcome, and the stall count moves by at most one tree from
    0.5 ms (measured on all 48: 8 / 19 / 21 / 21 stalled at 1 / 0.5 / 0.25 / 0.125 ms;
    the reduced model: 26 / 25 / 25 at 1 / 0.5 / 0.25 ms)."""
    from headopt.trees import generate_population

    trees = generate_population("oak", 12, 20261213, levels=2, sweep_class="2-4",
                                harvest=True)

    def stalled(dt):
        out = []
        for tree in trees:
            res = simulate(HEAD, tree, feed_speed=4.0, fidelity="planar",
                           settings=Settings(dt=dt))
            assert res.ok, res.failure_reason
            out.append(res.kpis["stalls"] > 0)
        return np.array(out)

    quarter, eighth, half = stalled(2.5e-4), stalled(1.25e-4), stalled(5e-4)
    assert np.array_equal(quarter, eighth)
    assert abs(int(half.sum()) - int(quarter.sum())) <= 1
    assert 0 < quarter.sum() < len(trees)


def test_a_bucked_run_writes_its_logs_and_animates_each_log_with_its_own_outline(tmp_path):
    import json

    from PIL import Image

    from headopt.report.sim_commands import write_outputs

    res = simulate(HEAD, _cylinder_with_a_top_branch(0.045), feed_speed=4.0,
                   fidelity="reduced", dt=1e-3)
    # a 12 m stem fed to its end (where the rollers still hold it) in 2.5 m logs
    assert len(res.geometry["logs"]) == len(res.meta["logs"]) == 5
    # each log's outline is the stem above its cut: shorter after every stop
    lengths = [float(np.ptp(g["outline"][0])) for g in res.geometry["logs"]]
    assert all(b < a for a, b in zip(lengths, lengths[1:], strict=False))
    write_outputs(res, tmp_path, animation_frames=16)
    doc = json.loads((tmp_path / "kpis.json").read_text())
    assert [lg["cut_m"] for lg in doc["meta"]["logs"]] == pytest.approx(
        [lg["cut_m"] for lg in res.meta["logs"]])
    with Image.open(tmp_path / "animation.gif") as gif:
        assert gif.n_frames == 16


@pytest.mark.parametrize("fidelity", ["reduced", "planar"])
def test_a_log_that_does_not_reach_its_length_ends_the_feed(fidelity):
    """A log cut short by the time limit (a stem the rollers could not move that far)
    ends the stem's feed: no further log, and its branches ahead are reported uncut."""
    trunk = _cylinder_with_a_top_branch(0.045)
    res = simulate(HEAD, trunk, feed_speed=4.0, fidelity=fidelity,
                   settings=Settings(max_time=0.3, dt=1e-3))
    assert res.ok
    assert len(res.meta["logs"]) == 1 and res.meta["end_reason"] == "time limit"
    assert res.kpis["branches_uncut"] == 1
    assert (res.events["kind"] == "buck").sum() == 0


def test_the_time_histories_mark_each_bucking_stop():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from headopt.report.panels import mark_events

    res = simulate(HEAD, _cylinder_with_a_top_branch(0.045), feed_speed=4.0,
                   fidelity="reduced", dt=1e-3)
    cuts = res.events.loc[res.events["kind"] == "buck", "start_s"].to_numpy()
    assert len(cuts) == 4  # a 12 m stem fed to its end in 2.5 m logs
    fig, axes = plt.subplots(2, 1)
    mark_events(axes, res.events)
    for ax in axes:
        xs = sorted(float(line.get_xdata()[0]) for line in ax.get_lines())
        assert xs == pytest.approx(sorted(cuts))
    assert [t.get_text() for t in axes[0].legend().get_texts()] == ["stop and cross-cut"]
    plt.close(fig)


@pytest.mark.parametrize("fidelity, dt", [("reduced", 1e-3), ("planar", 2.5e-4)])
def test_a_branch_in_the_knives_at_a_bucking_stop_is_cut_after_the_restart(fidelity, dt):
    """A branch whose cut is under way when a log reaches its mark stays on the stem: the
    next log starts with the knives inside its section and cuts it through; it is not
    dropped as "behind the knives"."""
    bare = TrunkProfile.straight_cylinder(12.0, 0.30)
    bare.meta["log_length_m"] = 2.5
    plain = simulate(HEAD, bare, feed_speed=4.0, fidelity=fidelity, settings=Settings(dt=dt))
    station = plain.meta["logs"][1]["cut_m"] + knife_start(HEAD)
    # a 16 mm branch square to the stem, its centre 4 mm short of the knives' station at
    # the restart: the log's feed ends with the knives 12 mm into its 16 mm section (a
    # branch met that slowly is cut, not stalled on, only as thin as this)
    trunk = TrunkProfile.straight_cylinder(
        12.0, 0.30, branches=[BranchSpec(station - 0.004, 1.0, 0.016, math.pi / 2)])
    trunk.meta["log_length_m"] = 2.5
    res = simulate(HEAD, trunk, feed_speed=4.0, fidelity=fidelity, settings=Settings(dt=dt))
    assert res.ok
    # the stop lands within a millimetre of the branchless stem's (the cut slows the feed)
    gap = res.meta["logs"][1]["knife_to_branch_m"]
    assert gap == pytest.approx(-0.012 + station - knife_start(HEAD)
                                - res.meta["logs"][1]["cut_m"], abs=1e-9)
    assert -0.013 < gap < -0.011
    ev = res.events
    assert ((ev["kind"] == "branch") & (ev["branch"] == 0)).sum() == 1
    assert res.kpis["branches_uncut"] == 0
    assert res.meta["logs"][1]["severed"] == 1


def test_a_bucked_planar_run_keeps_every_logs_stubs_by_stem_branch():
    """The stub KPIs of a stem fed log by log are those of all its logs' cuts: one stub
    per branch cut, under the stem's branch numbers, the longest and the mean."""
    from headopt.sim.names import STUB_KPI_NAMES

    res = simulate(HEAD, _harvested_oak(1, 2.5), feed_speed=4.0, fidelity="planar")
    assert res.ok and len(res.meta["logs"]) > 2
    stubs = {s["branch"]: s["stub_m"] for s in res.meta["stubs"]}
    cut = set(res.events.loc[res.events["kind"] == "branch", "branch"].astype(int))
    assert set(stubs) == cut and len(stubs) == len(res.meta["stubs"])
    # cuts in later logs count too, not only the last log's
    assert len(cut) > res.meta["logs"][-1]["severed"]
    assert all(g >= 0.0 for g in stubs.values())
    longest, mean = (res.kpis[k] for k in STUB_KPI_NAMES)
    assert longest == max(stubs.values())
    assert mean == pytest.approx(sum(stubs.values()) / len(stubs), rel=1e-12)
