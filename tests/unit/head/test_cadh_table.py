"""The one c_adh table (:class:`headopt.head.performance.AdhesionTable`) against the law.

Tolerances (each measured, see the class docstring):
- node values and stress rescaling: the law's clamp solve converges to 1e-12 relative,
  so the table's nodes at any stresses equal the law there to 1e-9; the rescaling of a
  query (per-sample stresses) and of the grid (:meth:`AdhesionTable.scaled`) are the
  same identity, equal to 1e-12;
- interpolation, the simulator's grid (97 diameters x 96 loads ratio 1.10): worst 4.7 %
  measured on 7 x 7 points inside every cell (at the spikes' bottoming-out kink), so
  random points stay within 6 %, and 99 % of a fixed random sample within 1 %;
- interpolation, the UQ grid (one diameter, 4096 loads uniform to the capacity): worst
  5.1e-5 (the UQ tests' roller) and 3.5e-4 (the reference roller at a 0.1 m trunk):
  bounds 1e-4 and 5e-4;
- spike depth: linear in ln q, 2.3 µm (UQ tests' roller) / 4.2 µm (reference) worst on
  the UQ grid: bound 5 µm.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.head import load_head, performance
from headopt.laws import feeding as fd
from headopt.sim.core.scene import _normalised_adhesion

REFERENCE = load_head("kesla25rh_like").roller_geometry()
# the UQ tests' roller (a 350 mm roller of the paper's kind)
UQ_ROLLER = fd.RollerGeometry(diameter=0.35, width=0.2, rows=24, spikes_per_row_odd=4,
                              spikes_per_row_even=5, phase=0.0, spike_diameter=0.022,
                              spike_height=0.014, front_cut_angle=np.radians(30),
                              back_cut_angle=np.radians(45))
SIM = _normalised_adhesion(REFERENCE)
Q_MIN, Q_MAX = float(SIM.loads[0]), float(SIM.loads[-1])

stress = st.floats(2e6, 60e6)
diameter = st.floats(0.04, 1.0)
log_load = st.floats(float(np.log(Q_MIN)), float(np.log(Q_MAX)))


def _uq_table(roller, trunk):
    capacity = float(fd.spike_clamp_capacity(trunk, roller, 1.0))
    return performance.adhesion_table(roller, trunk,
                                      capacity * np.linspace(0.0, 1.0, 4097)[1:],
                                      reference_stress=1.0)


def _law(clamp, trunk, sp, sl, roller=REFERENCE):
    return fd.adhesion_coefficient_batch(clamp, trunk, roller, sp, sl, on_overload="saturate")


def test_the_simulator_table_is_one_law_call_on_its_grid():
    assert SIM.values.shape == SIM.depth.shape == SIM.sum_frontal.shape == (97, 96)
    assert SIM.stress_perpendicular == SIM.stress_parallel == 1e6
    np.testing.assert_array_equal(SIM.clamp_forces, SIM.loads * 1e6)
    dd, ff = np.meshgrid(SIM.diameters, SIM.clamp_forces, indexing="ij")
    law = _law(ff.ravel(), dd.ravel(), 1e6, 1e6)
    np.testing.assert_array_equal(SIM.values.ravel(), law.adhesion_coefficient)
    np.testing.assert_array_equal(SIM.depth.ravel(), law.reference_depth)
    np.testing.assert_array_equal(SIM.sum_frontal.ravel(), law.sum_frontal_area)
    # c_adh = σ//·ΣA_f/F_s on every node, and the capacity is ΣA_t(hs) of each diameter
    np.testing.assert_allclose(SIM.values, SIM.sum_frontal / SIM.loads, rtol=1e-12)
    cap = [fd.spike_clamp_capacity(d, REFERENCE, 1.0) for d in SIM.diameters[::16]]
    np.testing.assert_allclose(SIM.capacity[::16], cap, rtol=1e-12)


def test_a_one_row_table_is_that_row_of_a_larger_one():
    k = 37
    row = performance.adhesion_table(REFERENCE, SIM.diameters[k], SIM.loads,
                                     reference_stress=1e6)
    assert row.values.shape == (1, 96)
    np.testing.assert_allclose(row.values[0], SIM.values[k], rtol=1e-12)
    f = np.geomspace(2.0, 5e4, 301)  # below, across and beyond the grid
    np.testing.assert_allclose(row.evaluate(SIM.diameters[k], f),
                               SIM.evaluate(SIM.diameters[k], f), rtol=1e-12)
    # any diameter reads the one row
    np.testing.assert_array_equal(row.evaluate(0.9, f), row.evaluate(0.05, f))


@settings(max_examples=60, deadline=None)
@given(sp=stress, sl=stress, i=st.integers(0, 96), j=st.integers(0, 95))
def test_rescaled_nodes_are_the_law_at_those_stresses(sp, sl, i, j):
    table = SIM.scaled(sp, sl)
    assert table.stress_perpendicular == sp and table.stress_parallel == sl
    law = _law(table.clamp_forces[j], table.diameters[i], sp, sl)
    assert table.values[i, j] == pytest.approx(law.adhesion_coefficient[0], rel=1e-9)
    assert table.depth[i, j] == pytest.approx(law.reference_depth[0], rel=1e-9)
    assert table.sum_frontal[i, j] == pytest.approx(law.sum_frontal_area[0], rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(sp=stress, sl=stress, d=st.floats(0.01, 1.2), log_f=st.floats(np.log(10.0),
                                                                      np.log(2e6)),
       k=st.floats(0.2, 5.0))
def test_per_sample_stresses_are_the_scaled_table(sp, sl, d, log_f, k):
    """Rescaling the query and rescaling the grid are one identity (off the nodes too,
    outside the grid too), and c_adh depends on (F_s, σ⊥, σ//) only through F_s/σ⊥ and
    σ///σ⊥ as the law does."""
    f = float(np.exp(log_f))
    scaled = SIM.scaled(sp, sl)
    direct = float(SIM.evaluate(d, f, sp, sl))
    assert direct == pytest.approx(scaled(d, f), rel=1e-12)
    assert float(SIM.evaluate(d, k * f, k * sp, k * sl)) == pytest.approx(direct, rel=1e-12)
    assert float(SIM.evaluate(d, f, sp, k * sl)) == pytest.approx(k * direct, rel=1e-12)


@settings(max_examples=150, deadline=None)
@given(d=diameter, log_q=log_load, sp=stress, sl=stress)
def test_simulator_grid_interpolation_error_is_bounded(d, log_q, sp, sl):
    f = float(np.exp(log_q)) * sp
    law = _law(f, d, sp, sl).adhesion_coefficient[0]
    assert abs(float(SIM.evaluate(d, f, sp, sl)) / law - 1.0) < 0.06


def test_simulator_grid_interpolation_error_distribution():
    rng = np.random.default_rng(11)
    n = 20_000
    d = rng.uniform(0.04, 1.0, n)
    q = np.exp(rng.uniform(np.log(Q_MIN), np.log(Q_MAX), n))
    law = _law(q * 1e6, d, 1e6, 1e6).adhesion_coefficient
    err = np.abs(SIM.evaluate(d, q * 1e6) / law - 1.0)
    assert err.max() < 0.06
    assert np.quantile(err, 0.99) < 0.01
    assert np.median(err) < 1e-9  # most cells are smooth (c_adh flat in the one-tip regime)


@settings(max_examples=100, deadline=None)
@given(roller=st.sampled_from([(UQ_ROLLER, 1e-4), (REFERENCE, 5e-4)]),
       trunk=st.sampled_from([0.1, 0.15, 0.3, 0.5, 0.8]), fraction=st.floats(1e-3, 1.5),
       sp=stress, sl=stress)
def test_uq_grid_interpolation_error_is_bounded(roller, trunk, fraction, sp, sl):
    """Below the capacity the rule's error, beyond it the law's saturation (F_e,max held,
    exact); the depth within 5 µm; the overload flag is the law's."""
    roller, bound = roller
    table = _uq_table(roller, trunk)
    f = fraction * float(table.capacity[0]) * sp
    law = _law(f, trunk, sp, sl, roller)
    res = table.state(trunk, f, sp, sl)
    tol = bound if fraction < 1.0 else 1e-12
    assert float(res.adhesion_coefficient) == pytest.approx(law.adhesion_coefficient[0],
                                                            rel=tol)
    assert float(res.max_feed_force) == pytest.approx(law.max_feed_force[0], rel=tol)
    assert abs(float(res.reference_depth) - law.reference_depth[0]) < 5e-6
    if abs(fraction - 1.0) > 1e-9:
        assert bool(res.body_contact) == bool(law.body_contact[0])


@settings(max_examples=60, deadline=None)
@given(d=diameter, a=log_load, b=log_load)
def test_depth_is_monotone_in_the_load_as_the_law(d, a, b):
    """h0 grows with F_s/σ⊥ (the law's ΣA_t is increasing in h0); so does the table's,
    on the simulator's grid and on a one-row grid."""
    lo, hi = sorted((float(np.exp(a)), float(np.exp(b))))
    for table, trunk in ((SIM, d), (_uq_table(REFERENCE, 0.3), None)):
        h = table.depth_at(np.array([lo, hi]), 1.0, trunk)
        assert h[0] <= h[1]


@settings(max_examples=80, deadline=None)
@given(d=diameter, a=st.floats(0.0, 1.0), b=st.floats(0.0, 1.0), sp=stress, sl=stress)
def test_feed_force_is_monotone_in_the_load_below_the_capacity(d, a, b, sp, sl):
    """Up to the spikes' capacity the law's F_e,max = σ//·ΣA_f(h0) grows with F_s; the
    table's too, up to 90 % of the smaller capacity of the two bracketing diameters (in
    the cell where the spikes bottom out c_adh falls steeply and the bilinear F_e,max may
    dip by the interpolation error)."""
    i, i1, _ = SIM._rows(np.asarray(d))
    top = 0.9 * min(SIM.capacity[i], SIM.capacity[i1]) * sp
    lo, hi = sorted((Q_MIN * sp + a * (top - Q_MIN * sp), Q_MIN * sp + b * (top - Q_MIN * sp)))
    c = SIM.evaluate(d, np.array([lo, hi]), sp, sl)
    assert c[0] * lo <= c[1] * hi * (1 + 1e-12)


@settings(max_examples=80, deadline=None)
@given(d=diameter, a=st.floats(0.0, 1.0), b=st.floats(0.0, 1.0), sp=stress, sl=stress)
def test_c_adh_falls_beyond_the_capacity_as_the_law(d, a, b, sp, sl):
    """Beyond the capacity the law's c_adh = σ//·ΣA_f(hs)/F_s falls as 1/F_s; the table's
    falls from the first load node past the capacity of both bracketing diameters, across
    the end of its grid (F_e,max held there)."""
    i, i1, _ = SIM._rows(np.asarray(d))
    start = SIM.loads[np.searchsorted(SIM.loads, max(SIM.capacity[i], SIM.capacity[i1]))]
    f0, f1 = start * sp, 10.0 * Q_MAX * sp
    lo, hi = sorted((f0 * (f1 / f0) ** a, f0 * (f1 / f0) ** b))
    c = SIM.evaluate(d, np.array([lo, hi]), sp, sl)
    assert c[1] <= c[0]


@pytest.mark.parametrize("k", [0, 40, 96])
def test_beyond_the_grid_the_table_is_the_saturated_law(k):
    """At a node diameter the last load is saturated (q = 3e-2 m² is 10x the largest
    capacity), so holding its F_e,max is the law's saturation: 1e-12."""
    d = SIM.diameters[k]
    f = Q_MAX * 1e6 * np.array([1.5, 4.0, 30.0])
    law = _law(f, np.full(3, d), 1e6, 1e6)
    assert law.body_contact.all()
    np.testing.assert_allclose(SIM.evaluate(d, f), law.adhesion_coefficient, rtol=1e-12)


def test_bad_grids_and_stresses_are_refused():
    with pytest.raises(ValueError, match="loads must be finite, > 0 and increasing"):
        performance.adhesion_table(REFERENCE, 0.3, [1e-4, 1e-5])
    with pytest.raises(ValueError, match="diameters must be finite"):
        performance.adhesion_table(REFERENCE, [0.3, 0.2], [1e-5, 1e-4])
    with pytest.raises(ValueError, match="loads must be a 1-D grid"):
        performance.adhesion_table(REFERENCE, 0.3, [1e-4])
    with pytest.raises(ValueError, match="both stress_perpendicular and stress_parallel"):
        SIM.evaluate(0.3, 1e4, 2e7)
    with pytest.raises(ValueError, match="stress_parallel"):
        SIM.evaluate(0.3, 1e4, 2e7, -1.0)
    with pytest.raises(ValueError, match="depth_at needs trunk_diameter"):
        SIM.depth_at(1e4, 2e7)


def _energised_by_evaluate(table, d, n0, k, iterations=4, floor=0.1):
    """The self-energised limits' fixed point written with :meth:`AdhesionTable.evaluate`
    (numpy, every station at once): the route the compiled one replaced."""
    c_static = table.evaluate(d, np.maximum(n0, 1.0))
    out = []
    for sense in (-1.0, 1.0):
        normal = n0
        for it in range(iterations):
            c = c_static if it == 0 else table.evaluate(d, np.maximum(normal, 1.0))
            normal = n0 / np.maximum(1.0 + sense * c * k, floor)
        out.append(np.where(n0 > 0, table.evaluate(d, np.maximum(normal, 1.0)) * normal, 0.0))
    return c_static, out[0], out[1]


def test_the_compiled_reading_and_the_energised_limits_are_evaluate_bit_for_bit():
    """The compiled loop's c_adh (:func:`headopt.sim.core.adhesion.adhesion_at`, through the
    reduced model's self-energised feed limits) gives :meth:`evaluate`'s numbers exactly:
    on and between the nodes, below and beyond the loads, clamps of 0 and below 1 N, gains
    that hit the floor, a NaN; for the simulator's table and a one-row one."""
    from headopt.sim.reduced.arms import _energised

    rng = np.random.default_rng(20261224)
    for table in (SIM, _uq_table(UQ_ROLLER, 0.3)):
        f_min, f_max = float(table.clamp_forces[0]), float(table.clamp_forces[-1])
        d = np.concatenate((table.diameters, rng.uniform(0.0, 1.2, 2000)))
        for f in (np.resize(table.clamp_forces, d.size),
                  np.exp(rng.uniform(np.log(0.1 * f_min), np.log(3.0 * f_max), d.size))):
            f = f.copy()
            f[:3] = (0.0, 0.5, np.nan)
            k = rng.uniform(-1.0, 3.0, d.size)  # c·k > 0.9 somewhere: the floor
            got = _energised(table, d, f, k)
            want = _energised_by_evaluate(table, d, f, k)
            for g, w in zip(got, want, strict=True):
                assert g.tobytes() == w.tobytes()


@settings(max_examples=300, deadline=None)
@given(x=st.one_of(st.floats(-1.0, 2.0e6), st.sampled_from([float(v) for v in SIM.clamp_forces])),
       near=st.integers(-5, 200))
def test_the_walk_from_a_near_cell_finds_the_binary_search_cell(x, near):
    """:func:`headopt.sim.core.adhesion.locate_near` gives :func:`locate`'s cell and weight
    to the bit from any starting cell (below, on and beyond the grid's nodes), and
    :func:`adhesion_near` :func:`adhesion_at`'s value."""
    from headopt.sim.core.adhesion import adhesion_at, adhesion_near, locate, locate_near

    grid = SIM.clamp_forces
    assert locate_near(grid, x, near) == locate(grid, x)
    c, i, j = adhesion_near(SIM.diameters, grid, np.ascontiguousarray(SIM.values), 0.3, x,
                            near, near)
    want = adhesion_at(SIM.diameters, grid, np.ascontiguousarray(SIM.values), 0.3, x)
    assert np.float64(c).tobytes() == np.float64(want).tobytes()
    assert (i, j) == (locate(SIM.diameters, 0.3)[0], locate(grid, x)[0])
