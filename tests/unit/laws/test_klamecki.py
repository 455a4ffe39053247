"""Klamecki's conical-asperity ploughing friction (paper §2.1, Fig. 4)."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.laws.klamecki import klamecki_forces, klamecki_friction_coefficient


def test_closed_form_hand_values():
    # α = 45°: cot α = 1, μ = 2/π · σt/σy
    assert klamecki_friction_coefficient(10e6, 20e6, math.pi / 4) == pytest.approx(
        1 / math.pi, rel=1e-14)
    # α = 60°: cot = 1/√3
    assert klamecki_friction_coefficient(30e6, 30e6, math.pi / 3) == pytest.approx(
        2 / math.pi / math.sqrt(3), rel=1e-14)


@settings(max_examples=50, deadline=None)
@given(st.floats(1e-5, 0.02), st.floats(0.05, 1.5), st.floats(1e6, 1e8), st.floats(1e6, 1e8),
       st.integers(1, 1000))
def test_mu_is_ratio_of_forces_at_any_depth(depth, alpha, s_t, s_y, n):
    """μ = T/N whatever the depth and the number of asperities (the conical limit)."""
    t, nrm = klamecki_forces(depth, alpha, s_t, s_y, n)
    d = 2 * depth * math.tan(alpha)
    assert t == pytest.approx(s_t * d * depth / 2 * n, rel=1e-13)  # triangle d·x/2
    assert nrm == pytest.approx(s_y * math.pi * d * d / 8 * n, rel=1e-13)  # half disc
    assert t / nrm == pytest.approx(klamecki_friction_coefficient(s_t, s_y, alpha), rel=1e-12)


def test_blunt_cone_limit_and_sharp_cone_growth():
    mu = klamecki_friction_coefficient(1.0, 1.0, np.array([0.1, 0.5, 1.0, 1.5]))
    assert np.all(np.diff(mu) < 0)  # blunter cone ploughs less
    # cot α -> (π/2 - α) near π/2: μ -> 0 linearly
    a = math.pi / 2 - 1e-4
    assert klamecki_friction_coefficient(1.0, 1.0, a) == pytest.approx(2 / math.pi * 1e-4,
                                                                       rel=1e-7)


def test_numpy_vs_casadi_and_gradient():
    st_, sy, a = ca.SX.sym("st"), ca.SX.sym("sy"), ca.SX.sym("a")
    mu = klamecki_friction_coefficient(st_, sy, a)
    fun = ca.Function("mu", [st_, sy, a], [mu, ca.gradient(mu, a)])
    for p in [(10e6, 20e6, 0.3), (24e6, 22e6, 1.1)]:
        v, g = fun(*p)
        assert float(v) == pytest.approx(klamecki_friction_coefficient(*p), rel=1e-12)
        h = 1e-6
        fd = (klamecki_friction_coefficient(p[0], p[1], p[2] + h)
              - klamecki_friction_coefficient(p[0], p[1], p[2] - h)) / (2 * h)
        assert float(g) == pytest.approx(fd, rel=1e-7)  # central FD, O(h²) ≈ 1e-12


@pytest.mark.parametrize("args, name", [
    ((-1.0, 1e6, 0.5), "stress_transverse"),
    ((1e6, 0.0, 0.5), "stress_yield"),
    ((1e6, 1e6, 0.0), "cone_half_angle"),
    ((1e6, 1e6, math.pi / 2), "cone_half_angle"),
    ((1e6, 1e6, float("nan")), "cone_half_angle"),
])
def test_bad_input_names_argument(args, name):
    with pytest.raises(ValueError, match=name):
        klamecki_friction_coefficient(*args)


def test_negative_depth_raises():
    with pytest.raises(ValueError, match="depth"):
        klamecki_forces(-1e-3, 0.5, 1e6, 1e6)
