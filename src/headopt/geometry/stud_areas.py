"""Stud areas by the numeric route: mesh, boolean with the trunk, projection, area.

This is the ground truth of the closed forms of :mod:`headopt.laws.feeding` and the
way to evaluate stud shapes with no closed form (the paper's "CAD-based calculation
method"): :func:`tabulate_stud` turns any stud mesh into a
:class:`~headopt.laws.feeding.StudAreaTable` that
:func:`~headopt.laws.feeding.roller_contact_areas` sums over a roller.

Two routes are offered:

* :func:`mesh_spike_areas` — one upright stud against a plane trunk surface normal to
  its axis (the situation in which the closed forms are exact);
* :func:`mesh_roller_contact_areas` — every stud placed and rotated on the roller and
  intersected with a trunk cylinder of the local radius (the situation the closed-form
  roller model approximates with axis depths and ``cos θ`` projections).
"""

from __future__ import annotations

import math

import manifold3d as m3d
import numpy as np

from headopt.geometry import meshes
from headopt.laws.feeding import RollerGeometry, StudAreaTable, roller_layout

__all__ = [
    "stud_areas_at_depth",
    "mesh_spike_areas",
    "mesh_roller_contact_areas",
    "tabulate_stud",
    "cone_stud_table",
    "pyramid_stud_table",
]


def stud_areas_at_depth(stud: m3d.Manifold, stud_height: float, depth: float
                        ) -> tuple[float, float]:
    """Frontal and transverse areas of an upright stud at a depth (plane trunk surface).

    Parameters
    ----------
    stud : manifold3d.Manifold
        Stud in its own frame (base on ``z = 0``, axis ``z``).
    stud_height : float
        Height of the stud's highest point [m].
    depth : float
        Depth of that point below the trunk surface [m], in ``[0, stud_height]``.

    Returns
    -------
    frontal : float
        Projection along x of the embedded part [m²].
    transverse : float
        Projection along z [m²].
    """
    hs = float(stud_height)
    h = float(depth)
    if not (math.isfinite(h) and 0.0 <= h <= hs * (1 + 1e-12)):
        raise ValueError(f"depth must lie in [0, stud_height = {hs!r}] m, got {depth!r}")
    if h == 0.0:
        return 0.0, 0.0
    part = stud.trim_by_plane([0.0, 0.0, 1.0], hs - h)
    return meshes.projected_area(part, "x"), meshes.projected_area(part, "z")


def mesh_spike_areas(depth: float, spike_diameter: float, spike_height: float,
                     front_cut_angle: float, back_cut_angle: float, *,
                     segments: int = meshes.DEFAULT_SEGMENTS) -> tuple[float, float]:
    """A_f and A_t of the elliptical spike by mesh boolean (upright, plane trunk surface).

    Parameters
    ----------
    depth : float
        Penetration depth h [m], in ``[0, spike_height]``.
    spike_diameter : float
        Φs [m].
    spike_height : float
        hs [m].
    front_cut_angle : float
        φ1 [rad].
    back_cut_angle : float
        φ2 [rad].
    segments : int
        Circular segments of the rod.

    Returns
    -------
    frontal : float
        A_f [m²].
    transverse : float
        A_t [m²].
    """
    solid = meshes.elliptical_spike_solid(spike_diameter, spike_height, front_cut_angle,
                                          back_cut_angle, segments=segments)
    return stud_areas_at_depth(solid, spike_height, depth)


