"""Numeric route (manifold3d meshes and booleans) against the closed forms.

The mesh route is the ground truth of the spike geometry. Polygonal rods with 256
segments under-estimate a disc's area by (2π/256)²/6 = 1.0e-4 and the frontal width by
at most 1 - cos(π/256) = 7.5e-5, so the closed forms must match to far better than the
1 % the issue asks; the tests use 1 % (the issue's tolerance) and report the worst case.
"""

import math

import numpy as np
import pytest

from headopt.geometry import meshes
from headopt.geometry import stud_areas as sa
from headopt.laws import feeding as f
from headopt.laws.klamecki import klamecki_friction_coefficient

DEG = math.pi / 180


def roller(**kw):
    base = dict(diameter=0.35, width=0.22, rows=36, spikes_per_row_odd=5,
                spikes_per_row_even=4, phase=0.0, spike_diameter=0.022, spike_height=0.014,
                front_cut_angle=30 * DEG, back_cut_angle=60 * DEG)
    base.update(kw)
    return f.RollerGeometry(**base)


@pytest.mark.parametrize("diameter", [0.016, 0.020, 0.022])
@pytest.mark.parametrize("height", [0.012, 0.014, 0.018])
def test_closed_forms_match_mesh_over_grid(diameter, height):
    worst = 0.0
    for p1 in (20 * DEG, 30 * DEG, 40 * DEG):
        for p2 in (p1, 55 * DEG, 75 * DEG):
            if diameter / 2 * math.tan(p1) > height:
                continue
            for frac in (0.05, 0.25, 0.5, 0.75, 1.0):
                h = frac * height
                mf, mt = sa.mesh_spike_areas(h, diameter, height, p1, p2, segments=256)
                cf = f.spike_frontal_area(h, diameter, height, p1, p2)
                ct = f.spike_transverse_area(h, diameter, height, p1, p2)
                worst = max(worst, abs(cf / mf - 1), abs(ct / mt - 1))
    assert worst < 0.01, worst


@pytest.mark.parametrize("drum_diameter", [0.15, 0.25, 0.35])
def test_reference_spike_on_roller_matches_mesh(drum_diameter):
    """Roller route, placed spike and plane trunk: exact for the reference spike.

    Four rows 90° apart and one spike per row: only row 0 (on the contact normal) can
    touch, so the closed form is exact whatever the roller diameter.
    """
    r = roller(diameter=drum_diameter, rows=4, spikes_per_row_odd=1, spikes_per_row_even=1,
               width=0.022)
    for h0 in (0.002, 0.006, 0.010, 0.014):
        mt, mf = sa.mesh_roller_contact_areas(h0, math.inf, r)
        ct, cf = f.roller_contact_areas(h0, 1e9, r)
        assert ct == pytest.approx(mt, rel=0.01) and cf == pytest.approx(mf, rel=0.01)


@pytest.mark.parametrize("drum_diameter, rows", [(0.15, 24), (0.35, 36)])
@pytest.mark.parametrize("trunk_diameter", [0.2, 0.6])
def test_paper_roller_model_error_against_mesh(drum_diameter, rows, trunk_diameter):
    """The paper's roller model (depth at each tip, cos θ projection) against the meshes.

    The closed forms are exact for one upright spike against a plane; on a roller the
    trunk is curved across each spike and the rows are tilted, which the paper's model
    folds into a depth and a cos θ. Measured (256-segment meshes, h0 = 8-12 mm, these
    rollers and trunks): |ΣA_f| error up to ~7 %, |ΣA_t| up to ~25 % (worst at shallow
    depth on a small drum where tilted rows carry most of the area). This test bounds
    that model error so that a regression in either route shows.
    """
    r = roller(diameter=drum_diameter, rows=rows, width=0.2)
    for h0 in (0.008, 0.012):
        mt, mf = sa.mesh_roller_contact_areas(h0, trunk_diameter, r, segments=128)
        ct, cf = f.roller_contact_areas(h0, trunk_diameter, r)
        assert abs(cf / mf - 1) < 0.10
        assert abs(ct / mt - 1) < 0.30


