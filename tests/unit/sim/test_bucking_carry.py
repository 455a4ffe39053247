"""A cut in progress at a bucking stop carried over by the run's own contact state.

When a log reaches its mark with a knife in a branch, the next log starts with that
knife in that branch at the penetration it had (``meta["logs"][k]["carried_cuts"]``),
whichever model ran it: in the planar model a knife lifted off the stem cuts a branch
higher up its axis (p = s - s_branch - g cot θ_b), so it can be in a branch whose far
edge is already behind the knives' nominal station; in the reduced model a knife on the
stem gives the nominal station's branches at the same penetrations, and a knife lifted
off it carries its lift into the next log with the edge's penetration. The stall text of
a bucked log names the stem's branch numbers.
"""

from __future__ import annotations

import math

import pytest

from headopt.head import load_head
from headopt.laws.delimbing import branch_section_axes
from headopt.sim.api import simulate
from headopt.sim.bucking import _stem_text, carried_over
from headopt.sim.core.scene import knife_start
from headopt.sim.result import NO_REATTACK, Settings
from headopt.sim.trunk import BranchSpec, TrunkProfile

HEAD = load_head("kesla25rh_like")


def _cylinder(length: float, branches=()) -> TrunkProfile:
    trunk = TrunkProfile.straight_cylinder(length, 0.30, branches=list(branches))
    trunk.meta["log_length_m"] = 2.5
    return trunk


def _restart_station(head, length: float, fidelity: str, dt: float) -> float:
    """The knives' nominal station at the first restart of a branchless cylinder [m]."""
    plain = simulate(head, _cylinder(length), feed_speed=4.0, fidelity=fidelity,
                     settings=Settings(dt=dt))
    return plain.meta["logs"][1]["cut_m"] + knife_start(head)


def _carried_cut(fidelity: str, dt: float):
    """A 20 mm branch at 45° 20 mm behind the knives' station at the restart, knife
    cylinders at 4 MPa: the run, the branch, the cut the second log carries, its Φ//."""
    head, theta, diameter = HEAD.with_cylinder_pressure("knife", 4e6), math.pi / 4, 0.020
    station = _restart_station(head, 7.0, fidelity, dt)
    branch = BranchSpec(station - 0.020, 1.0, diameter, theta)
    res = simulate(head, _cylinder(7.0, [branch]), feed_speed=4.0, fidelity=fidelity,
                   settings=Settings(dt=dt))
    assert res.ok
    first, second = res.meta["logs"][:2]
    assert first["carried_cuts"] == []
    (cut,) = second["carried_cuts"]
    return res, station, branch, cut, float(branch_section_axes(diameter, theta)[0])


def test_a_cut_a_lifted_knife_is_in_at_a_stop_is_carried_over_and_finished():
    """Planar model, knife cylinders at 4 MPa (a quarter of the head's): a 20 mm branch
    at 45° whose far edge lies 6 mm behind the knives' station at the restart. The cut
    lifts the knife ~20 mm off the stem, so at the stop the edge is still inside the
    branch's section higher up its axis; the next log starts with the knife in it at that
    penetration and cuts it through (before, it was dropped at the restart and reported
    uncut, "behind the knives at a bucking stop")."""
    res, station, branch, cut, a_par = _carried_cut("planar", 5e-4)
    theta, second = branch.insertion_angle, res.meta["logs"][1]
    assert branch.upper_end < station - 0.005  # the nominal station's rule drops it
    assert cut["branch"] == 0 and cut["knife"].endswith("_left")
    assert 0.0 < cut["p_m"] <= cut["p_max_m"] < a_par
    # the knife is lifted off the stem (within the 5 cm that keep it cutting), its edge in
    # the section that far up the branch: at the stem surface it would be through
    assert 0.005 < cut["lift_m"] < 0.05
    assert cut["p_m"] + cut["lift_m"] / math.tan(theta) > a_par
    assert second["knife_to_branch_m"] == -cut["p_m"]
    ev = res.events
    done = ev[(ev["kind"] == "branch") & (ev["branch"] == 0)]
    assert len(done) == 1 and second["severed"] == 1
    buck = float(ev.loc[ev["kind"] == "buck", "start_s"].iloc[0])
    assert float(done["end_s"].iloc[0]) > buck  # cut through after the restart
    assert res.kpis["branches_uncut"] == 0
    assert not ev["detail"].fillna("").str.contains("bucking stop").any()


