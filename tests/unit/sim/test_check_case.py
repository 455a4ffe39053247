"""The paper's own check case (§4.2): straight cylinder, one perpendicular branch, ideal
speed control. Knife force against penetration must be the cutting law, and each roller's
torque its share of the resisting force times the effective radius plus inertia."""

import numpy as np
import pytest

from headopt.laws import delimbing
from headopt.sim import Settings, simulate
from headopt.sim.api import _parameter_set
from headopt.sim.core.cutting import cutting_coefficients_from
from headopt.sim.core.grip import grip_table

# 2 %: the tolerance. The interpolated law table alone is good to ~1e-4; the
# rest of the budget covers the contact dynamics of the rigid-body solver.
TOL = 0.02


@pytest.fixture(scope="module", params=["planar", "reduced"])
def run(request, check_head, check_trunk):
    # each model at its default step (planar 0.25 ms, reduced 1 ms)
    res = simulate(check_head, check_trunk, feed_speed=0.5, drive="ideal",
                   fidelity=request.param, settings=Settings(sample_rate=1000))
    assert res.ok, res.failure_reason
    return request.param, res


def _cut_samples(res, lo=0.1, hi=0.9):
    a_par, _ = delimbing.branch_section_axes(0.03, np.pi / 2)
    ts = res.timeseries
    p = ts["penetration_upper_knife_left_m"]
    return ts[(p > lo * a_par) & (p < hi * a_par)], float(a_par)


def test_knife_force_is_the_cutting_law(run, check_head):
    fidelity, res = run
    sel, a_par = _cut_samples(res, 0.02, 0.98)
    assert len(sel) >= 20
    knife = check_head.knife_geometry("plain_knife")
    coeff = cutting_coefficients_from(_parameter_set("paper_reference"))
    law = delimbing.cutting_force(sel["penetration_upper_knife_left_m"].to_numpy(), a_par,
                                  0.03, knife, coeff)
    np.testing.assert_allclose(sel["force_upper_knife_left_N"].to_numpy(), law, rtol=TOL)


def _slip_is_the_adhesion_limit(res):
    """Any slip of the check case is a roller at its adhesion limit c_adh·N.

    The split of the traction between the two rollers on one trunk is statically
    indeterminate. Rigid contacts (before issue #16) split it about 53/47 and nothing
    slid. The planar model's grip law splits it by the stick springs' travel, so the
    roller with the larger share (59 % at the cut's peak) reaches its limit c_adh·N
    (29.9 kN of a 49.9 kN demand, 60 kN for both rollers together), slides for a few ms
    at up to 0.051 m/s at the planar default step of 0.25 ms (10 % of the feed speed;
    0.048 / 0.126 / 0.051 / 0.051 m/s at 1 / 0.5 / 0.25 / 0.125 ms before the knife edges
    carried their load from the last step, 0.082 / 0.127 / 0.051 / 0.051 since), and the
    other roller takes the rest.
    That is what a real head would do, so slip is allowed here on three conditions: the
    sliding roller is at its limit (1 %), slip stays under 0.5 % of the samples, and it
    slides at under 0.15 × the feed speed.
    """
    ts = res.timeseries
    slipping = ts["slipping"].to_numpy()
    assert slipping.mean() <= 5e-3
    for n in ("roller_left", "roller_right"):
        slide = np.abs(ts[f"slip_{n}_m_s"].to_numpy())
        assert slide.max() < 0.15 * 0.5
        at = slipping & (slide > 0.05)
        limit = ts[f"c_adh_{n}"].to_numpy() * ts[f"clamp_{n}_N"].to_numpy()
        np.testing.assert_allclose(np.abs(ts[f"traction_{n}_N"].to_numpy()[at]), limit[at],
                                   rtol=0.01)


def test_roller_torques_carry_the_cut(run, check_head):
    fidelity, res = run
    assert res.kpis["branches_uncut"] == 0
    if fidelity == "planar":
        _slip_is_the_adhesion_limit(res)
    else:
        assert res.kpis["slip_fraction"] == 0.0
    sel, _ = _cut_samples(res)
    assert len(sel) >= 20
    R = res.meta["roller_radius_m"]
    J = check_head.drive.roller_inertia
    dt = 1.0 / 1000
    ts = res.timeseries
    force = sel["force_upper_knife_left_N"].to_numpy()
    # trunk inertia from its measured acceleration. The reduced model samples the state
    # after the step whose traction it records, so its acceleration is the backward
    # difference of the speed (exact in discrete time; a central difference lags half a
    # step behind the ripple of its compliant grip, ~4 % here); the planar model's is the
    # central difference of the speed.
    speed = ts["trunk_speed_m_s"].to_numpy()
    if fidelity == "reduced":
        acc = np.concatenate(([0.0], np.diff(speed) / dt))[sel.index]
    else:
        acc = np.gradient(speed, dt)[sel.index]
    mass = res.meta["trunk_mass_kg"]
    names = ["roller_left", "roller_right"]
    torque = {n: sel[f"torque_{n}_Nm"].to_numpy() for n in names}
    traction = {n: sel[f"traction_{n}_N"].to_numpy() for n in names}
    alpha = {n: np.gradient(ts[f"omega_{n}_rad_s"].to_numpy(), dt)[sel.index] for n in names}
    total_traction = traction["roller_left"] + traction["roller_right"]
    # the rollers together push the cut and accelerate the trunk
    np.testing.assert_allclose(total_traction, force + mass * acc, rtol=TOL)
    for n in names:
        share = traction[n] / total_traction
        lever = R if fidelity == "reduced" else _grip_lever(check_head, sel[f"clamp_{n}_N"])
        expected = share * (force + mass * acc) * lever + J * alpha[n]
        np.testing.assert_allclose(torque[n], expected, rtol=TOL)


