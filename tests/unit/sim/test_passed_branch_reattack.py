"""A branch a lifted knife let pass, met again on the re-attack; the stubs as data.

The planar model's knife-lift rule: a knife pushed off the stem beyond the branch's
diameter (and 5 cm) lets the branch pass uncut. A back-off that feeds the stem back until
the knife's edge is below the station where it first met the branch's section puts the
branch ahead of the knife again: the re-attack meets it anew on the stem, and cuts it,
lets it pass again or stalls on it. A back-off too short to get below it leaves it passed.
A branch cut through keeps a stub as long as the edge's lift g off the stem surface; the
edge meets the branch's section shifted along the stem by g·cot θ_b.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from headopt.sim import BranchSpec, StallPolicy, TrunkProfile, simulate
from headopt.sim.core.records import interpreted, new_items, new_record
from headopt.sim.names import STUB_KPI_NAMES
from headopt.sim.planar import kernel as K
from headopt.sim.planar import step_loop

HEAD = "kesla25rh_like"
_BRANCH_ROWS = ("branch", "branch_passed", "branch_uncut")


def _trunk() -> TrunkProfile:
    """A 90 mm branch the reference head's knife lets pass at 4 m/s (ideal drive), then a
    whorl of two 120 mm branches 0.3 m on that stalls the head."""
    return TrunkProfile.straight_cylinder(5.0, 0.3, branches=[
        BranchSpec(1.8, 1.0, 0.09, math.pi / 2), BranchSpec(2.1, 1.0, 0.12, math.pi / 2),
        BranchSpec(2.1, -1.0, 0.12, math.pi / 2)])


@functools.cache
def _run(back: float, attempts: int):
    return simulate(HEAD, _trunk(), feed_speed=4.0, drive="ideal", fidelity="planar",
                    stall_policy=StallPolicy(back_distance=back, max_attempts=attempts),
                    dt=1e-3)


def _books_close(res) -> None:
    e = res.energy
    assert abs(e["residual_J"]) < 0.02 * e["motor_J"]
    # each meeting of a branch with a knife has its own row and its own cutting work:
    # together they are the run's
    rows = res.events[res.events["kind"].isin(_BRANCH_ROWS)]
    assert rows["energy_J"].sum() == pytest.approx(e["cutting_J"], rel=1e-9)


def test_a_branch_passed_on_the_first_attack_is_met_again_on_the_re_attack():
    """The rule's bookkeeping, whatever the re-attacks' outcomes.

    How often the re-attacks meet branch 0 again and whether the last meeting stalls the
    head is a threshold of this case (the knife 90-93 mm off the stem at a 90 mm branch,
    the whorl's stalls at 1 ms): before the knife edges carried their load from the last
    step it was met on both re-attacks and stalled the head on the second; since, it is
    met on the first re-attack and passed again, and the second gets through the whorl.
    """
    res = _run(0.5, 2)
    assert res.ok, res.failure_reason
    ev = res.events
    stalls, backoffs = ev[ev["kind"] == "stall"], ev[ev["kind"] == "backoff"]
    assert len(backoffs) == 2
    own = ev[ev["kind"].isin(_BRANCH_ROWS) & (ev["branch"] == 0)]
    first = own.iloc[0]
    # passed on the first attack, before the whorl stalled the head
    assert first["kind"] == "branch_passed" and "meeting" not in first["detail"]
    assert first["end_s"] < stalls["start_s"].iloc[0]
    # a re-attack whose back-off (0.5 m) gets the knife below it meets it again: each
    # meeting after a back-off, numbered in turn
    again = own.iloc[1:]
    assert 1 <= len(again) <= len(backoffs)
    for (_, row), t_back, n in zip(again.iterrows(), backoffs["start_s"], (2, 3),
                                   strict=False):
        assert row["start_s"] > t_back and f"{n}. meeting" in row["detail"]
    # a last meeting that is not passed stalls the head on it
    last = own.iloc[-1]
    if last["kind"] == "branch_uncut":
        assert "branch 0 at p" in stalls["detail"].iloc[-1]
        assert res.kpis["cannot_process"] == 1
    # a branch met several times is one branch left uncut
    cut = set(ev.loc[ev["kind"] == "branch", "branch"])
    assert res.kpis["branches_uncut"] == 3 - len(cut)
    _books_close(res)


def test_a_back_off_that_does_not_get_below_a_passed_branch_leaves_it_passed():
    # back 0.1 m from the whorl (2.1 m): the knife stays beyond the 90 mm branch (1.8 m)
    res = _run(0.1, 1)
    assert res.ok, res.failure_reason
    ev = res.events
    assert (ev["kind"] == "backoff").sum() == 1
    own = ev[ev["kind"].isin(_BRANCH_ROWS) & (ev["branch"] == 0)]
    assert list(own["kind"]) == ["branch_passed"]
    assert "meeting" not in own["detail"].iloc[0]
    _books_close(res)


# ---------------------------------------------------------------- the stub, by hand

_RADIUS, _EDGE = 0.15, 0.002  # the stem's radius, the edge's radius [m]


def _one_knife_and_branch(monkeypatch, theta: float, diameter: float):
    """The compiled loop's records for one knife in one branch on a straight stem."""
    # the interpreter's functions
    for name in ("_log_end", "off_stem", "lifted_penetration", "kerf_reentry", "_kerf_force",
                 "_seat"):
        monkeypatch.setattr(step_loop, name, getattr(step_loop, name).py_func)
    cfg = interpreted(new_record(K.CONFIG, edge_radius=_EDGE, cut_ramp=1e-3))[0]
    st = interpreted(new_record(K.STATE, n_engaged=1))[0]
    win = interpreted(new_record(K.WINDOW, s0=0.0, h=1.0))[0]
    knife = interpreted(new_items(K.KNIFE, 1))[0]
    knife.side, knife.order = 1.0, 3
    branches = interpreted(new_items(K.BRANCH, 1))
    a_par = diameter / math.sin(theta)  # the section's axis along the stem
    branches[0] = (1.0, a_par, diameter, 0.5 * a_par, 9e3, 0.25, math.nan, math.nan,
                   1.0 / math.tan(theta), math.nan, math.nan, 0, 0, 0)  # knife 0, half cut
    cutting = K.Cutting(np.zeros((2, 1), dtype=np.int64), np.array([1, 0]),
                        np.zeros((1, 8)), np.array([a_par]), np.zeros((1, 1), dtype=np.int64))
    outline = K.Outline(np.zeros(11), np.full(11, _RADIUS))
    log = interpreted(new_items(K.SEVERED, 2))
    shares = interpreted(new_items(K.CUT_SHARE, 2))

    def at(s: float, lift: float) -> None:
        """The knife's edge at station s, ``lift`` off the stem surface, at t = 0.5 s."""
        locy = _RADIUS + _EDGE + lift
        step_loop._knife_branches.py_func(cfg, st, win, knife, 0, branches, cutting, outline,
                                          shares, log, s, locy, 0.5, 0.0)
    return branches, log, st, at, a_par


@pytest.mark.parametrize("theta", [math.pi / 2, math.radians(60.0), math.radians(35.0)])
def test_the_stub_is_the_edge_lift_and_its_section_is_shifted_by_lift_cot_theta(
        monkeypatch, theta):
    g = 0.021  # the edge's lift off the stem surface [m] (within the branch's 30 mm)
    branches, log, st, at, a_par = _one_knife_and_branch(monkeypatch, theta, 0.03)
    through = 1.0 + a_par + g / math.tan(theta)  # where the lifted edge is through
    at(through - 1e-4, g)  # 0.1 mm short: still cutting
    assert branches[0].severed == 0 and st.n_events == 0
    at(through + 1e-9, g)
    assert branches[0].severed == 1 and st.n_events == 1 and st.n_engaged == 0
    row = log[0]
    assert row.kind == 1 and row.branch == 0 and row.knife_order == 3
    assert row.stub == pytest.approx(g, abs=1e-12)
    assert (row.start, row.end, row.peak) == (0.25, 0.5, 9e3)


def test_a_knife_lifted_beyond_the_branch_lets_it_pass_and_logs_its_lift(monkeypatch):
    branches, log, st, at, a_par = _one_knife_and_branch(monkeypatch, math.pi / 3, 0.03)
    at(1.0 + 0.4 * a_par, 0.0501)  # beyond the 30 mm branch's 5 cm
    assert branches[0].severed == 2 and st.n_events == 1 and st.n_engaged == 0
    assert log[0].kind == 2 and log[0].stub == pytest.approx(0.0501, abs=1e-12)
    assert log[0].p_max == pytest.approx(0.5 * a_par, abs=1e-15)


# ---------------------------------------------------------------- the stubs as data

def test_the_stubs_are_recorded_per_branch_and_summed_up_in_the_kpis():
    # a 60 mm branch that opens the knife (a stub) and a 20 mm one cut on the stem
    trunk = TrunkProfile.straight_cylinder(5.0, 0.3, branches=[
        BranchSpec(1.8, 1.0, 0.06, math.pi / 2), BranchSpec(2.4, -1.0, 0.02, math.pi / 2)])
    res = simulate(HEAD, trunk, feed_speed=4.0, drive="ideal", fidelity="planar", dt=1e-3)
    assert res.ok, res.failure_reason
    stubs = {r["branch"]: r["stub_m"] for r in res.meta["stubs"]}
    cut = res.events[res.events["kind"] == "branch"]
    assert set(stubs) == set(cut["branch"]) == {0, 1}
    for _, row in cut.iterrows():  # the text says the same, to the millimetre
        d = trunk.branches[int(row["branch"])].diameter
        g = stubs[int(row["branch"])]
        assert 0.0 <= g <= max(d, 0.05)
        shown = float(row["detail"].split("stub ")[1].split(" mm")[0]) if "stub" in \
            row["detail"] else 0.0
        assert shown == pytest.approx(g * 1e3, abs=0.5)
    assert stubs[0] > 0.005  # the thick one was cut off the stem
    k = res.kpis
    assert set(STUB_KPI_NAMES) <= set(k)
    assert k["stub_length_max_m"] == max(stubs.values())
    assert k["stub_length_mean_m"] == pytest.approx(sum(stubs.values()) / 2, rel=1e-12)
