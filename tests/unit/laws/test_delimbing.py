"""Tests of headopt.laws.delimbing (paper Eq. 3-4).

Tolerances:
* closed-form identities (chord at mid-depth, whole ellipse): 1e-13 relative, a few ulps
  of round-off through sqrt/arcsin;
* numpy vs CasADi: 1e-12 relative to max(|value|, scale), where scale is the size of the
  quantity over the branch (e.g. the whole ellipse area for A_xeq). Near the ends the
  values go to 0 and a relative comparison of two independent libm calls is meaningless;
* CasADi gradients vs central differences with step 1e-6 relative: truncation error
  O(h²) ≈ 1e-12 and round-off ≈ 1e-16/1e-6 = 1e-10, so 1e-6 relative is a safe bound;
* energies vs scipy quad: 1e-9 relative (quad's own accuracy with breakpoints).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from headopt.laws.delimbing import (
    CuttingCoefficients,
    KnifeGeometry,
    blade_thickness,
    branch_section_axes,
    cut_area_x,
    cut_area_z,
    cut_energy,
    cutting_coefficients,
    cutting_force,
    equivalent_edge_length,
    rib_cover_length,
)
from headopt.params import load_parameter_set

DEG = math.pi / 180.0
# Table 2 of the paper in SI: 7.76 N/mm², 182.09 N/mm², 85.27 N/mm.
K_TABLE2 = CuttingCoefficients(7.76e6, 182.09e6, 85.27e3)


def plain_knife(thickness=0.006, beta=30.0):
    return KnifeGeometry(10 * DEG, beta * DEG, (80.0 - beta) * DEG, thickness=thickness,
                         width=0.06, length=0.12)


def ribbed_knife(web=0.003, rib=0.008, pitch=0.02, width=0.006, beta=30.0):
    return KnifeGeometry(10 * DEG, beta * DEG, (80.0 - beta) * DEG, thickness=web,
                         rib_pitch=pitch, rib_width=width, rib_thickness=rib,
                         width=0.06, length=0.12)


KNIVES = {"plain": plain_knife(), "ribbed": ribbed_knife()}
VARIANTS = [  # (knife name, rib_offset, cap_smoothing)
    ("plain", None, 0.0), ("plain", None, 0.0005), ("ribbed", None, 0.0),
    ("ribbed", 0.0037, 0.0), ("ribbed", 0.011, 0.001),
]


# ---------------------------------------------------------------------------
# closed-form identities
# ---------------------------------------------------------------------------

SIZES = [(0.04, 0.04), (0.04 / math.sin(45 * DEG), 0.04), (0.2, 0.03), (0.01, 0.05)]


@pytest.mark.parametrize("a_par,a_perp", SIZES)
def test_chord_at_mid_depth_is_perpendicular_axis(a_par, a_perp):
    assert equivalent_edge_length(a_par / 2, a_par, a_perp) == pytest.approx(a_perp, rel=1e-13)
    assert equivalent_edge_length(0.0, a_par, a_perp) == 0.0
    assert equivalent_edge_length(a_par, a_par, a_perp) == 0.0


@pytest.mark.parametrize("a_par,a_perp", SIZES)
def test_segment_area_ends_and_middle(a_par, a_perp):
    whole = math.pi * a_par * a_perp / 4
    assert cut_area_x(a_par, a_par, a_perp) == pytest.approx(whole, rel=1e-13)
    assert cut_area_x(a_par / 2, a_par, a_perp) == pytest.approx(whole / 2, rel=1e-13)
    assert cut_area_x(0.0, a_par, a_perp) == 0.0


@pytest.mark.parametrize("a_par,a_perp", SIZES)
def test_segment_area_against_textbook_formula_and_quadrature(a_par, a_perp):
    # textbook: segment of depth p of an ellipse (a, b): ab (acos u - u sqrt(1-u²)), u = 1-p/a
    a, b = a_par / 2, a_perp / 2
    whole = math.pi * a * b
    for frac in [1e-6, 1e-3, 0.004, 0.0101, 0.05, 0.3, 0.5, 0.77, 0.995, 1 - 1e-7]:
        p = frac * a_par
        u = 1 - p / a
        ref = a * b * (math.acos(u) - u * math.sqrt(1 - u * u))
        got = float(cut_area_x(p, a_par, a_perp))
        # the textbook form cancels near u = ±1: its round-off is ~ ab·ε/sqrt(1-u²)
        # (≈ 1e-13·ab at frac = 1e-6), so allow 1e-12·ab absolute besides 1e-12 relative
        assert abs(got - ref) <= 1e-12 * max(abs(ref), a * b)
        # independent route: A_xeq = ∫ L_eq dp
        integral, _ = quad(lambda q: float(equivalent_edge_length(q, a_par, a_perp)), 0, p,
                           epsabs=0, epsrel=1e-12, limit=200)
        assert got == pytest.approx(integral, rel=1e-9, abs=1e-15 * whole)


def test_series_branch_joins_closed_form_continuously():
    a_par, a_perp = 0.05, 0.04
    switch = 1e-3 * a_par  # _SERIES_SWITCH in x = q / Φ//
    below = float(cut_area_x(switch * (1 - 1e-12), a_par, a_perp))
    above = float(cut_area_x(switch * (1 + 1e-12), a_par, a_perp))
    # the true change over 2e-12 relative of p is ~ 1.5 * 2e-12 relative of the area
    assert above == pytest.approx(below, rel=1e-11)


def test_section_axes_from_insertion_angle():
    assert branch_section_axes(0.04, math.pi / 2) == pytest.approx((0.04, 0.04), rel=1e-15)
    a_par, a_perp = branch_section_axes(0.04, 45 * DEG)
    assert a_par == pytest.approx(0.04 * math.sqrt(2), rel=1e-14)
    assert a_perp == 0.04
    # vectorised: one diameter, many angles
    a_par, a_perp = branch_section_axes(0.03, np.array([30, 60, 90]) * DEG)
    assert np.allclose(a_par, 0.03 / np.sin(np.array([30, 60, 90]) * DEG), rtol=1e-15)
    assert np.shape(a_perp) == (3,)


# ---------------------------------------------------------------------------
# hand computations: 40 mm branch at 90° and at 45°
# ---------------------------------------------------------------------------


def test_forty_mm_branch_at_90_degrees_by_hand():
    # Φ = 40 mm, θ_b = 90°  →  Φ// = Φ⊥ = 40 mm (a circle, a = b = 20 mm).
    # Knife: β = 30°, e = 6 mm, tan 30° = 0.5773503.  Edge at p = 10 mm:
    #   L_eq = 2·(40/40)·sqrt(10·30) = 2·17.320508 = 34.641016 mm
    #   A_xeq: u = 1 - 10/20 = 0.5, A = 20·20·(acos 0.5 - 0.5·sqrt(0.75))
    #        = 400·(1.0471976 - 0.4330127) = 400·0.6141848 = 245.67396 mm²
    #   thickness = min(10·0.5773503, 6) = 5.773503 mm (below the cap)
    #   A_zeq = 34.641016·5.773503 = 200.00000 mm²
    #   F = 7.76·245.67396 + 182.09·200.00000 + 85.27·34.641016
    #     = 1906.4299 + 36418.000 + 2953.8395 = 41278.269 N
    a_par, a_perp = branch_section_axes(0.040, 90 * DEG)
    knife = plain_knife(0.006)
    p = 0.010
    assert equivalent_edge_length(p, a_par, a_perp) == pytest.approx(34.641016e-3, rel=1e-7)
    assert cut_area_x(p, a_par, a_perp) == pytest.approx(245.67396e-6, rel=1e-7)
    assert cut_area_z(p, a_par, a_perp, knife) == pytest.approx(200.00000e-6, rel=1e-7)
    assert cutting_force(p, a_par, a_perp, knife, K_TABLE2) == pytest.approx(41278.269, rel=1e-7)
    # At p = 20 mm the wedge (11.547 mm) is capped at e = 6 mm:
    #   L_eq = 40 mm, A_xeq = π·40·40/8 = 628.31853 mm², A_zeq = 40·6 = 240 mm²
    #   F = 7.76·628.31853 + 182.09·240 + 85.27·40 = 4875.7518 + 43701.6 + 3410.8 = 51988.152 N
    assert cutting_force(0.020, a_par, a_perp, knife, K_TABLE2) == pytest.approx(51988.152,
                                                                                  rel=1e-7)


def test_forty_mm_branch_at_45_degrees_by_hand():
    # Φ = 40 mm, θ_b = 45°  →  Φ// = 40/sin 45° = 56.568542 mm, Φ⊥ = 40 mm.
    # Edge at p = 10 mm:
    #   L_eq = 2·(40/56.568542)·sqrt(10·46.568542) = 1.4142136·21.579746 = 30.518369 mm
    #   A_xeq: a = 28.284271, b = 20, u = 1 - 10/28.284271 = 0.6464466,
    #          sqrt(1-u²) = 0.7629592, acos u = 0.8678785,
    #          A = 565.68542·(0.8678785 - 0.6464466·0.7629592) = 565.68542·0.3746661
    #            = 211.94316 mm²
    #   A_zeq = 30.518369·min(5.773503, 6) = 176.19789 mm²
    #   F = 7.76·211.94316 + 182.09·176.19789 + 85.27·30.518369
    #     = 1644.6789 + 32083.873 + 2602.3013 = 36330.853 N
    a_par, a_perp = branch_section_axes(0.040, 45 * DEG)
    knife = plain_knife(0.006)
    p = 0.010
    assert a_par == pytest.approx(56.568542e-3, rel=1e-7)
    assert equivalent_edge_length(p, a_par, a_perp) == pytest.approx(30.518369e-3, rel=1e-7)
    assert cut_area_x(p, a_par, a_perp) == pytest.approx(211.94316e-6, rel=1e-7)
    assert cut_area_z(p, a_par, a_perp, knife) == pytest.approx(176.19789e-6, rel=1e-7)
    assert cutting_force(p, a_par, a_perp, knife, K_TABLE2) == pytest.approx(36330.853, rel=1e-7)
    # Severed at p = Φ//: L_eq = 0, A_zeq = 0, A_xeq = whole ellipse π·56.568542·40/4
    #   = 1777.1532 mm², so F = 7.76·1777.1532 = 13790.709 N.
    assert cutting_force(a_par, a_par, a_perp, knife, K_TABLE2) == pytest.approx(13790.709,
                                                                                  rel=1e-7)


def test_ribbed_knife_by_hand():
    # 40 mm at 90°, p = 20 mm: L_eq = 40 mm; wedge 11.547 mm → web capped 3 mm, rib 8 mm.
    # Ribs of pitch 20, width 6 mm.  Mean over offsets: cover = 40·6/20 = 12 mm,
    #   A_zeq = 3·(40 - 12) + 8·12 = 84 + 96 = 180 mm².
    # Offset 0 (branch centred on a rib): chord u ∈ [-20, 20] covers ribs at u = -20 (half,
    # [-20,-17]), 0 ([-3,3]) and 20 (half, [17,20]): cover = 3 + 6 + 3 = 12 mm → 180 mm².
    # Offset 10 mm (centred between ribs): chord [-10, 30] covers [-3,3] and [17,23]: 12 mm.
    # Offset 0 at p = 10 mm (L = 34.641016, half 17.320508): ribs [-3,3] and the ends
    #   [-17.320508,-17] and [17,17.320508]: cover = 6 + 2·0.320508 = 6.641016 mm.
    #   wedge 5.773503 mm → web 3, rib 5.773503:
    #   A_zeq = 3·(34.641016 - 6.641016) + 5.773503·6.641016 = 84 + 38.341925 = 122.34192 mm²
    knife = ribbed_knife()
    d = 0.04
    assert cut_area_z(0.02, d, d, knife) == pytest.approx(180e-6, rel=1e-12)
    assert cut_area_z(0.02, d, d, knife, rib_offset=0.0) == pytest.approx(180e-6, rel=1e-12)
    assert cut_area_z(0.02, d, d, knife, rib_offset=0.01) == pytest.approx(180e-6, rel=1e-12)
    assert rib_cover_length(0.01, d, d, knife, rib_offset=0.0) == pytest.approx(6.641016e-3,
                                                                               rel=1e-7)
    assert cut_area_z(0.01, d, d, knife, rib_offset=0.0) == pytest.approx(122.34192e-6, rel=1e-7)


# ---------------------------------------------------------------------------
# continuity, non-negativity, no NaN
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name,offset,smoothing", VARIANTS)
@pytest.mark.parametrize("angle", [90.0, 35.0])
def test_force_is_continuous_nonnegative_and_finite(name, offset, smoothing, angle):
    knife = KNIVES[name]
    a_par, a_perp = branch_section_axes(0.05, angle * DEG)
    n = 200_001
    p = np.linspace(0.0, a_par, n)
    f = cutting_force(p, a_par, a_perp, knife, K_TABLE2, rib_offset=offset,
                      cap_smoothing=smoothing)
    assert np.all(np.isfinite(f))
    assert np.all(f >= 0)
    # Modulus of continuity on a grid of step h: L_eq = c·sqrt(g), g = p(Φ//-p) changes by
    # at most Φ//·h, so |ΔL| <= c·sqrt(Φ//·h) with c = 2Φ⊥/Φ//; |ΔA_x| <= Φ⊥·h;
    # |ΔA_z| <= e_max·|ΔL| + Φ⊥·tanβ·h (the rib cover moves at most with L).
    # A jump of the force law would exceed this bound (it shrinks like sqrt(h)).
    h = a_par / (n - 1)
    c = 2 * a_perp / a_par
    e_max = max(knife.thickness, knife.rib_thickness)
    d_l = c * math.sqrt(a_par * h)
    bound = (K_TABLE2.k_edge * d_l + K_TABLE2.k_x * a_perp * h
             + K_TABLE2.k_z * (e_max * d_l + a_perp * math.tan(knife.sharpness_angle) * h))
    assert np.max(np.abs(np.diff(f))) <= bound


def test_no_nan_at_the_ends_on_both_backends():
    knife = ribbed_knife()
    a_par, a_perp = 0.06, 0.04
    for p in (0.0, a_par):
        for offset in (None, 0.003):
            vals = [equivalent_edge_length(p, a_par, a_perp), cut_area_x(p, a_par, a_perp),
                    cut_area_z(p, a_par, a_perp, knife, rib_offset=offset),
                    cutting_force(p, a_par, a_perp, knife, K_TABLE2, rib_offset=offset)]
            assert all(np.isfinite(v) for v in vals)
    # CasADi: the area's gradient at the ends is the chord (0); the force's gradient at
    # p = 0 is infinite only through L_eq (true slope of a sqrt), never NaN.
    ps = ca.SX.sym("p")
    fn = ca.Function("g", [ps], [ca.gradient(cut_area_x(ps, a_par, a_perp), ps),
                                 cut_area_x(ps, a_par, a_perp)])
    for p in (0.0, a_par):
        grad, val = (float(v) for v in fn(p))
        # true slope 0; the sqrt floor (1e-300 under the root) leaves ~1e-150
        assert abs(grad) < 1e-100 and math.isfinite(val)


def test_vectorised_over_depth_and_branch_sizes():
    knife = plain_knife()
    d = np.array([0.02, 0.04, 0.08])[:, None]
    a_par, a_perp = branch_section_axes(d, 60 * DEG)
    s = np.linspace(0, 1, 11)[None, :]
    p = s * a_par
    f = cutting_force(p, a_par, a_perp, knife, K_TABLE2)
    assert f.shape == (3, 11)
    for i in range(3):
        for j in range(11):
            one = cutting_force(float(p[i, j]), float(a_par[i, 0]), float(a_perp[i, 0]),
                                knife, K_TABLE2)
            assert f[i, j] == pytest.approx(float(one), rel=1e-15)


# ---------------------------------------------------------------------------
# ribs and the wedge cap
# ---------------------------------------------------------------------------


def test_mean_rib_model_is_the_average_over_offsets():
    knife = ribbed_knife()
    a_par, a_perp = 0.07, 0.05
    p = np.array([0.003, 0.02, 0.035, 0.06])
    offsets = (np.arange(4000) + 0.5) / 4000 * knife.rib_pitch
    exact = cut_area_z(p[:, None], a_par, a_perp, knife, rib_offset=offsets[None, :])
    mean = cut_area_z(p, a_par, a_perp, knife)
    # the cover is piecewise linear and periodic in the offset: the midpoint rule over
    # 4000 points errs by O(1/4000²) relative at worst near kinks; 1e-6 is generous
    assert np.allclose(exact.mean(axis=1), mean, rtol=1e-6)


@pytest.mark.parametrize("offset", [0.0, 0.0037, -0.0123, 0.05])
def test_exact_rib_integral_against_a_fine_sum_along_the_edge(offset):
    # independent route: midpoint sum of the thickness profile T(u, p) over the chord
    # |u - offset| <= L/2, ribs centred on multiples of λ. The sum of a step function errs
    # by at most (number of rib edges in the chord)·h·(T_rib - T_web), h = L / n.
    knife = ribbed_knife()
    a_par, a_perp = branch_section_axes(0.06, 55 * DEG)
    n = 400_000
    for p in (0.004, 0.013, 0.03, 0.05, 0.07):
        length = float(equivalent_edge_length(p, a_par, a_perp))
        u = offset - length / 2 + (np.arange(n) + 0.5) / n * length
        phase = np.mod(u + knife.rib_width / 2, knife.rib_pitch)
        on_rib = phase < knife.rib_width
        wedge = p * math.tan(knife.sharpness_angle)
        t = np.where(on_rib, min(wedge, knife.rib_thickness), min(wedge, knife.thickness))
        summed = float(np.sum(t) * length / n)
        edges = 2 * (length / knife.rib_pitch + 2)
        bound = edges * (length / n) * (knife.rib_thickness - knife.thickness)
        got = float(cut_area_z(p, a_par, a_perp, knife, rib_offset=offset))
        assert abs(got - summed) <= bound


def test_cap_smoothing_is_c1_and_bounded():
    knife = plain_knife(0.006)
    w = 0.001
    slope = math.tan(knife.sharpness_angle)
    d = np.linspace(0, 0.03, 300_001)
    exact = blade_thickness(d, knife)
    smooth = blade_thickness(d, knife, cap_smoothing=w)
    assert np.all(smooth <= exact + 1e-18)
    assert np.max(exact - smooth) <= w / 4 * (1 + 1e-12)
    # the largest gap w/4 is at the cap point d = e / tanβ
    d_cap = knife.thickness / slope
    gap = blade_thickness(d_cap, knife) - blade_thickness(d_cap, knife, cap_smoothing=w)
    assert gap == pytest.approx(w / 4, rel=1e-9)
    slopes = np.diff(smooth) / np.diff(d)
    # C¹: slope changes by at most slope²·step/(2w) between neighbours (second derivative
    # of the blend is slope²/(2w)); no jump
    assert np.max(np.abs(np.diff(slopes))) <= slope**2 / (2 * w) * (d[1] - d[0]) * 1.01
    assert slopes[0] == pytest.approx(slope, rel=1e-9) and abs(slopes[-1]) < 1e-12


@settings(max_examples=60, deadline=None)
@given(
    diameter=st.floats(0.005, 0.15), angle=st.floats(15.0, 90.0),
    web=st.floats(0.001, 0.006), extra=st.floats(0.0, 0.008),
    pitch=st.floats(0.004, 0.05), cover=st.floats(0.05, 1.0),
    beta=st.floats(15.0, 45.0), offset=st.floats(-0.05, 0.05),
)
def test_property_areas_and_ribs(diameter, angle, web, extra, pitch, cover, beta, offset):
    knife = ribbed_knife(web=web, rib=web + extra, pitch=pitch, width=cover * pitch, beta=beta)
    full = knife.plain_equivalent()
    thin = plain_knife(web, beta=beta)
    a_par, a_perp = branch_section_axes(diameter, angle * DEG)
    p = np.linspace(0.0, a_par, 401)
    ax = cut_area_x(p, a_par, a_perp)
    assert np.all(np.diff(ax) >= -1e-15 * ax[-1])          # A_xeq grows up to Φ//
    half = p <= a_par / 2
    for k, off in ((knife, None), (knife, offset), (full, None), (thin, None)):
        az = cut_area_z(p, a_par, a_perp, k, rib_offset=off)
        assert np.all(az >= 0)
        assert np.all(np.diff(az[half]) >= -1e-15 * a_perp * full.thickness)  # grows to Φ///2
    rib_mean = cut_area_z(p, a_par, a_perp, knife)
    rib_exact = cut_area_z(p, a_par, a_perp, knife, rib_offset=offset)
    upper = cut_area_z(p, a_par, a_perp, full)
    lower = cut_area_z(p, a_par, a_perp, thin)
    tol = 1e-15 * a_perp * full.thickness
    for az in (rib_mean, rib_exact):
        assert np.all(az <= upper + tol)                    # ribbed <= plain, same edge
        assert np.all(az >= lower - tol)                    # and >= its bare web
    lq = equivalent_edge_length(p, a_par, a_perp)
    # symmetry; the grid's p and Φ//-p differ by round-off (~1e-16·Φ//), which the
    # sqrt at the first node amplifies to ~1e-16·sqrt(400) relative: 1e-12 is ample
    assert np.allclose(lq, lq[::-1], rtol=0, atol=1e-12 * a_perp)      # chord symmetric
    assert np.allclose(ax + ax[::-1], ax[-1], rtol=0, atol=1e-12 * ax[-1])
    cov = rib_cover_length(p, a_par, a_perp, knife, rib_offset=offset)
    assert np.all((cov >= 0) & (cov <= lq + 1e-18))


# ---------------------------------------------------------------------------
# cut energy
# ---------------------------------------------------------------------------


def _breakpoints(a_par, a_perp, knife, smoothing, offset):
    # kinks of F(p): the thickness caps, and where a chord end (half-length L_eq/2)
    # crosses a rib edge: L_eq(p)/2 = ℓ  ⇔  p = Φ///2 ± sqrt(Φ//²/4 - (ℓ Φ// / Φ⊥)²)
    slope = math.tan(knife.sharpness_angle)
    pts = []
    for cap in (knife.thickness, max(knife.rib_thickness, knife.thickness)):
        pts += [(cap + s) / slope for s in (-smoothing, 0.0, smoothing)]
    if offset is not None and knife.rib_pitch > 0:
        for j in range(-20, 21):
            for edge in (j * knife.rib_pitch - knife.rib_width / 2,
                         j * knife.rib_pitch + knife.rib_width / 2):
                ell = abs(edge - offset)
                disc = a_par**2 / 4 - (ell * a_par / a_perp) ** 2
                if disc > 0:
                    pts += [a_par / 2 - math.sqrt(disc), a_par / 2 + math.sqrt(disc)]
    return sorted(x for x in pts if 0 < x < a_par)


@pytest.mark.parametrize("name,offset,smoothing", VARIANTS)
@pytest.mark.parametrize("diameter,angle", [(0.04, 90.0), (0.04, 45.0), (0.09, 30.0),
                                            (0.008, 70.0)])
def test_cut_energy_against_scipy_quad(name, offset, smoothing, diameter, angle):
    knife = KNIVES[name]
    a_par, a_perp = branch_section_axes(diameter, angle * DEG)
    energy = float(cut_energy(a_par, a_perp, knife, K_TABLE2, rib_offset=offset,
                              cap_smoothing=smoothing))

    def force(p):
        return float(cutting_force(p, a_par, a_perp, knife, K_TABLE2, rib_offset=offset,
                                   cap_smoothing=smoothing))

    points = _breakpoints(a_par, a_perp, knife, smoothing, offset) or None
    ref, _ = quad(force, 0.0, a_par, points=points, epsabs=0, epsrel=1e-11, limit=1000)
    assert energy == pytest.approx(ref, rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(diameter=st.floats(0.005, 0.15), grow=st.floats(1.01, 2.0), angle=st.floats(15.0, 90.0),
       web=st.floats(0.001, 0.006), extra=st.floats(0.0005, 0.008),
       frac=st.floats(0.05, 0.95))
def test_property_cut_energy(diameter, grow, angle, web, extra, frac):
    knife = ribbed_knife(web=web, rib=web + extra, width=frac * 0.02)
    a1 = branch_section_axes(diameter, angle * DEG)
    a2 = branch_section_axes(diameter * grow, angle * DEG)
    e1 = float(cut_energy(*a1, knife, K_TABLE2))
    e2 = float(cut_energy(*a2, knife, K_TABLE2))
    assert 0 < e1 < e2                                      # bigger branch, more energy
    full = float(cut_energy(*a1, knife.plain_equivalent(), K_TABLE2))
    thin = float(cut_energy(*a1, plain_knife(web), K_TABLE2))
    assert thin * (1 - 1e-12) <= e1 <= full * (1 + 1e-12)  # ribbed between web and full


def test_cut_energy_closed_form_parts():
    # k_z = 0: E = k_x·π Φ//² Φ⊥ / 8 + k_L·π Φ// Φ⊥ / 4 exactly
    a_par, a_perp = 0.06, 0.04
    k = CuttingCoefficients(7.76e6, 0.0, 85.27e3)
    expected = 7.76e6 * math.pi * a_par**2 * a_perp / 8 + 85.27e3 * math.pi * a_par * a_perp / 4
    assert cut_energy(a_par, a_perp, plain_knife(), k) == pytest.approx(expected, rel=1e-14)
    # a wedge that never reaches its cap (e huge): ∫ L·p·tanβ dp = tanβ·(Φ///2)·area
    # (the chord-weighted mean depth of an ellipse is its centre)
    knife = plain_knife(thickness=1.0)
    k = CuttingCoefficients(0.0, 1.0, 0.0)
    expected = math.tan(30 * DEG) * (a_par / 2) * math.pi * a_par * a_perp / 4
    assert cut_energy(a_par, a_perp, knife, k) == pytest.approx(expected, rel=1e-13)


def test_cut_energy_vectorised_over_branches():
    d = np.array([0.02, 0.04, 0.08])
    a_par, a_perp = branch_section_axes(d, 50 * DEG)
    e = cut_energy(a_par, a_perp, ribbed_knife(), K_TABLE2)
    assert e.shape == (3,)
    for i in range(3):
        assert e[i] == pytest.approx(float(cut_energy(a_par[i], a_perp[i], ribbed_knife(),
                                                      K_TABLE2)), rel=1e-15)
    e_off = cut_energy(a_par, a_perp, ribbed_knife(), K_TABLE2, rib_offset=0.002)
    assert e_off.shape == (3,) and np.all(np.isfinite(e_off))


# ---------------------------------------------------------------------------
# numpy vs CasADi, gradients
# ---------------------------------------------------------------------------

def _casadi_eval(fn_of_symbols, args):
    syms = [ca.SX.sym(f"x{i}") for i in range(len(args))]
    f = ca.Function("f", syms, [fn_of_symbols(*syms)])
    g = ca.Function("g", syms, [ca.gradient(fn_of_symbols(*syms), ca.vertcat(*syms))])
    return float(f(*args)), np.asarray(g(*args)).ravel()


def _central_differences(fn, args, rel=1e-6):
    grad = []
    for i, x in enumerate(args):
        h = rel * max(abs(x), 1e-3)
        up = list(args)
        dn = list(args)
        up[i] = x + h
        dn[i] = x - h
        grad.append((float(fn(*up)) - float(fn(*dn))) / (2 * h))
    return np.array(grad)


LAW_CASES = {
    "L_eq": (lambda p, a, b: equivalent_edge_length(p, a, b), lambda a, b: b),
    "A_x": (lambda p, a, b: cut_area_x(p, a, b), lambda a, b: math.pi * a * b / 4),
}
for _name, _off, _sm in VARIANTS:
    _key = f"{_name}-{_off}-{_sm}"
    LAW_CASES[f"A_z[{_key}]"] = (
        lambda p, a, b, k=KNIVES[_name], o=_off, s=_sm: cut_area_z(p, a, b, k, rib_offset=o,
                                                                    cap_smoothing=s),
        lambda a, b: b * 0.008)
    LAW_CASES[f"F[{_key}]"] = (
        lambda p, a, b, k=KNIVES[_name], o=_off, s=_sm: cutting_force(
            p, a, b, k, K_TABLE2, rib_offset=o, cap_smoothing=s),
        lambda a, b: 1e5 * b)


@pytest.mark.parametrize("law", sorted(LAW_CASES))
def test_numpy_and_casadi_agree(law):
    fn, scale = LAW_CASES[law]
    rng = np.random.default_rng(20261213)
    for _ in range(60):
        a_par, a_perp = rng.uniform(0.005, 0.15), rng.uniform(0.005, 0.1)
        p = a_par * rng.choice([0.0, 1.0, rng.uniform(0, 0.02), rng.uniform(0, 1)])
        ref = float(fn(p, a_par, a_perp))
        sym, _ = _casadi_eval(fn, [p, a_par, a_perp])
        assert abs(sym - ref) <= 1e-12 * max(abs(ref), scale(a_par, a_perp))


@pytest.mark.parametrize("law", sorted(LAW_CASES))
def test_casadi_gradients_match_central_differences(law):
    fn, _ = LAW_CASES[law]
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 12:
        a_par, a_perp = rng.uniform(0.01, 0.15), rng.uniform(0.01, 0.1)
        p = a_par * rng.uniform(0.05, 0.95)
        args = [p, a_par, a_perp]
        # skip points within the FD step of a kink (cap, rib edge): the derivative jumps
        probe = np.array([float(fn(p * (1 + s), a_par, a_perp)) for s in (-2e-5, 0, 2e-5)])
        if abs(probe[2] - 2 * probe[1] + probe[0]) > 1e-6 * abs(probe[1]):
            continue
        _, grad = _casadi_eval(fn, args)
        fd = _central_differences(fn, args)
        assert np.allclose(grad, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(fd)))
        checked += 1


def test_symbolic_knife_design_variables():
    # the optimiser tunes the rib shape: knife fields may be CasADi symbols
    x = ca.SX.sym("x", 4)  # web thickness, rib thickness, rib width, beta
    knife = KnifeGeometry(10 * DEG, x[3], 80 * DEG - x[3], thickness=x[0], rib_pitch=0.02,
                          rib_width=x[2], rib_thickness=x[1], width=0.06, length=0.12)
    f_sym = cutting_force(0.02, 0.05, 0.04, knife, K_TABLE2)
    e_sym = cut_energy(0.05, 0.04, knife, K_TABLE2)
    fun = ca.Function("f", [x], [f_sym, e_sym, ca.gradient(e_sym, x)])
    x0 = [0.003, 0.008, 0.006, 30 * DEG]

    def numeric(v):
        k = ribbed_knife(web=v[0], rib=v[1], width=v[2], beta=v[3] / DEG)
        return (float(cutting_force(0.02, 0.05, 0.04, k, K_TABLE2)),
                float(cut_energy(0.05, 0.04, k, K_TABLE2)))

    f_c, e_c, g_c = fun(x0)
    f_n, e_n = numeric(x0)
    assert float(f_c) == pytest.approx(f_n, rel=1e-12)
    assert float(e_c) == pytest.approx(e_n, rel=1e-12)
    fd = _central_differences(lambda *v: numeric(v)[1], x0)
    assert np.allclose(np.asarray(g_c).ravel(), fd, rtol=1e-6)


def test_cut_energy_numpy_vs_casadi_and_gradient():
    for name in ("plain", "ribbed"):
        for sm in (0.0, 0.0005):
            def fn(a, b, k=KNIVES[name], s=sm):
                return cut_energy(a, b, k, K_TABLE2, cap_smoothing=s)

            for a_par, a_perp in [(0.04, 0.04), (0.11, 0.05), (0.012, 0.01)]:
                ref = float(fn(a_par, a_perp))
                sym, grad = _casadi_eval(fn, [a_par, a_perp])
                assert sym == pytest.approx(ref, rel=1e-12)
                assert np.allclose(grad, _central_differences(fn, [a_par, a_perp]), rtol=1e-6)


# ---------------------------------------------------------------------------
# moisture
# ---------------------------------------------------------------------------


def _paper():
    return load_parameter_set("paper_reference")


def _oak_ratio():
    dry = load_parameter_set("wood_handbook_dry")["species.white_oak.compression_parallel"]
    green = load_parameter_set("wood_handbook_green")["species.white_oak.compression_parallel"]
    return dry / green


def test_cutting_coefficients_reproduce_table2_at_reference_moisture():
    k = cutting_coefficients(_paper()["reference_moisture_ratio"], _paper(),
                             dry_to_green_ratio=_oak_ratio(), fibre_saturation=0.25)
    assert (k.k_x, k.k_z, k.k_edge) == pytest.approx((7.76e6, 182.09e6, 85.27e3), rel=1e-14)
    assert CuttingCoefficients.from_params(_paper()) == pytest.approx(k)


def test_cutting_coefficients_moisture_law():
    ratio = _oak_ratio()  # 51.3 / 24.5 = 2.0938776
    assert ratio == pytest.approx(51.3 / 24.5, rel=1e-12)
    paper = _paper()
    t = np.array([0.05, 0.12, 0.185, 0.25, 0.4, 1.2])
    k = cutting_coefficients(t, paper, dry_to_green_ratio=ratio, fibre_saturation=0.25)
    # above the fibre saturation point: Table 2 unchanged
    assert np.allclose(k.k_z[3:], 182.09e6, rtol=1e-14)
    # at 12 %: ratio × green value
    assert k.k_z[1] == pytest.approx(182.09e6 * ratio, rel=1e-13)
    # at 18.5 % (half way between 12 and 25 %): green · ratio^0.5 = 182.09·1.4470237 MPa
    assert k.k_x[2] == pytest.approx(7.76e6 * math.sqrt(ratio), rel=1e-13)
    assert np.all(np.diff(k.k_edge) <= 0)
    # params may carry the model's constants instead of keyword arguments
    merged = dict(paper) | {"dry_to_green_ratio": ratio, "fibre_saturation_moisture": 0.25}
    k2 = cutting_coefficients(t, merged)
    assert np.allclose(k2.k_z, k.k_z, rtol=1e-15)


def test_cutting_coefficients_on_casadi():
    t = ca.SX.sym("t")
    k = cutting_coefficients(t, _paper(), dry_to_green_ratio=_oak_ratio(), fibre_saturation=0.25)
    f = ca.Function("k", [t], [k.k_z, ca.gradient(k.k_z, t)])
    for tv in (0.08, 0.15, 0.22):
        val, grad = (float(v) for v in f(tv))
        ref = cutting_coefficients(tv, _paper(), dry_to_green_ratio=_oak_ratio(),
                                   fibre_saturation=0.25).k_z
        assert val == pytest.approx(float(ref), rel=1e-12)
        fd = _central_differences(lambda x: cutting_coefficients(
            x, _paper(), dry_to_green_ratio=_oak_ratio(), fibre_saturation=0.25).k_z, [tv])
        assert grad == pytest.approx(fd[0], rel=1e-6)


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------


def test_angle_sum_must_be_ninety_degrees():
    with pytest.raises(ValueError, match=r"clearance_angle \+ sharpness_angle \+ rake_angle"):
        KnifeGeometry(10 * DEG, 30 * DEG, 45 * DEG, thickness=0.006, width=0.06, length=0.1)


def test_knife_problems_reported_together():
    with pytest.raises(ValueError) as err:
        KnifeGeometry(10 * DEG, 30 * DEG, 50 * DEG, thickness=-0.006, width=0.0, length=0.1,
                      rib_pitch=0.02, rib_width=0.03, rib_thickness=0.008)
    msg = str(err.value)
    assert "thickness" in msg and "width" in msg and "rib_width" in msg


def test_knife_from_params_and_bad_keys():
    knives = load_parameter_set("knives")
    plain = KnifeGeometry.from_params(knives.group("plain_knife"))
    ribbed = KnifeGeometry.from_params(knives.group("ribbed_knife"))
    assert plain.rib_pitch == 0 and ribbed.rib_pitch == pytest.approx(0.02)
    assert ribbed.plain_equivalent().thickness == pytest.approx(plain.thickness)
    bad = dict(knives.group("plain_knife"))
    bad["thicknes"] = bad.pop("thickness")
    with pytest.raises(ValueError, match="did you mean 'thickness'"):
        KnifeGeometry.from_params(bad)


@pytest.mark.parametrize("call,name", [
    (lambda: equivalent_edge_length(0.01, -0.04, 0.04), "axis_parallel"),
    (lambda: cut_area_x(0.01, 0.04, -0.04), "axis_perpendicular"),
    (lambda: cut_area_x(-0.001, 0.04, 0.04), "penetration"),
    (lambda: cut_area_z(0.0401, 0.04, 0.04, plain_knife()), "penetration"),
    (lambda: cutting_force(np.array([0.0, 0.05]), 0.04, 0.04, plain_knife(), K_TABLE2),
     "penetration"),
    (lambda: branch_section_axes(-0.04, 1.0), "branch_diameter"),
    (lambda: branch_section_axes(0.04, 0.0), "insertion_angle"),
    (lambda: cut_area_z(0.01, 0.04, 0.04, plain_knife(), cap_smoothing=0.01), "cap_smoothing"),
    (lambda: cut_energy(0.04, np.nan, plain_knife(), K_TABLE2), "axis_perpendicular"),
    (lambda: CuttingCoefficients(-1.0, 1.0, 1.0), "k_x"),
    (lambda: cutting_coefficients(0.3, _paper()), "dry_to_green_ratio"),
    (lambda: cutting_coefficients(-0.1, _paper(), dry_to_green_ratio=2.0, fibre_saturation=0.25),
     "moisture"),
    (lambda: cutting_coefficients(0.3, _paper(), dry_to_green_ratio=2.0, fibre_saturation=0.1),
     "fibre_saturation"),
])
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_penetration_at_the_end_is_accepted():
    a_par, a_perp = branch_section_axes(0.04, 45 * DEG)
    assert np.isfinite(cutting_force(a_par, a_par, a_perp, plain_knife(), K_TABLE2))


@pytest.mark.parametrize("thickness", [0.002, 0.008, 0.1])
@pytest.mark.parametrize("diameter", [0.005, 0.02, 0.1])
def test_cut_energy_hessian_is_finite_and_matches_differences(thickness, diameter):
    """IPOPT needs second derivatives of ∫F dp, also where the wedge never caps inside
    the branch (p_cap >= Φ//, the chord integral then ends exactly at the ellipse end).
    Hessian against central differences of the exact CasADi gradient: relative 1e-6
    (differences with a step of 1e-6 of each variable lose about half the digits)."""
    import dataclasses

    knife = KnifeGeometry.from_params(load_parameter_set("knives").group("plain_knife"))
    coefficients = CuttingCoefficients(7.76e6, 182.09e6, 85.27e3)
    x = ca.SX.sym("x", 3)
    ap, aq = branch_section_axes(x[1], x[2])
    energy = cut_energy(ap, aq, dataclasses.replace(knife, thickness=x[0]), coefficients)
    grad = ca.Function("g", [x], [ca.gradient(energy, x)])
    hess = ca.Function("h", [x], [ca.hessian(energy, x)[0]])
    x0 = np.array([thickness, diameter, np.pi / 3])
    H = np.array(hess(x0))
    assert np.all(np.isfinite(H))
    step = 1e-6 * np.abs(x0)
    H_fd = np.column_stack([
        (np.array(grad(x0 + step[i] * np.eye(3)[i])) - np.array(grad(x0 - step[i] * np.eye(3)[i])))
        .ravel() / (2 * step[i]) for i in range(3)])
    assert np.max(np.abs(H - H_fd)) <= 1e-6 * max(np.max(np.abs(H)), 1.0)