def _grip_lever(head, clamp):
    """The traction's lever arm about a planar roller's axis under the grip law.

    The traction acts at the trunk's surface, at the spikes' depth h below the spike tips,
    so its lever is R_tip − h(N). h comes from inverting the gripping law
    N = σ⊥·ΣA_t(h, d) (the paper's Eq. 1–2, tabulated by core.grip.grip_table) at the
    sample's clamp force. The clamp of each roller changes through the cut (54–61 kN), so
    the fixed radius of the rigid contact (``roller_radius_m``, the depth at the nominal
    clamp) is up to 2.3 % off here.
    """
    roller = head.roller_geometry()
    tab = grip_table(roller, Settings().drum_stiffness_factor)
    s_perp = _parameter_set("paper_reference")["stress_perpendicular"]
    row = np.array([np.interp(0.3, tab.diameters, tab.area[:, k])
                    for k in range(tab.area.shape[1])])
    hg = np.arange(row.size) * tab.h_step
    a = np.asarray(clamp, dtype=float) / s_perp
    assert np.all(np.diff(row) > 0)
    h = np.where(a <= row[-1], np.interp(a, row, hg),
                 hg[-1] + (a - row[-1]) / tab.drum_slope)
    return float(roller.diameter) / 2.0 + float(roller.spike_height) - h


def test_adhesion_table_matches_the_feeding_law(head):
    """The simulator's c_adh table against the law itself, off the grid nodes: bilinear
    interpolation on its 97 x 96 grid, within 3 % (c_adh is smooth in d and F_s here)."""
    from headopt.laws import feeding
    from headopt.sim.core.scene import _roller_contact

    params = _parameter_set("paper_reference")
    roller = head.roller_geometry()
    _, table = _roller_contact(roller, 19000.0, 0.3, params["stress_perpendicular"],
                               params["stress_parallel"])
    for d, f in ((0.21, 7300.0), (0.33, 18100.0), (0.47, 26500.0)):
        law = feeding.adhesion_coefficient(f, d, roller, params["stress_perpendicular"],
                                           params["stress_parallel"], on_overload="saturate")
        assert table(d, f) == pytest.approx(law, rel=0.03)
        assert float(table.evaluate(d, f)) == pytest.approx(table(d, f), rel=1e-12)


def test_cutting_table_matches_the_law(check_head):
    from headopt.sim.core.cutting import CuttingTable

    knife = check_head.knife_geometry("plain_knife")
    coeff = cutting_coefficients_from(_parameter_set("paper_reference"))
    tab = CuttingTable.build(0.05, 0.9, knife, coeff)
    p = np.linspace(1e-4, tab.axis_parallel - 1e-4, 997)
    law = delimbing.cutting_force(p, tab.axis_parallel, tab.axis_perpendicular, knife, coeff)
    np.testing.assert_allclose(tab.force_array(p), law, rtol=1e-3)
    np.testing.assert_allclose([tab.force(x) for x in p[::50]], law[::50], rtol=1e-3)


def test_batched_cutting_tables_equal_one_by_one(check_head):
    """``CuttingTable.build_many`` evaluates the same law elementwise on a branches × 513
    grid, so each table equals the one built alone (bit for bit: the law has no
    reductions across branches)."""
    from headopt.sim.core.cutting import CuttingTable

    knife = check_head.knife_geometry("plain_knife")
    coeff = cutting_coefficients_from(_parameter_set("paper_reference"))
    diam = [0.012, 0.03, 0.05, 0.11]
    angle = [np.pi / 2, 0.9, 0.7, 1.3]
    many = CuttingTable.build_many(diam, angle, knife, coeff)
    assert len(many) == 4 and CuttingTable.build_many([], [], knife, coeff) == []
    for d, a, tab in zip(diam, angle, many, strict=True):
        one = CuttingTable.build(d, a, knife, coeff)
        assert tab.values == one.values
        assert (tab.axis_parallel, tab.axis_perpendicular, tab.energy, tab.peak) == \
            (one.axis_parallel, one.axis_perpendicular, one.energy, one.peak)
        np.testing.assert_array_equal(tab.force_array(np.linspace(0, tab.axis_parallel, 7)),
                                      one.force_array(np.linspace(0, tab.axis_parallel, 7)))
