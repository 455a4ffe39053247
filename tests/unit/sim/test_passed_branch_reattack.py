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

from headopt.sim import BranchSpec, Settings, StallPolicy, TrunkProfile, simulate
from headopt.sim.core.cutting import PASS_LIFT_MIN
from headopt.sim.core.records import interpreted, new_items, new_record
from headopt.sim.names import STUB_KPI_NAMES
from headopt.sim.planar import kernel as K
from headopt.sim.planar import step_loop

HEAD = "kesla25rh_like"
_BRANCH_ROWS = ("branch", "branch_passed", "branch_uncut")


def _books_close(res) -> None:
    e = res.energy
    assert abs(e["residual_J"]) < 0.02 * e["motor_J"]
    # each meeting of a branch with a knife has its own row and its own cutting work:
    # together they are the run's
    rows = res.events[res.events["kind"].isin(_BRANCH_ROWS)]
    assert rows["energy_J"].sum() == pytest.approx(e["cutting_J"], rel=1e-9)


# ------------------------------------------- the re-attack case, away from the thresholds

#: Each model's case (bench/scan_passed_branch_reattack.py scans it): on a 4 m x 200 mm
#: cylinder a perpendicular branch on the left at 1.8 m that the knife lets pass (planar:
#: 60 mm, reduced: 45 mm), a whorl of two perpendicular 80 mm ones at 2.05 m; the planar
#: model with the torque-limited drive and 1 m back-offs, the reduced one with the ideal
#: drive and 0.5 m back-offs; 4 m/s, 2 re-attacks, each model's default step.
_PASSED = {"planar": BranchSpec(1.8, 1.0, 0.06, math.pi / 2),
           "reduced": BranchSpec(1.8, 1.0, 0.045, math.pi / 2)}
_WHORL = (BranchSpec(2.05, 1.0, 0.08, math.pi / 2), BranchSpec(2.05, -1.0, 0.08, math.pi / 2))


@functools.cache
def _reattack(fidelity: str, back: float | None = None, attempts: int = 2):
    planar = fidelity == "planar"
    if back is None:
        back = 1.0 if planar else 0.5
    trunk = TrunkProfile.straight_cylinder(4.0, 0.2, branches=[_PASSED[fidelity], *_WHORL])
    return simulate(HEAD, trunk, feed_speed=4.0, fidelity=fidelity,
                    drive="torque_limited" if planar else "ideal",
                    stall_policy=StallPolicy(back_distance=back, max_attempts=attempts))


def _reached(detail: str) -> tuple[float, float]:
    """The penetration reached and the knife's lift off the stem [m] of a pass's text."""
    p = float(detail.split("reached p = ")[1].split(" of")[0]) * 1e-3
    lift = float(detail.split("the knife ")[1].split(" mm")[0]) * 1e-3
    return p, lift


def _stations(res) -> tuple[np.ndarray, np.ndarray]:
    """The samples' times [s] and the upper knife's station on the stem [m]."""
    ts = res.timeseries
    return (ts["time_s"].to_numpy(),
            ts["trunk_position_m"].to_numpy() + res.meta["feed_start_m"])


def _back_off_ends(res) -> list[float]:
    """The upper knife's station at the end of each back-off [m]: its least one before the
    next stall (the feed goes on from there)."""
    ev = res.events
    t, s = _stations(res)
    stall_ends = ev.loc[ev["kind"] == "stall", "end_s"].to_numpy()
    out = []
    for t0 in ev.loc[ev["kind"] == "backoff", "start_s"]:
        t1 = min((x for x in stall_ends if x > t0), default=math.inf)
        out.append(float(s[(t >= t0) & (t <= t1)].min()))
    return out


def _fed_before(res, t_end: float, span: float) -> float:
    """How far the stem was fed over the ``span`` [s] up to ``t_end`` [m]."""
    t, s = _stations(res)
    return float(np.interp(t_end, t, s) - np.interp(t_end - span, t, s))


def _section_start(b: BranchSpec) -> float:
    return b.position - 0.5 * b.diameter / math.sin(b.insertion_angle)


