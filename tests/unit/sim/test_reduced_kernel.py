"""The reduced model's compiled step loop and its set-up, against independent routes."""

import math

import numpy as np
import pandas as pd
import pytest

from headopt.head.linkage import arm_angle_for_tip_y, static_clamp, static_traction_gains
from headopt.sim import BranchSpec, Settings, StallPolicy, TrunkProfile, simulate
from headopt.sim import result as sim_result
from headopt.sim.api import _parameter_set
from headopt.sim.core import events
from headopt.sim.core.cutting import CuttingTable, table_force
from headopt.sim.core.scene import build_scene
from headopt.sim.reduced.arms import _pose_tables
from headopt.sim.reduced.kernel import _grip_step
from headopt.sim.result import NO_REATTACK


def _same(fast, slow):
    """Every output of two runs equal to 1e-12 (compiled and interpreted floats are the
    same IEEE operations in the same order; the margin covers a libm that differs in the
    last ulp of acos)."""
    assert fast.ok and slow.ok
    for k in fast.kpis:
        assert fast.kpis[k] == pytest.approx(slow.kpis[k], rel=1e-12, abs=1e-12), k
    pd.testing.assert_frame_equal(fast.timeseries, slow.timeseries, rtol=1e-12, atol=1e-9)
    pd.testing.assert_frame_equal(fast.events, slow.events, rtol=1e-12, atol=1e-9)
    for k in fast.energy:
        assert fast.energy[k] == pytest.approx(slow.energy[k], rel=1e-12, abs=1e-9), k


def test_compiled_loop_matches_the_interpreted_source(head, two_branch_trunk):
    """Ideal drive, two branches: numba's machine code and the interpreter running the
    same source (``step_loop.py_func``) agree on every output."""
    kw = dict(feed_speed=4.0, fidelity="reduced", drive="ideal")
    fast = simulate(head, two_branch_trunk, **kw)
    slow = simulate(head, two_branch_trunk, settings=Settings(compiled_reduced=False), **kw)
    _same(fast, slow)
    assert fast.kpis["branches_uncut"] == 0


def test_compiled_loop_matches_with_torque_limit_slip_and_stalls(head):
    """Torque-limited drive on branches that saturate it, roller slip, and a branch far
    beyond the limit with an operator policy (stall, back off, attack again): every kind
    of event goes through the compiled loop's log, and both routes agree; the books close
    on both."""
    trunk = TrunkProfile.straight_cylinder(
        7.0, 0.3, branches=[BranchSpec(1.7, 1.0, 0.035, 1.2), BranchSpec(2.43, -1.0, 0.04, 1.0),
                            BranchSpec(3.1, 1.0, 0.02, np.pi / 2),
                            BranchSpec(4.0, 1.0, 0.16, np.pi / 2)])
    kw = dict(feed_speed=4.0, fidelity="reduced", drive="torque_limited",
              stall_policy=StallPolicy(back_distance=0.2, max_attempts=2))
    fast = simulate(head, trunk, **kw)
    slow = simulate(head, trunk, settings=Settings(compiled_reduced=False), **kw)
    _same(fast, slow)
    ev = fast.events
    assert fast.kpis["peak_roller_torque_Nm"] == pytest.approx(2500.0)  # saturated
    assert fast.kpis["stalls"] == 3 and fast.kpis["branches_uncut"] == 1
    assert (ev["kind"] == "backoff").sum() == 2
    assert list(ev.loc[ev["kind"] == "backoff", "detail"]) == ["attempt 1 of 2",
                                                               "attempt 2 of 2"]
    stall = ev[ev["kind"] == "stall"].iloc[0]
    assert stall["branch"] == 3 and "branch 3 at p = " in stall["detail"]
    assert ev.iloc[-1]["kind"] == "end" and ev.iloc[-1]["detail"] == "stalled"
    assert set(ev.loc[ev["kind"] == "branch", "branch"]) == {0, 1, 2}
    # events are logged in time order (end times of the timed kinds never go back)
    timed = ev[ev["kind"].isin(["branch", "stall", "backoff"])]
    assert np.all(np.diff(timed["start_s"].to_numpy()) >= -1e-12)
    for res in (fast, slow):
        e = res.energy
        assert e["residual_J"] == pytest.approx(0.0, abs=1e-9 * e["motor_J"])


def test_stalled_run_without_policy_ends_at_the_first_stall(head):
    trunk = TrunkProfile.straight_cylinder(5.0, 0.3, branches=[BranchSpec(2.0, 1.0, 0.16,
                                                                          np.pi / 2)])
    res = simulate(head, trunk, feed_speed=4.0, fidelity="reduced",
                   stall_policy=NO_REATTACK, dt=1e-3)
    assert res.ok and res.meta["stalled"] and res.kpis["stalls"] == 1
    assert res.events.iloc[-1]["detail"] == "stalled"
    uncut = res.events[res.events["kind"] == "branch_uncut"]
    assert len(uncut) == 1 and uncut.iloc[0]["subject"] != ""


@pytest.mark.parametrize("head_name,variant", [("kesla25rh_like", None),
                                               ("articulated", None),
                                               ("kesla25rh_like", "asymmetric")])
