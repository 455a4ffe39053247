"""Tests of headopt.laws.strength.

Tolerances: closed forms 1e-13 relative (round-off); the numeric section route (midpoint
rule over 200 000 strips of the thickness) errs by O(1/n²) ≈ 1e-10 relative, so 1e-8;
numpy vs CasADi 1e-12 relative; gradients vs central differences 1e-6 relative.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.laws.delimbing import KnifeGeometry
from headopt.laws.strength import (
    blade_bending_stress,
    blade_second_moment,
    blade_section_modulus,
    frontal_area_lever_arm,
    spike_root_bending_stress,
    spike_section_modulus,
)

DEG = math.pi / 180.0


def knife(web=0.004, rib=0.0, pitch=0.0, width=0.0, blade_width=0.06, length=0.12):
    return KnifeGeometry(10 * DEG, 30 * DEG, 50 * DEG, thickness=web, rib_pitch=pitch,
                         rib_width=width, rib_thickness=rib, width=blade_width, length=length)


def numeric_section(k: KnifeGeometry, n=100_000):
    """Independent route: integrate the section strip by strip across the thickness.

    Midpoint strips on [0, e] (breadth 1 per unit width) and [e, e_rib] (breadth w/λ):
    the step in breadth falls on a strip boundary, so the rule errs by O(1/n²).
    """
    e, er = k.thickness, max(k.rib_thickness, k.thickness)
    phi = k.rib_width / k.rib_pitch if k.rib_pitch > 0 else 0.0
    y = np.concatenate([(np.arange(n) + 0.5) / n * e, e + (np.arange(n) + 0.5) / n * (er - e)])
    dy = np.concatenate([np.full(n, e / n), np.full(n, (er - e) / n)])
    breadth = np.where(np.arange(2 * n) < n, 1.0, phi)
    area = np.sum(breadth * dy)
    y_bar = np.sum(breadth * y * dy) / area
    inertia = k.width * np.sum(breadth * (y - y_bar) ** 2 * dy)
    top = er if phi > 0 else e
    return inertia, inertia / max(y_bar, top - y_bar)


def test_plain_blade_by_hand():
    # width 60 mm, e = 8 mm: Z = 60·8²/6 = 640 mm³; F = 20 kN at 120 mm:
    # M = 2400 N·m, σ = 2400 / 640e-9 = 3.75e9 Pa (a plate this thin must not take it flat)
    k = knife(web=0.008)
    assert blade_section_modulus(k) == pytest.approx(640e-9, rel=1e-13)
    assert blade_bending_stress(20e3, k) == pytest.approx(3.75e9, rel=1e-13)
    assert blade_bending_stress(20e3, k, lever_arm=0.06) == pytest.approx(1.875e9, rel=1e-13)


def test_ribbed_blade_by_hand():
    # web 4 mm, ribs 8 mm total (h = 4 mm), w/λ = 6/20 = 0.3, per unit width:
    #   area = 4 + 0.3·4 = 5.2 mm;  ȳ = (0.5·16 + 0.3·4·6)/5.2 = (8 + 7.2)/5.2 = 2.9230769 mm
    #   I' = 64/12 + 4·(2.9230769-2)² + 0.3·(64/12 + 4·(6-2.9230769)²)
    #      = 5.3333333 + 3.4082840 + 0.3·(5.3333333 + 37.869822) = 21.702564 mm³
    #   c = max(2.9230769, 8 - 2.9230769) = 5.0769231 mm
    #   Z = 60·21.702564/5.0769231 = 256.48485 mm³
    k = knife(web=0.004, rib=0.008, pitch=0.02, width=0.006)
    assert blade_section_modulus(k) == pytest.approx(256.48485e-9, rel=1e-7)


@settings(max_examples=40, deadline=None)
@given(web=st.floats(0.001, 0.01), extra=st.floats(0.0, 0.012), pitch=st.floats(0.005, 0.05),
       frac=st.floats(0.05, 1.0))
def test_ribs_raise_the_second_moment(web, extra, pitch, frac):
    ribbed = knife(web=web, rib=web + extra, pitch=pitch, width=frac * pitch)
    bare = knife(web=web)
    full = knife(web=web + extra)
    inertia = blade_second_moment(ribbed)
    assert blade_second_moment(bare) * (1 - 1e-12) <= inertia
    assert inertia <= blade_second_moment(full) * (1 + 1e-12)
    assert blade_section_modulus(ribbed) <= blade_section_modulus(full) * (1 + 1e-12)
    num_i, num_z = numeric_section(ribbed)
    assert inertia == pytest.approx(num_i, rel=1e-8)
    assert blade_section_modulus(ribbed) == pytest.approx(num_z, rel=1e-8)


def test_ribs_of_useful_size_raise_the_section_modulus_and_stubs_may_not():
    # web 4 mm; ribs 8 mm total, 6 mm wide at 20 mm pitch: Z 256.5 > 160 mm³ (bare web)
    assert blade_section_modulus(knife(web=0.004, rib=0.008, pitch=0.02, width=0.006)) > (
        blade_section_modulus(knife(web=0.004)))
    # a 0.5 mm high, 2 mm wide stub: the rib tip becomes the extreme fibre, Z drops
    stub = knife(web=0.004, rib=0.0045, pitch=0.02, width=0.002)
    assert blade_second_moment(stub) > blade_second_moment(knife(web=0.004))
    assert blade_section_modulus(stub) < blade_section_modulus(knife(web=0.004))


def test_full_width_ribs_equal_a_plain_plate():
    ribbed = knife(web=0.004, rib=0.009, pitch=0.02, width=0.02)
    assert blade_section_modulus(ribbed) == pytest.approx(
        blade_section_modulus(knife(web=0.009)), rel=1e-13)


def test_spike_by_hand():
    # 22 mm spike, 1.5 kN at 10 mm: Z = π·22³/32 = 1045.3650 mm³,
    # σ = 1500·0.010 / 1045.3650e-9 = 14.349056 MPa
    assert spike_section_modulus(0.022) == pytest.approx(1045.3650e-9, rel=1e-7)
    assert spike_root_bending_stress(1500.0, 0.022, 0.010) == pytest.approx(14.349056e6,
                                                                             rel=1e-7)


def test_lever_arm_to_frontal_area_centroid():
    hs, h = 0.014, 0.009
    # rectangle A_f = d·y: centroid at h/2 below the tip → arm = hs - h/2
    assert frontal_area_lever_arm(h, hs, lambda y: 0.02 * y) == pytest.approx(hs - h / 2,
                                                                               rel=1e-14)
    # triangle (width ∝ depth, A_f ∝ y²): centroid 2h/3 below the tip → arm = hs - 2h/3
    assert frontal_area_lever_arm(h, hs, lambda y: 3.0 * y**2) == pytest.approx(
        hs - 2 * h / 3, rel=1e-14)
    # CasADi: symbolic depth
    hsym = ca.SX.sym("h")
    f = ca.Function("arm", [hsym], [frontal_area_lever_arm(hsym, hs, lambda y: 3.0 * y**2)])
    assert float(f(h)) == pytest.approx(hs - 2 * h / 3, rel=1e-13)


def test_lever_arm_of_an_elliptical_spike_against_quadrature():
    # the feeding law's A_f (cap ~ y^1.5 near the tip, rectangle beyond a_f = R tan φ1):
    # with the breakpoint the split rule is exact to round-off; scipy quad (1e-13) is the
    # independent route, so 1e-12 relative
    from scipy.integrate import quad

    from headopt.laws.feeding import spike_frontal_area

    hs, d, phi1 = 0.014, 0.022, 30 * DEG
    a_f = d / 2 * math.tan(phi1)

    def area(y):
        return spike_frontal_area(y, d, hs, phi1, 60 * DEG)

    for h in (0.003, 0.009, 0.014):
        integral, _ = quad(lambda y: float(area(y)), 0, h, points=[a_f] if a_f < h else None,
                           epsabs=0, epsrel=1e-13, limit=200)
        ref = hs - h + integral / float(area(h))
        got = frontal_area_lever_arm(h, hs, area, breakpoint=a_f)
        assert got == pytest.approx(ref, rel=1e-12)
        assert hs - h < got < hs
    # without the breakpoint the kink costs accuracy but stays within 1e-5 (16 nodes)
    assert frontal_area_lever_arm(0.014, hs, area) == pytest.approx(
        frontal_area_lever_arm(0.014, hs, area, breakpoint=a_f), rel=1e-5)


def test_lever_arm_with_the_nodes_at_once_is_the_same_number():
    # the law on all the nodes of a piece in one call: elementwise the same areas, summed
    # in the same order, so every bit equal (with and without the breakpoint); symbolic
    # depths take the one-call-per-node route whatever is asked
    from headopt.laws.feeding import spike_frontal_area

    hs, d, phi1 = 0.014, 0.022, 30 * DEG
    a_f = d / 2 * math.tan(phi1)

    def area(y):
        return spike_frontal_area(y, d, hs, phi1, 60 * DEG)

    for h in np.linspace(1e-4, hs, 57).tolist():
        for bp in (None, a_f):
            one = frontal_area_lever_arm(h, hs, area, breakpoint=bp)
            once = frontal_area_lever_arm(h, hs, area, breakpoint=bp, at_once=True)
            assert np.float64(once).tobytes() == np.float64(one).tobytes()
    hsym = ca.SX.sym("h")
    f = ca.Function("arm", [hsym], [frontal_area_lever_arm(hsym, hs, area, breakpoint=a_f,
                                                           at_once=True)])
    assert float(f(0.009)) == pytest.approx(
        frontal_area_lever_arm(0.009, hs, area, breakpoint=a_f), rel=1e-13)


def test_numpy_casadi_and_gradients():
    x = ca.SX.sym("x", 5)  # force, web, rib, rib width, spike diameter
    k_sym = KnifeGeometry(10 * DEG, 30 * DEG, 50 * DEG, thickness=x[1], rib_pitch=0.02,
                          rib_width=x[3], rib_thickness=x[2], width=0.06, length=0.12)
    out = ca.vertcat(blade_bending_stress(x[0], k_sym),
                     spike_root_bending_stress(x[0], x[4], 0.008))
    fun = ca.Function("s", [x], [out, ca.jacobian(out, x)])
    x0 = np.array([12e3, 0.004, 0.008, 0.006, 0.02])

    def numeric(v):
        k = knife(web=v[1], rib=v[2], pitch=0.02, width=v[3])
        return np.array([blade_bending_stress(v[0], k), spike_root_bending_stress(v[0], v[4],
                                                                                 0.008)])

    val, jac = fun(x0)
    assert np.allclose(np.asarray(val).ravel(), numeric(x0), rtol=1e-12, atol=0)
    fd = np.empty((2, 5))
    for i in range(5):
        h = 1e-6 * x0[i]
        up, dn = x0.copy(), x0.copy()
        up[i] += h
        dn[i] -= h
        fd[:, i] = (numeric(up) - numeric(dn)) / (2 * h)
    assert np.allclose(np.asarray(jac), fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_vectorised():
    forces = np.array([1e3, 5e3, 2e4])
    s = blade_bending_stress(forces, knife())
    assert s.shape == (3,) and np.allclose(s / forces, s[0] / forces[0], rtol=1e-15)
    d = np.array([0.016, 0.02, 0.022])
    assert spike_root_bending_stress(1e3, d, 0.01).shape == (3,)


@pytest.mark.parametrize("call,name", [
    (lambda: blade_bending_stress(-1.0, knife()), "force"),
    (lambda: blade_bending_stress(1.0, knife(), lever_arm=-0.1), "lever_arm"),
    (lambda: spike_root_bending_stress(1.0, -0.02, 0.01), "spike_diameter"),
    (lambda: spike_root_bending_stress(1.0, 0.02, 0.0), "lever_arm"),
    (lambda: spike_root_bending_stress(np.nan, 0.02, 0.01), "force"),
    (lambda: frontal_area_lever_arm(0.02, 0.014, lambda y: y), "depth"),
    (lambda: frontal_area_lever_arm(-0.002, 0.014, lambda y: y), "depth"),
])
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()