def test_the_reduced_models_contact_state_is_the_nominal_stations_rule():
    """Reduced model (knives on the stem): the cuts a log ends in are exactly the branches
    across the knives' nominal station at the restart, each at the penetration station -
    section start (to 1e-9 m), with no lift; the branches ahead are kept as they are and
    the one behind, cut in the first log, is not carried."""
    dt = 1e-3
    station = _restart_station(HEAD, 12.0, "reduced", dt)
    branches = [BranchSpec(station - 0.30, 1.0, 0.012, math.pi / 2),  # cut in log 0
                BranchSpec(station - 0.004, -1.0, 0.012, math.pi / 2),  # across, right
                BranchSpec(station - 0.003, 1.0, 0.010, math.pi / 3),  # across, left
                BranchSpec(station + 0.05, 1.0, 0.012, math.pi / 2)]  # ahead
    res = simulate(HEAD, _cylinder(12.0, branches), feed_speed=4.0, fidelity="reduced",
                   settings=Settings(dt=dt))
    assert res.ok
    log = res.meta["logs"][1]
    station = log["cut_m"] + knife_start(HEAD)  # this stem's own restart
    a_par = [float(branch_section_axes(b.diameter, b.insertion_angle)[0]) for b in branches]
    across = {i for i, (b, a) in enumerate(zip(branches, a_par, strict=True))
              if b.position - 0.5 * a < station < b.upper_end}
    assert across == {1, 2}
    carried = {c["branch"]: c for c in log["carried_cuts"]}
    assert set(carried) == across
    for i in across:
        start = branches[i].position - 0.5 * a_par[i]
        assert carried[i]["p_m"] == pytest.approx(station - start, abs=1e-9)
        assert carried[i]["lift_m"] == 0.0
    upper = [b.upper_end for b in branches]
    nominal = [i for i in range(4) if i != 0 and upper[i] > station]
    assert carried_over(4, upper, station, {0}, carried) == nominal
    assert carried_over(4, upper, station, {0}, {}) == nominal
    assert log["branches"] == 3 and res.kpis["branches_uncut"] == 0


def test_a_reduced_cut_a_lifted_knife_is_in_at_a_stop_keeps_its_lift_and_depth():
    """Reduced model, knife cylinders at 4 MPa: a 20 mm branch at 45° 20 mm behind the
    knives' station at the restart. The cut lifts the knife ~16 mm off the stem; the log
    ends with the edge ~18 mm into the branch's 28 mm section, the feed 34 mm past the
    section's start (18 + 16·cot 45°). The next log starts with the knife at that lift and
    that depth and cuts the branch through, with the energy of the rest of the cut (before,
    the record took the feed's travel as the depth at no lift, so the next log started
    beyond Φ// and severed the branch at once, at no energy)."""
    res, _, branch, cut, a_par = _carried_cut("reduced", 1e-3)
    theta = branch.insertion_angle
    assert cut["branch"] == 0
    assert 0.005 < cut["lift_m"] < 0.05
    # the edge where the cut left it: at its deepest (the log ended pushing into it)
    assert cut["p_m"] == pytest.approx(cut["p_max_m"], abs=1e-4)
    assert 0.0 < cut["p_m"] < a_par < cut["p_m"] + cut["lift_m"] / math.tan(theta)
    ev = res.events
    done = ev[(ev["kind"] == "branch") & (ev["branch"] == 0)]
    assert len(done) == 1
    buck = float(ev.loc[ev["kind"] == "buck", "start_s"].iloc[0])
    assert float(done["end_s"].iloc[0]) > buck + 0.1  # cut through in the next log
    assert float(done["energy_J"].iloc[0]) > 100.0


def test_a_bucked_logs_stall_text_names_the_stems_branch():
    """The stall of the last log of a 12 m cylinder (a 65 mm branch 10.3 m up, two thin
    ones cut in the logs before): its row and its text name the stem's branch 2, not the
    log's own number 0."""
    trunk = _cylinder(12.0, [BranchSpec(1.0, 1.0, 0.010, math.pi / 2),
                             BranchSpec(3.5, -1.0, 0.010, math.pi / 2),
                             BranchSpec(10.3, 1.0, 0.065, math.pi / 2)])
    res = simulate(HEAD, trunk, feed_speed=4.0, fidelity="reduced",
                   settings=Settings(dt=1e-3), stall_policy=NO_REATTACK)
    assert res.ok and res.kpis["stalls"] == 1
    assert res.meta["logs"][-1]["branches"] == 1
    stall = res.events[res.events["kind"] == "stall"].iloc[0]
    assert int(stall["branch"]) == 2
    assert stall["detail"].startswith("branch 2 at p = ")


def test_an_event_text_names_the_stems_branches():
    assert _stem_text("branch 0 at p = 12/16 mm, branch 1 at p = 3/20 mm", [4, 7]) == \
        "branch 4 at p = 12/16 mm, branch 7 at p = 3/20 mm"
    assert _stem_text("diameter 20 mm, stub 3 mm", [4, 7]) == "diameter 20 mm, stub 3 mm"
    assert _stem_text("branch 2 at p = 1/2 mm", [4, 7]) == "branch 2 at p = 1/2 mm"


def test_a_branch_the_knives_went_over_uncut_is_reported_with_its_log():
    """A head with knives on the left only (reduced model): a right-hand branch of the
    first log is gone over by its knives without a cut and left behind at the stop; the
    joined run reports it uncut with that log, the left-hand one cut."""
    import dataclasses

    one_sided = dataclasses.replace(HEAD, arms=tuple(
        a for a in HEAD.arms if not (a.kind == "knife" and a.side < 0)))
    trunk = _cylinder(12.0, [BranchSpec(2.0, -1.0, 0.012, math.pi / 2),
                             BranchSpec(2.2, 1.0, 0.012, math.pi / 2)])
    res = simulate(one_sided, trunk, feed_speed=4.0, fidelity="reduced",
                   settings=Settings(dt=1e-3))
    assert res.ok and len(res.meta["logs"]) > 2
    ev = res.events
    uncut = ev[ev["kind"] == "branch_uncut"]
    assert uncut["branch"].tolist() == [0]
    assert uncut["detail"].iloc[0].startswith(
        "branch 0 at 2.00 m: gone over by the knives in log 0 without a cut")
    assert ((ev["kind"] == "branch") & (ev["branch"] == 1)).sum() == 1
    assert res.kpis["branches_uncut"] == 1