def test_cone_stud_mesh_matches_cone_geometry_and_klamecki():
    """Cone through the mesh route only: triangle and disc, hence Klamecki's μ."""
    d, hgt = 0.016, 0.014
    alpha = math.atan(d / 2 / hgt)
    table = sa.cone_stud_table(d, hgt, samples=57)
    for x in (0.002, 0.007, 0.014):
        dx = 2 * x * math.tan(alpha)  # groove width at depth x
        af = float(table.frontal_area(x))
        at = float(table.transverse_area(x))
        # linear interpolation of A ∝ x² between samples Δx apart (depth = hs·s², 57
        # samples: Δx ≈ 1.9e-4 m at x = 2 mm) errs by ≤ Δx²/(4x²) ≈ 0.2 %; polygon 1e-4.
        assert af == pytest.approx(dx * x / 2, rel=0.01)
        assert at == pytest.approx(math.pi * dx**2 / 4, rel=0.01)
        # Klamecki: T = σt·A_f, N = σy·(A_t/2) -> μ = (2/π)(σt/σy)cot α
        mu = (1.0 * af) / (1.0 * at / 2)
        assert mu == pytest.approx(klamecki_friction_coefficient(1.0, 1.0, alpha), rel=0.02)


def test_pyramid_stud_mesh_matches_hand_values():
    w, hgt = 0.02, 0.014
    solid = meshes.pyramid_stud_solid(w, hgt)
    for x in (0.003, 0.01):
        af, at = sa.stud_areas_at_depth(solid, hgt, x)
        side = w * x / hgt
        # planar faces: exact up to the boolean/projection round-off (~2e-6 measured)
        assert af == pytest.approx(side * x / 2, rel=1e-4)
        assert at == pytest.approx(side**2, rel=1e-4)


def test_tabulated_stud_on_roller():
    """A cone-stud roller through roller_contact_areas and the mesh route agree."""
    d, hgt = 0.02, 0.014
    table = sa.cone_stud_table(d, hgt, samples=41)
    r = roller(spike_diameter=d, spike_height=hgt, rows=4, spikes_per_row_odd=1,
               spikes_per_row_even=1, width=0.02, stud=table)
    for h0 in (0.004, 0.009, 0.014):
        ct, cf = f.roller_contact_areas(h0, 1e9, r)
        mt, mf = sa.mesh_roller_contact_areas(h0, math.inf, r,
                                              stud=meshes.cone_stud_solid(d, hgt))
        assert ct == pytest.approx(mt, rel=0.01) and cf == pytest.approx(mf, rel=0.01)
    # a full stud roller: areas grow with depth, c_adh finite and positive
    r36 = roller(spike_diameter=d, spike_height=hgt, stud=table)
    sums = np.array([f.roller_contact_areas(h, 0.3, r36) for h in np.linspace(0, hgt, 15)])
    assert np.all(np.diff(sums, axis=0) >= -1e-15)
    c = f.adhesion_coefficient(5e3, 0.3, r36, 22.14e6, 24.14e6)
    assert np.isfinite(c) and c > 0
    with pytest.raises(ValueError, match="stud height"):
        roller(spike_diameter=d, spike_height=0.015, stud=table)
    with pytest.raises(TypeError, match="numpy-only"):
        import casadi as ca

        table.frontal_area(ca.SX.sym("h"))


def test_tabulated_stud_rejects_bad_tables():
    with pytest.raises(ValueError, match="non-decreasing"):
        f.StudAreaTable("bad", 0.01, 0.01, np.array([0.0, 0.005, 0.01]),
                        np.array([0.0, 2.0, 1.0]), np.array([0.0, 1.0, 2.0]))
    with pytest.raises(ValueError, match="depths"):
        f.StudAreaTable("bad", 0.01, 0.01, np.array([0.001, 0.005, 0.01]),
                        np.zeros(3), np.zeros(3))


def test_mesh_inputs_validated():
    with pytest.raises(ValueError, match="base_diameter"):
        meshes.cone_stud_solid(-0.01, 0.01)
    with pytest.raises(ValueError, match="depth"):
        sa.mesh_spike_areas(0.02, 0.02, 0.014, 30 * DEG, 60 * DEG)
    with pytest.raises(ValueError, match="front_cut_angle"):
        meshes.elliptical_spike_solid(0.02, 0.005, 60 * DEG, 70 * DEG)
    with pytest.raises(ValueError, match="direction"):
        meshes.projected_area(meshes.cone_stud_solid(0.01, 0.01), "w")


