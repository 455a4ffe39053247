"""Mesh solids and booleans (manifold3d) for the numeric route of stud areas.

The frame is the one of :mod:`headopt.laws.feeding`: for a stud on its own, ``z`` is its
axis (``z = 0`` on the drum, ``z = hs`` at the tip), ``x`` the feed direction (also the
trunk axis) and ``y`` the lateral direction (the roller axis). On a roller, the roller
axis is the ``y`` axis through the origin, the contact normal is ``+z``; a row at angle
θ is the stud frame rotated by θ about ``y``.

Every function returns a :class:`manifold3d.Manifold` (a closed, oriented triangle mesh);
booleans on manifolds are robust (exact predicates), so an empty intersection is an empty
manifold, never an error.
"""

from __future__ import annotations

import math

import manifold3d as m3d
import numpy as np

from headopt.laws.feeding.spikes import _check_spike

__all__ = [
    "DEFAULT_SEGMENTS",
    "elliptical_spike_solid",
    "cone_stud_solid",
    "pyramid_stud_solid",
    "place_on_roller",
    "trunk_solid",
    "half_space_trunk",
    "projected_area",
    "embedded_part",
]

#: circular segments of a stud's rod (area error of the polygon ≈ (2π/n)²/6 = 1e-4)
DEFAULT_SEGMENTS = 256


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _cut(solid: m3d.Manifold, normal, offset: float) -> m3d.Manifold:
    """Keep the part of ``solid`` with ``normal · p ≥ offset`` (|normal| = 1)."""
    return solid.trim_by_plane(list(map(float, normal)), float(offset))


def elliptical_spike_solid(spike_diameter: float, spike_height: float, front_cut_angle: float,
                           back_cut_angle: float, *, segments: int = DEFAULT_SEGMENTS
                           ) -> m3d.Manifold:
    """Mesh of the elliptical spike of :mod:`headopt.laws.feeding` (same definition).

    A rod of radius ``R`` from ``z = 0`` to ``z = hs`` cut by the planes
    ``z ≤ hs − tan φ1 (x + R)`` (front face) and ``z ≤ hs − R tan φ1 − tan φ2 x`` (back
    face, through the rod axis on the front face).

    Parameters
    ----------
    spike_diameter : float
        Rod diameter Φs [m].
    spike_height : float
        Height hs [m].
    front_cut_angle : float
        φ1 [rad], in (0, π/2).
    back_cut_angle : float
        φ2 [rad], in [φ1, π/2).
    segments : int
        Circular segments of the rod.

    Returns
    -------
    manifold3d.Manifold
    """
    _check_spike(spike_diameter, spike_height, front_cut_angle, back_cut_angle)
    R = 0.5 * float(spike_diameter)
    hs = float(spike_height)
    t1, t2 = math.tan(front_cut_angle), math.tan(back_cut_angle)
    rod = m3d.Manifold.cylinder(hs, R, R, int(segments))
    # front: t1 x + z <= hs - t1 R  <=>  n·p >= d with n = -(t1, 0, 1)/|.|
    n1 = math.hypot(t1, 1.0)
    solid = _cut(rod, (-t1 / n1, 0.0, -1.0 / n1), -(hs - t1 * R) / n1)
    n2 = math.hypot(t2, 1.0)
    solid = _cut(solid, (-t2 / n2, 0.0, -1.0 / n2), -(hs - t1 * R) / n2)
    return solid


def cone_stud_solid(base_diameter: float, height: float, *, segments: int = DEFAULT_SEGMENTS
                    ) -> m3d.Manifold:
    """Mesh of a conical stud: base disc of diameter ``base_diameter`` on the drum, apex up.

    Parameters
    ----------
    base_diameter : float
        Diameter at the drum [m].
    height : float
        Height of the apex above the drum [m].
    segments : int
        Circular segments.

    Returns
    -------
    manifold3d.Manifold
    """
    d = _positive("base_diameter", base_diameter)
    h = _positive("height", height)
    return m3d.Manifold.cylinder(h, 0.5 * d, 0.0, int(segments))


def pyramid_stud_solid(base_width: float, height: float) -> m3d.Manifold:
    """Mesh of a square pyramid stud, base ``base_width`` × ``base_width``, edges along x, y.

    Parameters
    ----------
    base_width : float
        Side of the square base at the drum [m].
    height : float
        Apex height [m].

    Returns
    -------
    manifold3d.Manifold
    """
    w = _positive("base_width", base_width)
    h = _positive("height", height)
    a = 0.5 * w
    pts = np.array([[-a, -a, 0.0], [a, -a, 0.0], [a, a, 0.0], [-a, a, 0.0], [0.0, 0.0, h]])
    return m3d.Manifold.hull_points(pts)