def mesh_roller_contact_areas(reference_depth: float, trunk_diameter: float,
                              roller: RollerGeometry, *, stud: m3d.Manifold | None = None,
                              segments: int = meshes.DEFAULT_SEGMENTS,
                              trunk_segments: int = 2048) -> tuple[float, float]:
    """ΣA_t and ΣA_f of a roller by meshes: studs placed, trunk cylinder, boolean, project.

    The roller axis is ``y``, the trunk axis ``x``; the trunk's top line is at
    ``z = D_r/2 + hs − h0``. Each stud is rotated to its row angle and shifted to its
    lateral offset (:func:`~headopt.laws.feeding.roller_layout`), intersected with the
    trunk, and its embedded part projected along ``z`` (clamp direction, ΣA_t) and along
    ``x`` (feed direction, ΣA_f). Studs in rows facing away from the trunk
    (``cos θ ≤ 0``) or laterally beyond it are skipped (they cannot touch).

    Parameters
    ----------
    reference_depth : float
        h0 [m].
    trunk_diameter : float
        Trunk diameter [m]; ``math.inf`` for a plane trunk surface.
    roller : RollerGeometry
        The roller (numeric fields).
    stud : manifold3d.Manifold, optional
        Stud mesh in its own frame; default: the roller's elliptical spike.
    segments : int
        Circular segments of the spike.
    trunk_segments : int
        Circular segments of the trunk.

    Returns
    -------
    sum_transverse : float
        [m²].
    sum_frontal : float
        [m²].
    """
    if stud is None:
        stud = meshes.elliptical_spike_solid(roller.spike_diameter, roller.spike_height,
                                             roller.front_cut_angle, roller.back_cut_angle,
                                             segments=segments)
    drum = 0.5 * float(roller.diameter)
    hs = float(roller.spike_height)
    rt = 0.5 * float(trunk_diameter)
    surface = drum + hs - float(reference_depth)
    if math.isinf(rt):
        trunk = meshes.half_space_trunk(surface, extent=4 * (drum + hs))
    else:
        trunk = meshes.trunk_solid(trunk_diameter, surface, length=4 * (drum + hs),
                                   segments=trunk_segments)
    theta, y = roller_layout(roller)
    sum_t = 0.0
    sum_f = 0.0
    reach = math.hypot(drum + hs, 0.5 * float(roller.spike_diameter))
    for th, yy in zip(np.asarray(theta), np.asarray(y), strict=True):
        if math.cos(th) <= 0 or abs(yy) >= rt + roller.spike_diameter:
            continue
        # quick reject: the stud's farthest point cannot reach the trunk line
        if reach * math.cos(th) + 1e-9 < drum + hs - float(reference_depth) - 1e-3 * hs:
            if reach < (drum + hs - float(reference_depth)):
                continue
        placed = meshes.place_on_roller(stud, drum, th, yy)
        part = meshes.embedded_part(placed, trunk)
        if part.is_empty():
            continue
        sum_t += meshes.projected_area(part, "z")
        sum_f += meshes.projected_area(part, "x")
    return sum_t, sum_f


def tabulate_stud(stud: m3d.Manifold, name: str, height: float, base_width: float, *,
                  samples: int = 57) -> StudAreaTable:
    """Tabulate a stud's frontal and transverse areas against depth by the mesh route.

    Samples are denser near the tip (``depth = height·s²`` for uniform ``s``) where the
    areas curve most.

    Parameters
    ----------
    stud : manifold3d.Manifold
        Stud in its frame (base on ``z = 0``, highest point at ``height``).
    name : str
        Shape name.
    height : float
        Stud height [m].
    base_width : float
        Lateral width at the drum [m].
    samples : int
        Number of depth samples (≥ 2).

    Returns
    -------
    StudAreaTable
    """
    if int(samples) < 2:
        raise ValueError(f"samples must be >= 2, got {samples!r}")
    hs = meshes._positive("height", height)
    s = np.linspace(0.0, 1.0, int(samples))
    depths = hs * s * s
    af = np.empty_like(depths)
    at = np.empty_like(depths)
    for i, h in enumerate(depths):
        af[i], at[i] = stud_areas_at_depth(stud, hs, float(h))
    # round-off of the boolean can make a sample a hair smaller than the previous one
    af = np.maximum.accumulate(af)
    at = np.maximum.accumulate(at)
    return StudAreaTable(name=name, height=hs, base_width=float(base_width), depths=depths,
                         frontal=af, transverse=at)


def cone_stud_table(base_diameter: float, height: float, *, samples: int = 57,
                    segments: int = meshes.DEFAULT_SEGMENTS) -> StudAreaTable:
    """Tabulated areas of a conical stud (mesh route only; no closed form used).

    Parameters
    ----------
    base_diameter : float
        Base diameter [m].
    height : float
        Height [m].
    samples : int
        Depth samples.
    segments : int
        Circular segments.

    Returns
    -------
    StudAreaTable
    """
    solid = meshes.cone_stud_solid(base_diameter, height, segments=segments)
    return tabulate_stud(solid, "cone", height, base_diameter, samples=samples)


def pyramid_stud_table(base_width: float, height: float, *, samples: int = 57
                       ) -> StudAreaTable:
    """Tabulated areas of a square-pyramid stud (mesh route only).

    Parameters
    ----------
    base_width : float
        Side of the square base [m].
    height : float
        Height [m].
    samples : int
        Depth samples.

    Returns
    -------
    StudAreaTable
    """
    solid = meshes.pyramid_stud_solid(base_width, height)
    return tabulate_stud(solid, "pyramid", height, base_width, samples=samples)