def _common(res, passed: BranchSpec, below: float):
    """The checks both models' cases share; returns the stalls, the back-offs and the
    passed branch's rows."""
    assert res.ok, res.failure_reason
    ev = res.events
    stalls, backoffs = ev[ev["kind"] == "stall"], ev[ev["kind"] == "backoff"]
    assert len(stalls) == 3 and len(backoffs) == 2
    # each stall with the stem at rest over the last 0.1 s of its 0.3 s window (< 1 mm
    # fed, against the 40 mm the monitor allows over 0.1 s), the first one's window fed
    # less than a third of the 120 mm allowance
    allowance = Settings().stall_speed_fraction * 4.0
    for t_end in stalls["end_s"]:
        assert abs(_fed_before(res, t_end, 0.1)) < 1e-3
    assert _fed_before(res, stalls["end_s"].iloc[0], Settings().stall_time) < \
        0.3 * allowance * Settings().stall_time
    # the back-offs get the knife far below the passed branch's section
    assert all(s < _section_start(passed) - below for s in _back_off_ends(res))
    own = ev[ev["kind"].isin(_BRANCH_ROWS) & (ev["branch"] == 0)]
    first = own.iloc[0]
    # passed on the first attack, well short of cutting through, before the whorl stalls
    assert first["kind"] == "branch_passed" and first["end_s"] < stalls["start_s"].iloc[0]
    k = res.kpis
    assert (k["cannot_process"], k["first_attack_stall"], k["attempts"], k["stalls"]) == \
        (1, 1, 2, 3)
    assert k["branches_uncut"] == 3 and res.meta["stubs"] == []
    _books_close(res)
    return stalls, backoffs, own


def test_a_branch_passed_on_the_first_attack_is_met_again_and_stalls_the_head():
    """Planar, 0.25 ms: passed on the first attack, met again, it stalls the head twice.

    Margins (this run; the scan's range at 0.25 / 0.125 / 0.0625 ms and with either branch
    group's diameter +-2 mm or position +-10 mm, 27 of 27 runs alike, in brackets): the
    60 mm branch passes at p = 22 mm [21-22], the knife lifted beyond 60 mm off the stem
    38 mm short of cutting through. The whorl's right branch passes too and its left one
    stalls the head: the stem fed 22 mm [20-26] over the 0.3 s window (the monitor allows
    120 mm) and < 0.1 mm over its last 0.1 s. The 1 m back-off takes the knife 0.87 m
    [0.86-0.88] below the passed branch's section: the re-attack meets it anew
    (2nd meeting) and stalls the head on it at p = 27 mm, the next attack (the same
    meeting, carried over the back-off, the knife 1.10 m below) at p = 40 mm, 20 mm
    [16-24] short of through, the stem at rest: the head cannot process the stem.
    """
    res = _reattack("planar")
    assert res.meta["dt_s"] == 2.5e-4
    passed = _PASSED["planar"]
    stalls, backoffs, own = _common(res, passed, 0.5)
    assert list(own["kind"]) == ["branch_passed", "branch_uncut"]
    first, again = own.iloc[0], own.iloc[1]
    assert "meeting" not in first["detail"]
    p, lift = _reached(first["detail"])
    assert p <= 0.5 * passed.diameter
    assert lift >= max(passed.diameter, PASS_LIFT_MIN) - 1e-3  # (the text rounds to mm)
    detail = stalls["detail"].tolist()
    assert "branch 1 at p" in detail[0] and "branch 0" not in detail[0]
    # met again on the re-attack: both later stalls are on it, the last well short of
    # cutting it through
    assert "met again after passing (2nd meeting)" in again["detail"]
    assert backoffs["start_s"].iloc[0] < again["start_s"] < stalls["end_s"].iloc[1]
    assert detail[1].startswith("branch 0 at p") and detail[2].startswith("branch 0 at p")
    last = float(detail[2].split("branch 0 at p = ")[1].split("/")[0]) * 1e-3
    assert last <= passed.diameter - 0.01
    # the whorl's right branch, passed on the first attack and below the knife again after
    # the first back-off, is not met again before the feed ends: its closing row says so
    right = res.events[res.events["kind"].isin(_BRANCH_ROWS) & (res.events["branch"] == 2)]
    assert list(right["kind"]) == ["branch_passed", "branch_uncut"]
    assert right["detail"].iloc[1] == ("not met again after passing: the feed ended before "
                                       "its next meeting")
    assert np.isnan(right["start_s"].iloc[1]) and right["energy_J"].iloc[1] == 0.0