def test_pose_tables_match_the_scalar_linkage_route(head_name, variant):
    """The distinct arms evaluated at once (stacked columns, mirror images shared) equal
    the scalar route arm by arm: the tip's angle for the local stem radius, then the
    quasi-static clamp; also when one arm is no longer its partner's mirror image."""
    from headopt.head import load_head

    head = load_head(head_name)
    if variant == "asymmetric":
        arm = head.arms[0]
        head = head.with_arm(arm.name, pivot=(arm.pivot[0] - 0.03, arm.pivot[1]))
    rng = np.random.default_rng(3)
    s = np.linspace(0.0, 8.0, 161)
    radius = 0.2 - 0.012 * s + 0.01 * np.sin(s)
    trunk = TrunkProfile.from_arrays(s, 0.0 * s, radius, [BranchSpec(4.0, 1.0, 0.03, 1.2)],
                                     density=1080.0)
    scene = build_scene(head, trunk, feed_speed=4.0, drive="torque_limited",
                        params=_parameter_set("paper_reference"), end_margin=0.1)
    s_grid = scene.start_s + np.sort(rng.uniform(0.0, 4.0, 25))
    tables = _pose_tables(scene, s_grid)
    x_first = head.knives[0].tip[0]
    R = scene.roller_radius
    for arm in head.arms:
        clamp, angle, diameter, gain = tables[arm.name]
        rr = R if arm.kind == "roller" else 0.0
        lim = max(arm.open_limit, arm.close_limit)
        for k, sk in enumerate(s_grid):
            r = float(np.interp(sk - (arm.tip[0] - x_first), trunk.s, trunk.radius))
            assert diameter[k] == pytest.approx(2 * r, rel=1e-15)
            a = arm_angle_for_tip_y(arm, arm.side * (r + rr))
            if a is None or not math.isfinite(a) or abs(a) > lim:
                assert clamp[k] == 0.0
                continue
            assert angle[k] == pytest.approx(a, abs=1e-12)
            assert clamp[k] == pytest.approx(max(static_clamp(arm, a, rr), 0.0), rel=1e-9)
            assert gain[k] == pytest.approx(
                float(static_traction_gains(arm, np.array([a]), rr)[0]), rel=1e-9)


def test_pose_tables_of_scenes_with_their_own_contact_radius_are_each_ones_own():
    """One head's scenes with their own wood (so their own contact radius, as the samples
    of a UQ study have) are evaluated together, each table the one its scene alone gives,
    to the bit."""
    from headopt.head import load_head
    from headopt.sim.reduced.arms import _pose_tables_many

    head = load_head("kesla25rh_like")
    s = np.linspace(0.0, 8.0, 161)
    trunk = TrunkProfile.from_arrays(s, 0.0 * s, 0.2 - 0.012 * s, [], density=1080.0)
    base = dict(_parameter_set("paper_reference"))
    scenes = [build_scene(head, trunk, feed_speed=4.0, drive="torque_limited",
                          params=base | {"stress_perpendicular": sp}, end_margin=0.1)
              for sp in (base["stress_perpendicular"], 12e6, 18e6)]
    assert len({sc.roller_radius for sc in scenes}) == 3  # three contact radii
    grids = [sc.start_s + np.linspace(0.0, 3.0, n)
             for sc, n in zip(scenes, (7, 40, 13), strict=True)]
    together = _pose_tables_many(scenes, grids)
    for sc, grid, tables in zip(scenes, grids, together, strict=True):
        alone = _pose_tables(sc, grid)
        assert alone.keys() == tables.keys()
        for name, parts in alone.items():
            for a, b in zip(parts, tables[name], strict=True):
                np.testing.assert_array_equal(a, b)


def test_compiled_table_force_is_the_interpreted_one(head):
    """The compiled interpolation used by the step loop and the interpreted one behind
    CuttingTable.force are one function; both follow the table's ends and the law."""
    from headopt.laws import delimbing

    knife = head.knife_geometry(head.knives[0].component)
    coeff = delimbing.CuttingCoefficients.from_params(_parameter_set("paper_reference"))
    tab = CuttingTable.build(0.04, 1.1, knife, coeff)
    vals = tab.values_array
    for p in np.linspace(-0.01, tab.axis_parallel + 0.01, 97):
        compiled = table_force(vals, tab.axis_parallel, float(p))
        assert compiled == tab.force(float(p))  # same arithmetic, bit for bit
        if 0.0 <= p <= tab.axis_parallel:
            law = float(delimbing.cutting_force(p, tab.axis_parallel, tab.axis_perpendicular,
                                                knife, coeff))
            assert compiled == pytest.approx(law, rel=2e-3, abs=1e-6 * tab.peak)


