"""The simulator's c_adh table: one normalised table per roller, scaled to the stresses."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.laws import feeding
from headopt.sim.api import _parameter_set
from headopt.sim.core.scene import _roller_contact

PARAMS = _parameter_set("paper_reference")
S_PERP, S_PAR = PARAMS["stress_perpendicular"], PARAMS["stress_parallel"]


@pytest.fixture(scope="module")
def roller(head):
    return head.roller_geometry()


@pytest.mark.parametrize("k_perp,k_par", [(1.0, 1.0), (0.45, 1.3), (2.2, 0.7)])
def test_scaled_table_nodes_are_the_law(roller, k_perp, k_par):
    """At its own nodes the scaled table holds the law's c_adh for its stresses (the
    scaling c_adh(d, F; σ⊥', σ//') = (σ//'/σ⊥')/(σ///σ⊥) c_adh(d, F σ⊥/σ⊥'; σ⊥, σ//) is
    exact; the law's clamp solve converges to 1e-12, so 1e-9 covers round-off)."""
    sp, sl = S_PERP * k_perp, S_PAR * k_par
    _, table = _roller_contact(roller, 19000.0, 0.3, sp, sl)
    assert table.stress_perpendicular == sp and table.stress_parallel == sl
    rng = np.random.default_rng(1)
    i = rng.integers(0, len(table.diameters), 12)
    j = rng.integers(0, len(table.clamp_forces), 12)
    law = feeding.adhesion_coefficient_batch(table.clamp_forces[j], table.diameters[i], roller,
                                             sp, sl, on_overload="saturate")
    np.testing.assert_allclose(table.values[i, j], law.adhesion_coefficient, rtol=1e-9)


def test_scaled_table_follows_the_law_off_the_nodes(roller):
    """Bilinear in (d, F) on 97 diameters x 96 normalised loads, 300 random points over
    the stresses, stems and clamps of a head's use: worst error below 3.5 %, 99 % of the
    points within 2 % (measured here: 2.1 % and 1.5 %; the worst cases sit at the kink
    where the spikes bottom out and the drum takes the load. The former 25 x 16 table
    built per stress pair reached ~10 %)."""
    rng = np.random.default_rng(7)
    n = 300
    k_perp, k_par = rng.uniform(0.4, 2.5, n), rng.uniform(0.5, 2.0, n)
    d, f = rng.uniform(0.08, 0.7, n), rng.uniform(1500.0, 60000.0, n)
    law = feeding.adhesion_coefficient_batch(f, d, roller, S_PERP * k_perp, S_PAR * k_par,
                                             on_overload="saturate").adhesion_coefficient
    err = []
    for i in range(n):
        _, table = _roller_contact(roller, 19000.0, 0.3, S_PERP * k_perp[i], S_PAR * k_par[i])
        value = table(d[i], f[i])
        assert float(table.evaluate(d[i], f[i])) == pytest.approx(value, rel=1e-12)
        err.append(abs(value / law[i] - 1.0))
    assert max(err) < 0.035
    assert np.quantile(err, 0.99) < 0.02


@pytest.mark.parametrize("clamp", [5000.0, 19000.0, 60000.0])
def test_effective_radius_from_the_clamp_equilibrium(roller, clamp):
    """Drum radius + spike height - h0 at the nominal clamp, h0 read from the roller's
    depth curve (the law's batch solve on 1025 loads, interpolated in log load), against
    the scalar root find (brentq) of the same equilibrium: within 1 µm (0.5 µm measured)
    over σ⊥ from 0.2x to 5x the paper's."""
    for k_perp in np.geomspace(0.2, 5.0, 15):
        sp = S_PERP * k_perp
        radius, _ = _roller_contact(roller, clamp, 0.3, sp, S_PAR)
        h0 = feeding.reference_depth_for_clamp(clamp, 0.3, roller, sp, on_overload="saturate")
        expected = float(roller.diameter) / 2 + float(roller.spike_height) - h0
        assert radius == pytest.approx(expected, abs=1e-6)


def test_effective_radius_outside_the_depth_curve_is_solved(roller):
    """A load beyond the curve's range (a very soft wood) falls back to the direct solve."""
    sp = 1e5  # 0.1 MPa: F/σ⊥ = 0.19 m², beyond the tabulated 3e-2 m²
    radius, _ = _roller_contact(roller, 19000.0, 0.3, sp, S_PAR)
    h0 = feeding.reference_depth_for_clamp(19000.0, 0.3, roller, sp, on_overload="saturate")
    assert radius == pytest.approx(float(roller.diameter) / 2 + float(roller.spike_height) - h0,
                                   rel=1e-9)


def test_scaling_rejects_bad_stresses(roller):
    _, table = _roller_contact(roller, 19000.0, 0.3, S_PERP, S_PAR)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="stress_perpendicular"):
            table.scaled(bad, S_PAR)


@settings(max_examples=200, deadline=None)
@given(d=st.floats(0.0, 1.5), log_f=st.floats(np.log(1.0), np.log(2e7)),
       one_row=st.booleans())
def test_the_planar_kernel_reads_the_table_by_its_rule(roller, d, log_f, one_row):
    """The compiled loop's c_adh is :meth:`AdhesionTable.evaluate`'s, bit for bit: inside
    the grid, below and beyond it (F_e,max held), and on a one-row table."""
    from headopt.head import performance
    from headopt.sim.core.adhesion import adhesion_at as _adhesion

    _, table = _roller_contact(roller, 19000.0, 0.3, S_PERP, S_PAR)
    if one_row:
        table = performance.adhesion_table(roller, 0.3, table.loads[::5]).scaled(S_PERP, S_PAR)
    f = float(np.exp(log_f))
    compiled = _adhesion(table.diameters, table.clamp_forces,
                         np.ascontiguousarray(table.values), d, f)
    assert compiled == table(d, f)