def test_spike_mesh_volume_matches_solid_definition():
    """Independent check of the solid: volume by mesh vs a 2D quadrature of its height."""
    d, hs, p1, p2 = 0.022, 0.014, 30 * DEG, 60 * DEG
    R, t1, t2 = d / 2, math.tan(p1), math.tan(p2)
    solid = meshes.elliptical_spike_solid(d, hs, p1, p2, segments=512)
    n = 801
    x = np.linspace(-R, R, n)
    xx, yy = np.meshgrid(x, x)
    top = np.minimum.reduce([np.full_like(xx, hs), hs - t1 * (xx + R), hs - R * t1 - t2 * xx])
    height = np.where(xx**2 + yy**2 <= R * R, np.clip(top, 0, None), 0.0)
    vol = height.sum() * (x[1] - x[0]) ** 2
    assert solid.volume() == pytest.approx(vol, rel=5e-3)  # grid of 800²: ~1e-3


@pytest.mark.parametrize("drum_diameter, rows, phase_frac", [(0.15, 24, 0.5), (0.25, 30, 0.0),
                                                             (0.35, 48, 1.0)])
@pytest.mark.parametrize("trunk_diameter", [0.1, 0.25, 0.6])
def test_section_route_matches_mesh_over_trunk_and_roller_diameters(drum_diameter, rows,
                                                                    phase_frac,
                                                                    trunk_diameter):
    """Exact roller contact (tilted spikes, cylindrical trunk) against the meshes: 1 %.

    Quadrature with 48 nodes per spike: measured worst 0.15 % against 256-segment meshes
    (128-segment spikes, used here for speed, add ~4e-4).
    """
    worst = 0.0
    for spike_diameter, p1, p2 in ((0.016, 25 * DEG, 65 * DEG), (0.022, 30 * DEG, 55 * DEG)):
        r = roller(diameter=drum_diameter, rows=rows, width=0.2,
                   phase=phase_frac * 2 * math.pi / rows, spikes_per_row_even=6,
                   spike_diameter=spike_diameter, front_cut_angle=p1, back_cut_angle=p2)
        for h0 in (0.003, 0.008, 0.013):
            mt, mf = sa.mesh_roller_contact_areas(h0, trunk_diameter, r, segments=128,
                                                  trunk_segments=1024)
            st, sf = f.roller_contact_areas(h0, trunk_diameter, r, model="sections")
            worst = max(worst, abs(st / mt - 1), abs(sf / mf - 1))
    assert worst < 0.01, worst


def test_single_placed_spike_matches_mesh_and_upright_closed_form():
    d, hs, p1, p2 = 0.02, 0.014, 30 * DEG, 60 * DEG
    solid = meshes.elliptical_spike_solid(d, hs, p1, p2)
    for theta, y, dt in ((0.2, 0.03, 0.3), (-0.15, 0.0, 0.15), (0.0, 0.05, 0.4)):
        h0 = 0.012
        st, sf = f.spike_section_areas(h0, dt, 0.3, theta, y, d, hs, p1, p2)
        trunk = meshes.trunk_solid(dt, 0.15 + hs - h0)
        part = meshes.embedded_part(meshes.place_on_roller(solid, 0.15, theta, y), trunk)
        assert st == pytest.approx(meshes.projected_area(part, "z"), rel=0.01)
        assert sf == pytest.approx(meshes.projected_area(part, "x"), rel=0.01)
    # upright spike on a plane trunk: the section route reproduces Eq. 1-2
    for h in (0.002, 0.006, 0.011):
        st, sf = f.spike_section_areas(h, 1e9, 0.3, 0.0, 0.0, d, hs, p1, p2)
        assert st == pytest.approx(f.spike_transverse_area(h, d, hs, p1, p2), rel=2e-3)
        assert sf == pytest.approx(f.spike_frontal_area(h, d, hs, p1, p2), rel=2e-3)