def test_the_reduced_model_meets_a_passed_branch_again_on_each_re_attack():
    """Reduced, 1 ms: passed on each of the three attacks, the whorl stalls each one.

    Quasi-statically the knife rides up the 45 mm branch as far as its clamp's hold needs:
    it holds 52.5 kN 50 mm off the 200 mm stem, which the cut's force reaches at
    p = 11 mm, and the law's peak on the branch (76 kN) would need ~58 mm. Margins (this
    run; the scan's range at 1 / 0.5 / 0.25 ms and with either branch group's diameter
    +-2 mm or position +-10 mm, 27 of 27 runs alike, in brackets): it passes at p = 9-10 mm
    [8-11] of its 45 mm on every attack; the whorl stalls the head on each, the first
    window fed 16 mm [16-21] of the 120 mm allowed, the stem at rest at each stall; each
    0.5 m back-off takes the knife 0.37 m [0.36-0.39] below the branch's section and the
    re-attack meets it anew; the last attack stalls: the head cannot process the stem.
    """
    res = _reattack("reduced")
    assert res.meta["dt_s"] == 1e-3
    passed = _PASSED["reduced"]
    stalls, backoffs, own = _common(res, passed, 0.3)
    assert list(own["kind"]) == ["branch_passed"] * 3
    # each later meeting says so, as the planar model's rows do
    assert "met again" not in own["detail"].iloc[0]
    assert [d.rsplit("(", 1)[-1] for d in own["detail"].iloc[1:]] == ["2nd meeting)",
                                                                       "3rd meeting)"]
    for (_, row), before in zip(own.iterrows(), [-math.inf, *backoffs["start_s"]],
                                strict=True):
        assert before < row["start_s"]
        p, lift = _reached(row["detail"])
        assert p <= 0.3 * passed.diameter
        assert lift >= max(passed.diameter, PASS_LIFT_MIN) - 1e-3
    # each met before the attack stalls on the whorl
    assert (own["end_s"].to_numpy() < stalls["start_s"].to_numpy()).all()
    for d in stalls["detail"]:
        assert "branch 1 at p" in d and "branch 2 at p" in d and "branch 0" not in d


def test_a_back_off_that_does_not_get_below_a_passed_branch_leaves_it_passed():
    """Planar, 0.25 ms, the case above with one 5 cm back-off from the whorl's stall: the
    knife stops 0.14 m above the passed branch's section (0.91 m less than with 1 m), which
    stays passed; the whorl's right branch, passed too and below the knife again, is met
    again and passed again (the same at 0.0625 ms)."""
    res = _reattack("planar", 0.05, 1)
    assert res.ok, res.failure_reason
    ev = res.events
    assert (ev["kind"] == "backoff").sum() == 1
    assert _back_off_ends(res)[0] > _section_start(_PASSED["planar"]) + 0.1
    own = ev[ev["kind"].isin(_BRANCH_ROWS) & (ev["branch"] == 0)]
    assert list(own["kind"]) == ["branch_passed"]
    assert "meeting" not in own["detail"].iloc[0]
    right = ev[ev["kind"].isin(_BRANCH_ROWS) & (ev["branch"] == 2)]
    assert list(right["kind"]) == ["branch_passed", "branch_passed"]
    assert "(2nd meeting)" in right["detail"].iloc[1]
    assert res.kpis["cannot_process"] == 1 and res.kpis["branches_uncut"] == 3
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
    knife = interpreted(new_items(K.KNIFE, 1))[0]
    knife.side, knife.order = 1.0, 3
    branches = interpreted(new_items(K.BRANCH, 1))
    a_par = diameter / math.sin(theta)  # the section's axis along the stem
    branches[0] = (1.0, a_par, diameter, 0.5 * a_par, 9e3, 0.25, math.nan, math.nan,
                   1.0 / math.tan(theta), math.nan, math.nan, 0, 0, 0)  # knife 0, half cut
    cutting = K.Cutting(np.zeros((2, 1), dtype=np.int64), np.array([1, 0]),
                        np.zeros((1, 8)), np.array([a_par]), np.zeros((1, 1), dtype=np.int64))
    log = interpreted(new_items(K.SEVERED, 2))
    shares = interpreted(new_items(K.CUT_SHARE, 2))

    def at(s: float, lift: float) -> None:
        """The knife's edge at station s, ``lift`` off the stem surface, at t = 0.5 s."""
        # (on the straight stem its gap off the surface is the lift; no travel ahead)
        step_loop._knife_branches.py_func(cfg, st, knife, 0, branches, cutting, shares, log,
                                          s, lift, 0.5, 0.0, lift)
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
