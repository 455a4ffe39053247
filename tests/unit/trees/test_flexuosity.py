"""The graders' sweep metric on hand cases, and sweep classes on generated trunks."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.trees import Flexuosity, generate_population, load_species, sweep_cm_per_m
from headopt.trees.flexuosity import parse_sweep_class


def _line(z, wx, wy=None):
    wy = np.zeros_like(z) if wy is None else wy
    return np.column_stack([wx, wy, z])


def test_single_bow_parabola():
    # w = c z (L - z): one bend, deviation c L^2/4 over L -> c L / 4 [m/m]
    L, c = 10.0, 0.002
    z = np.linspace(0, L, 401)
    sweep = sweep_cm_per_m(_line(z, c * z * (L - z)))
    # tolerance: resampling at 5 cm and 10-degree directions (planar bend in x is exact)
    assert sweep == pytest.approx(100 * c * L / 4, rel=1e-3)


def test_s_bend_is_split_at_the_inflection():
    # A sin(2 pi z / L): two bends of L/2 with deviation A -> A / (L/2)
    L, A = 8.0, 0.03
    z = np.linspace(0, L, 801)
    sweep = sweep_cm_per_m(_line(z, A * np.sin(2 * np.pi * z / L)))
    # without the split the chord-based value would be 100*A/L = 0.375 cm/m
    assert sweep == pytest.approx(100 * A / (L / 2), rel=1e-2)


def test_direction_of_the_bend_does_not_matter():
    L, c = 10.0, 0.002
    z = np.linspace(0, L, 401)
    w = c * z * (L - z)
    a = sweep_cm_per_m(_line(z, w * np.cos(0.7), w * np.sin(0.7)))
    # worst-case under-read of 18 directions is 1 - cos(5 deg) = 0.4 %
    assert a == pytest.approx(100 * c * L / 4, rel=4e-3)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.2, 20.0), st.integers(0, 10_000))
def test_metric_is_homogeneous_of_degree_one(k, seed):
    rng = np.random.default_rng(seed)
    z = np.linspace(0, 12, 300)
    w = np.cumsum(rng.normal(0, 0.002, (300, 2)), axis=0)
    # deviation measured from the chord: scaling it leaves the chord (here the z axis) fixed
    w -= np.outer(z / z[-1], w[-1]) + w[0] * (1 - z / z[-1])[:, None]
    base = sweep_cm_per_m(_line(z, w[:, 0], w[:, 1]))
    scaled = sweep_cm_per_m(_line(z, k * w[:, 0], k * w[:, 1]))
    assert scaled == pytest.approx(k * base, rel=1e-9)


def test_straight_stem_has_no_sweep():
    z = np.linspace(0, 10, 50)
    assert sweep_cm_per_m(_line(z, 0 * z)) == 0.0


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="points"):
        sweep_cm_per_m(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="sweep_class"):
        parse_sweep_class("medium")
    with pytest.raises(ValueError, match="degree"):
        Flexuosity(degree=-1)


@pytest.mark.parametrize("sweep_class", ["<=2", "2-4", ">4"])
def test_requested_sweep_class_is_met(sweep_class):
    lo, hi = parse_sweep_class(sweep_class)
    trees = generate_population(load_species("oak"), 40, 2026, sweep_class=sweep_class,
                                levels=1)
    # the metric is recomputed here from the exported centreline, independent of the
    # value the generator recorded
    measured = np.array([sweep_cm_per_m(t.stem_points[: _section_end(t)]) for t in trees])
    inside = (measured >= lo) & (measured <= hi)
    assert inside.mean() >= 0.95
    np.testing.assert_allclose(measured, [t.sweep_cm_per_m for t in trees], rtol=1e-9)


def _section_end(tree):
    # the generator measures from the butt to the first fork or the 7 cm top
    length = tree.grown.sweep_section_m
    chord = np.linalg.norm(tree.stem_points - tree.stem_points[0], axis=1)
    return int(np.argmin(np.abs(chord - length))) + 1


def test_flexuosity_degree_increases_sweep():
    spec = load_species("beech")
    low = generate_population(spec, 30, 5, levels=1, flexuosity=Flexuosity(degree=0.5))
    high = generate_population(spec, 30, 5, levels=1, flexuosity=Flexuosity(degree=4.0))
    assert np.median([t.sweep_cm_per_m for t in high]) > 2 * np.median(
        [t.sweep_cm_per_m for t in low])