@pytest.mark.parametrize("drive", ["torque_limited", "hydraulic"])
def test_result_frames_from_blocks_are_the_constructors_frames(head, monkeypatch, drive):
    """The time series built from pandas' blocks equals the one the DataFrame constructor
    builds (the route taken where pandas has no ``create_dataframe_from_blocks``)."""
    trunk = TrunkProfile.synthetic_crooked(8.0, 20, 5)
    kw = dict(feed_speed=4.0, fidelity="reduced", drive=drive)
    fast = simulate(head, trunk, **kw)
    monkeypatch.setattr(sim_result, "create_dataframe_from_blocks", None)
    monkeypatch.setattr(events, "create_dataframe_from_blocks", None)
    slow = simulate(head, trunk, **kw)
    pd.testing.assert_frame_equal(fast.timeseries, slow.timeseries, check_exact=True)
    pd.testing.assert_frame_equal(fast.events, slow.events, check_exact=True)
    assert fast.timeseries["slipping"].dtype == bool and fast.timeseries["slipping"].any()
    hyd = [c for c in fast.timeseries.columns if c.startswith("pressure_")]
    assert len(hyd) == (len(head.rollers) if drive == "hydraulic" else 0)


def test_events_are_in_the_order_they_were_found(head):
    """Each row of the loop's log and each closed slip episode was found at the end of a
    step: a slip episode at its end, a cut at its end, a stall at its end, a back-off at
    its start. Those times never go back, and a slip episode found in the same step as
    another row comes first; the branches left uncut and the end come last."""
    trunk = TrunkProfile.straight_cylinder(
        7.0, 0.3, branches=[BranchSpec(1.7, 1.0, 0.035, 1.2), BranchSpec(2.4, -1.0, 0.2, 1.0),
                            BranchSpec(3.0, 1.0, 0.19, 1.0)])
    res = simulate(head, trunk, feed_speed=4.0, fidelity="reduced",
                   stall_policy=StallPolicy(back_distance=0.2, max_attempts=3), dt=1e-3)
    ev = res.events
    assert {"slip", "branch", "stall", "backoff", "branch_uncut"} <= set(ev["kind"])
    n_tail = int((ev["kind"] == "branch_uncut").sum()) + 1
    assert list(ev["kind"].iloc[-n_tail:]) == ["branch_uncut"] * (n_tail - 1) + ["end"]
    body = ev.iloc[:-n_tail]
    t_end = res.kpis["delimbing_time_s"]
    found = np.where(body["kind"] == "backoff", body["start_s"], body["end_s"]).astype(float)
    open_slip = (body["kind"] == "slip") & (body["end_s"] == t_end)
    found = np.where(open_slip, np.inf, found)
    assert np.all(np.diff(found) >= -1e-12)
    rank = np.where(body["kind"] == "slip", 0, 1)
    same = np.abs(np.diff(found)) < 1e-12
    assert np.all(np.diff(rank)[same] >= 0)


#: (hydraulic, hydraulic torque [N m], torque limit [N m], trunk speed [m/s], forward
#: resistance [N]): the speed loop holding the roller, at its limit, the hydraulic drive;
#: the trunk moving, held at rest by the resistances, stopped by them within the step
@pytest.mark.parametrize("hydraulic,t_h,tmax,V,fwd", [
    (False, 0.0, math.inf, 3.0, 2.0e4), (False, 0.0, 400.0, 3.0, 2.0e4),
    (True, 600.0, math.inf, 3.0, 2.0e4), (False, 0.0, math.inf, 0.0, 1.0e6),
    (True, 600.0, math.inf, 0.01, 1.0e6)])
def test_the_grips_traction_is_the_mid_step_one(hydraulic, t_h, tmax, V, fwd):
    """One step of the grip with the roller and the trunk (``kernel._grip_step``): the
    traction is the stick spring at its mid-step travel and the damping at the mid-step
    slip rate of the very speeds the step ends with (the implicit mid-point rule, to
    rounding, whichever branch the drive and the trunk take); beyond the adhesion limit
    it slides at the limit."""
    k_t, c_t, dt, J, R, n, m, f_fr = 8.0e6, 2.0e4, 1e-3, 0.9, 0.18, 2, 300.0, 1.5e3
    w = w_cmd = 3.2 / R
    delta = 5e-4
    f, d_end, slipping, _, T, w_new, v_new, u_mid = _grip_step(
        delta, 1.0, k_t, c_t, 1e9, 1e9, dt, hydraulic, t_h, J, w_cmd, w, R, tmax, n, V, fwd,
        f_fr, m)
    assert not slipping
    assert u_mid == pytest.approx(0.5 * (w + w_new) * R - 0.5 * (V + v_new), rel=1e-12,
                                  abs=1e-12)
    assert f == pytest.approx(k_t * (delta + 0.5 * u_mid * dt) + c_t * u_mid, rel=1e-9)
    assert d_end == pytest.approx(delta + u_mid * dt, rel=1e-12)
    if not hydraulic and tmax < math.inf:
        assert T == tmax  # the limit: the roller is not held at its command
    limit = 0.5 * f
    f, d_end, slipping, _, _, _, _, u_mid = _grip_step(
        delta, 1.0, k_t, c_t, limit, limit, dt, hydraulic, t_h, J, w_cmd, w, R, tmax, n, V,
        fwd, f_fr, m)
    assert slipping and f == limit
    assert d_end == pytest.approx(limit / k_t + u_mid * dt, rel=1e-12)
