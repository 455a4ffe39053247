"""Samplers: reproducible by seed, balanced designs, the right SALib layouts."""

import numpy as np
import pytest

from headopt import uq
from headopt.uq.testfunctions import ishigami_space


def _space(d=3):
    return uq.InputSpace([uq.Marginal(f"x{i}", "uniform", {"loc": 0.0, "scale": 1.0})
                          for i in range(d)])


@pytest.mark.parametrize("method,n", [("mc", 100), ("lhs", 100), ("sobol", 128)])
def test_same_seed_same_design_other_seed_other_design(method, n):
    a = uq.sample(_space(), n, 5, method=method)
    b = uq.sample(_space(), n, 5, method=method)
    c = uq.sample(_space(), n, 6, method=method)
    assert np.array_equal(a.u, b.u)
    assert not np.array_equal(a.u, c.u)
    assert a.root_seed == 5 and a.describe()["method"] == method


def test_monte_carlo_prefix_property():
    small = uq.sample(_space(), 100, 1)
    large = uq.sample(_space(), 1000, 1)
    assert np.array_equal(small.u, large.u[:100])


def test_latin_hypercube_has_one_point_per_stratum():
    n = 64
    s = uq.sample(_space(4), n, 2, method="lhs")
    for j in range(4):
        assert np.array_equal(np.sort(np.floor(s.u[:, j] * n)), np.arange(n))


def test_sobol_needs_a_power_of_two_and_is_balanced():
    with pytest.raises(ValueError, match="power of two"):
        uq.sample(_space(), 100, 1, method="sobol")
    s = uq.sample(_space(2), 256, 1, method="sobol")
    # a scrambled Sobol net puts exactly n/16 points in each 1/16 interval of a column
    for j in range(2):
        assert np.all(np.bincount(np.floor(s.u[:, j] * 16).astype(int), minlength=16) == 16)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="seed"):
        uq.sample(_space(), 10, -1)
    with pytest.raises(ValueError, match="n must"):
        uq.sample(_space(), 0, 1)
    with pytest.raises(ValueError, match="method"):
        uq.sample(_space(), 10, 1, method="halton")


def test_saltelli_layout_and_groups():
    s = uq.saltelli_sample(ishigami_space(), 64, 3)
    assert s.n == 64 * (2 * 3 + 2)
    s1 = uq.saltelli_sample(ishigami_space(), 64, 3, calc_second_order=False)
    assert s1.n == 64 * (3 + 2)
    grouped = ishigami_space().regroup({"x1x3": ["x1", "x3"]})
    g = uq.saltelli_sample(grouped, 64, 3)
    assert g.n == 64 * (2 * 2 + 2) and g.info["groups"] == ["x1x3", "x2"]


def test_morris_layout_and_tail():
    s = uq.morris_sample(ishigami_space(), 10, 4, num_levels=4, tail=0.05)
    assert s.n == 10 * (3 + 1)
    assert s.u.min() >= 0.05 - 1e-12 and s.u.max() <= 0.95 + 1e-12
    # one input moves per step of a trajectory
    steps = np.diff(s.u.reshape(10, 4, 3), axis=1)
    assert np.all((np.abs(steps) > 1e-12).sum(axis=2) == 1)


def test_sample_stream_matches_spawn():
    s = uq.sample(_space(), 4, 77)
    child = np.random.SeedSequence(77).spawn(2)[1].spawn(4)[3]
    assert np.array_equal(s.seed_sequence(3).generate_state(4), child.generate_state(4))