def place_on_roller(stud: m3d.Manifold, drum_radius: float, row_angle: float,
                    lateral_offset: float) -> m3d.Manifold:
    """Place a stud (in its own frame) on a roller whose axis is the y axis.

    Parameters
    ----------
    stud : manifold3d.Manifold
        Stud in its frame (base on ``z = 0``).
    drum_radius : float
        Drum radius D_r/2 [m].
    row_angle : float
        Row angle θ from the contact normal ``+z`` [rad] (rotation about ``y``).
    lateral_offset : float
        Lateral position y of the stud [m].

    Returns
    -------
    manifold3d.Manifold
    """
    r = _positive("drum_radius", drum_radius)
    return stud.translate([0.0, float(lateral_offset), r]).rotate(
        [0.0, math.degrees(float(row_angle)), 0.0])


def trunk_solid(trunk_diameter: float, surface_height: float, *, length: float = 0.4,
                segments: int = 2048) -> m3d.Manifold:
    """Trunk cylinder along x whose surface nearest the roller is at ``z = surface_height``.

    Parameters
    ----------
    trunk_diameter : float
        Local trunk diameter [m].
    surface_height : float
        z of the trunk's top line (at ``y = 0``) [m].
    length : float
        Length along x, centred on ``x = 0`` [m].
    segments : int
        Circular segments (the polygon is inscribed; a vertex sits on the top line).

    Returns
    -------
    manifold3d.Manifold
    """
    r = 0.5 * _positive("trunk_diameter", trunk_diameter)
    L = _positive("length", length)
    n = int(segments)
    # rotate the circle so that a vertex (not an edge) is nearest the roller, then lay
    # the cylinder along x: after rotate([0, 90, 0]) the local +x of the section maps to -z.
    cyl = m3d.Manifold.cylinder(L, r, r, n, True).rotate([0.0, 90.0, 0.0])
    return cyl.translate([0.0, 0.0, float(surface_height) + r])


def half_space_trunk(surface_height: float, *, extent: float = 1.0) -> m3d.Manifold:
    """A trunk of infinite radius: the box ``z ≥ surface_height`` (|x|, |y| < extent).

    Parameters
    ----------
    surface_height : float
        z of the trunk's plane surface [m].
    extent : float
        Half-size of the box [m].

    Returns
    -------
    manifold3d.Manifold
    """
    e = _positive("extent", extent)
    return m3d.Manifold.cube([2 * e, 2 * e, 2 * e], True).translate(
        [0.0, 0.0, float(surface_height) + e])


def embedded_part(stud: m3d.Manifold, trunk: m3d.Manifold) -> m3d.Manifold:
    """Boolean intersection of a (placed) stud with the trunk.

    Parameters
    ----------
    stud : manifold3d.Manifold
        The stud, placed in the roller frame [m].
    trunk : manifold3d.Manifold
        The trunk solid in the same frame [m].

    Returns
    -------
    manifold3d.Manifold
        The part of the stud inside the trunk (empty if they do not meet).
    """
    return stud ^ trunk


def projected_area(solid: m3d.Manifold, direction: str) -> float:
    """Area of the projection of ``solid`` along ``"x"`` (frontal) or ``"z"`` (transverse).

    Parameters
    ----------
    solid : manifold3d.Manifold
        Any solid (often an embedded part).
    direction : {"x", "y", "z"}
        Projection direction.

    Returns
    -------
    float
        Projected area [m²] (positive fill rule; 0 for an empty solid).
    """
    if solid.is_empty():
        return 0.0
    if direction == "z":
        s = solid
    elif direction == "x":
        s = solid.rotate([0.0, 90.0, 0.0])
    elif direction == "y":
        s = solid.rotate([90.0, 0.0, 0.0])
    else:
        raise ValueError(f"direction must be 'x', 'y' or 'z', got {direction!r}")
    section = s.project()
    polys = section.to_polygons()
    if not polys:
        return 0.0
    return float(_positive_union(polys).area())


def _positive_union(polys) -> m3d.CrossSection:
    """Union of ``polys`` under the Positive fill rule, on manifold3d 3.x and 4.x.

    manifold3d 4.0 removed ``FillRule``: its ``CrossSection(contours)`` unions with the
    Positive rule itself. 3.x needs the rule named (its default is Positive too, but it is
    named here so the intent does not hang on a default).
    """
    fill_rule = getattr(m3d, "FillRule", None)
    if fill_rule is None:
        return m3d.CrossSection(polys)
    return m3d.CrossSection(polys, fill_rule.Positive)
