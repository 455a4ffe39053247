"""Tests of headopt.laws.wood (Wood Handbook Eq. 5-3, green density).

Tolerances: closed forms 1e-13 relative (a pow and a log of round-off size);
numpy vs CasADi 1e-12 relative; gradients vs central differences 1e-6 relative.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.laws.wood import green_density, moisture_adjusted_property, moisture_factor
from headopt.params import load_parameter_set


def test_white_oak_compression_parallel_by_hand():
    # Table 5-3a, white oak: P12 = 51.3 MPa, Pg = 24.5 MPa, Mp = 25 % (Table 5-13 default).
    # At M = 18 %: exponent (12-18)/(25-12) = -0.4615385;
    #   (51.3/24.5)^-0.4615385 = 2.0938776^-0.4615385 = exp(-0.4615385·0.7390176)
    #   = exp(-0.3410851) = 0.7109984  →  P = 51.3·0.7109984 = 36.474219 MPa
    p = moisture_adjusted_property(51.3e6, 24.5e6, 0.18, 0.25)
    assert p == pytest.approx(36.474219e6, rel=1e-7)


def test_limits_and_continuity():
    p12, pg, mp = 51.3e6, 24.5e6, 0.25
    assert moisture_adjusted_property(p12, pg, 0.12, mp) == pytest.approx(p12, rel=1e-14)
    assert moisture_adjusted_property(p12, pg, mp, mp) == pytest.approx(pg, rel=1e-14)
    for m in (0.26, 0.5, 1.2):
        assert moisture_adjusted_property(p12, pg, m, mp) == pytest.approx(pg, rel=1e-14)
    below = moisture_adjusted_property(p12, pg, mp * (1 - 1e-12), mp)
    assert below == pytest.approx(pg, rel=1e-10)
    assert moisture_factor(0.12, 2.0, mp) == pytest.approx(2.0, rel=1e-14)


def test_with_the_shipped_tables():
    dry = load_parameter_set("wood_handbook_dry")
    green = load_parameter_set("wood_handbook_green")
    for species in ("white_oak", "northern_red_oak", "american_beech", "sugar_maple",
                    "white_ash", "black_cherry", "yellow_poplar"):
        for prop in ("modulus_of_rupture", "modulus_of_elasticity", "compression_parallel",
                     "compression_perpendicular", "shear_parallel"):
            p12 = dry[f"species.{species}.{prop}"]
            pg = green[f"species.{species}.{prop}"]
            assert p12 > pg  # dry wood is stronger: the law then decreases with moisture
            mp = green[f"species.{species}.fibre_saturation_moisture"]
            m = np.linspace(0.05, 0.4, 36)
            p = moisture_adjusted_property(p12, pg, m, mp)
            assert np.all(np.diff(p) <= 0) and np.all(np.isfinite(p))


@settings(max_examples=60, deadline=None)
@given(p12=st.floats(1e6, 2e8), ratio=st.floats(1.0, 3.0), m=st.floats(0.0, 1.5),
       mp=st.floats(0.2, 0.35))
def test_property_between_green_and_extrapolated(p12, ratio, m, mp):
    pg = p12 / ratio
    p = moisture_adjusted_property(p12, pg, m, mp)
    assert np.isfinite(p) and p >= pg * (1 - 1e-12)
    if m >= 0.12:
        assert p <= p12 * (1 + 1e-12)


def test_green_density():
    # oak: SG 0.60 (green volume), MC 80 % → 0.60·1000·1.8 = 1080 kg/m³ (Wood Handbook)
    assert green_density(0.60, 0.80) == pytest.approx(1080.0, rel=1e-15)
    oak = load_parameter_set("wood_handbook_green")
    assert green_density(oak["species.white_oak.specific_gravity"], 0.8) == pytest.approx(
        oak["fresh_oak_density"], rel=1e-12)
    assert green_density(np.array([0.4, 0.6]), 0.5).shape == (2,)


def test_numpy_casadi_and_gradients():
    x = ca.SX.sym("x", 3)  # moisture, fibre saturation, SG
    out = ca.vertcat(moisture_adjusted_property(51.3e6, 24.5e6, x[0], x[1]),
                     green_density(x[2], x[0]))
    fun = ca.Function("w", [x], [out, ca.jacobian(out, x)])
    for x0 in ([0.08, 0.25, 0.6], [0.2, 0.27, 0.5], [0.4, 0.25, 0.55]):
        x0 = np.array(x0)

        def numeric(v):
            return np.array([moisture_adjusted_property(51.3e6, 24.5e6, v[0], v[1]),
                             green_density(v[2], v[0])])

        val, jac = fun(x0)
        assert np.allclose(np.asarray(val).ravel(), numeric(x0), rtol=1e-12, atol=0)
        fd = np.empty((2, 3))
        for i in range(3):
            h = 1e-6 * x0[i]
            up, dn = x0.copy(), x0.copy()
            up[i] += h
            dn[i] -= h
            fd[:, i] = (numeric(up) - numeric(dn)) / (2 * h)
        assert np.allclose(np.asarray(jac), fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("call,name", [
    (lambda: moisture_adjusted_property(-1.0, 1.0, 0.1, 0.25), "value_12"),
    (lambda: moisture_adjusted_property(1.0, 0.0, 0.1, 0.25), "value_green"),
    (lambda: moisture_adjusted_property(2.0, 1.0, -0.1, 0.25), "moisture"),
    (lambda: moisture_adjusted_property(2.0, 1.0, 0.1, 0.1), "fibre_saturation"),
    (lambda: moisture_adjusted_property(2.0, 1.0, np.nan, 0.25), "moisture"),
    (lambda: green_density(0.0, 0.5), "specific_gravity"),
    (lambda: green_density(0.5, -0.5), "moisture_content"),
])
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()
