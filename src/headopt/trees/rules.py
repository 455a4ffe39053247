"""The rules of the Weber & Penn (1995) model as small pure functions.

Each function states one rule of the paper (section numbers of Weber & Penn 1995) so
that it can be checked against a hand-computed case. Angles are in degrees where the
parameter files use degrees (the rule functions say so), lengths in metres.

References
----------
Weber, J. and Penn, J. (1995). Creation and rendering of realistic trees. Proceedings of
SIGGRAPH '95, 119-128. doi:10.1145/218380.218427.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "shape_ratio",
    "trunk_length",
    "child_length",
    "child_radius",
    "taper_radius",
    "flare_factor",
    "lobe_factor",
    "lobed_area_factor",
    "helix_radius",
    "branch_counts_per_segment",
    "substem_total",
    "segment_curve_angles",
    "down_angle",
    "split_counts",
]


def shape_ratio(shape: int, ratio, *, prune_width_peak: float = 0.5,
                prune_power_low: float = 0.5, prune_power_high: float = 0.5) -> np.ndarray:
    """Shape-ratio function of the tree's silhouette (Weber & Penn §4.3).

    Parameters
    ----------
    shape : int
        Shape code 0-8: conical, spherical, hemispherical, cylindrical, tapered
        cylindrical, flame, inverse conical, tend flame, envelope.
    ratio : array_like
        Position ratio in [0, 1] [-] (1 at the base of the crown, 0 at the top).
    prune_width_peak, prune_power_low, prune_power_high : float
        Envelope parameters used by shape 8 [-].

    Returns
    -------
    numpy.ndarray
        Length factor of a child stem [-].
    """
    r = np.clip(np.asarray(ratio, dtype=float), 0.0, 1.0)
    if shape == 0:
        return 0.2 + 0.8 * r
    if shape == 1:
        return 0.2 + 0.8 * np.sin(np.pi * r)
    if shape == 2:
        return 0.2 + 0.8 * np.sin(0.5 * np.pi * r)
    if shape == 3:
        return np.ones_like(r)
    if shape == 4:
        return 0.5 + 0.5 * r
    if shape == 5:
        return np.where(r <= 0.7, r / 0.7, (1.0 - r) / 0.3)
    if shape == 6:
        return 1.0 - 0.8 * r
    if shape == 7:
        return np.where(r <= 0.7, 0.5 + 0.5 * r / 0.7, 0.5 + 0.5 * (1.0 - r) / 0.3)
    if shape == 8:
        peak = 1.0 - prune_width_peak
        low = np.where(r < peak, (r / max(peak, 1e-12)) ** prune_power_high, 0.0)
        high = np.where(r >= peak, ((1.0 - r) / max(1.0 - peak, 1e-12)) ** prune_power_low, 0.0)
        return np.where(r < peak, low, high)
    raise ValueError(f"shape: expected an integer 0-8, got {shape!r}")


def trunk_length(scale_tree: float, length: float, length_variation_draw: float) -> float:
    """Trunk length: ``(0Length + U(0LengthV)) * scale_tree`` [m] (§4.1).

    Parameters
    ----------
    scale_tree : float
        Tree size ``Scale + U(ScaleV)`` [m].
    length : float
        ``0Length`` [-].
    length_variation_draw : float
        The drawn ``U(0LengthV)`` [-].
    """
    return (length + length_variation_draw) * scale_tree


def child_length(level: int, parent_length, offset, length_child_max, shape: int,
                 base_length: float = 0.0) -> np.ndarray:
    """Length of a child stem (§4.3).

    For children of the trunk (``level == 1``):
    ``L_parent * length_child_max * ShapeRatio(Shape, (L_parent - offset)/(L_parent - base))``;
    for deeper levels: ``length_child_max * (L_parent - 0.6 * offset)``.

    Parameters
    ----------
    level : int
        Level of the child (1 = branch of the trunk).
    parent_length : array_like
        Length of the parent stem [m].
    offset : array_like
        Distance of the child's base from the parent's base along the parent [m].
    length_child_max : array_like
        ``nLength + U(nLengthV)`` of the child's level [-].
    shape : int
        ``Shape`` code.
    base_length : float
        Bare length of the trunk ``BaseSize * scale_tree`` [m] (level 1 only).
    """
    parent_length = np.asarray(parent_length, dtype=float)
    offset = np.asarray(offset, dtype=float)
    if level == 1:
        span = np.maximum(parent_length - base_length, 1e-12)
        return parent_length * length_child_max * shape_ratio(shape,
                                                              (parent_length - offset) / span)
    return length_child_max * (parent_length - 0.6 * offset)


def child_radius(parent_radius, child_length_, parent_length, ratio_power,
                 parent_radius_at_offset) -> np.ndarray:
    """Base radius of a child: ``r_parent * (L_child / L_parent) ** RatioPower`` [m] (§4.4).

    It is capped at the parent's radius at the insertion point.

    Parameters
    ----------
    parent_radius : array_like
        Base radius of the parent stem [m].
    child_length_ : array_like
        Length of the child [m].
    parent_length : array_like
        Length of the parent [m].
    ratio_power : float
        ``RatioPower`` [-].
    parent_radius_at_offset : array_like
        Radius of the parent at the child's base [m].
    """
    ratio = np.maximum(np.asarray(child_length_, float), 0.0) / np.asarray(parent_length, float)
    r = np.asarray(parent_radius, float) * ratio ** ratio_power
    return np.minimum(r, parent_radius_at_offset)


def taper_radius(z, stem_radius, stem_length, taper) -> np.ndarray:
    """Radius along a stem under the taper rule, values 0-3 (§4.4).

    ``nTaper`` in [0, 1] tapers linearly from ``stem_radius`` to
    ``stem_radius * (1 - nTaper)``; in (1, 2] it ends in a spherical cap; in (2, 3]
    the stem is a string of spheres ("periodic" taper, depth ``nTaper - 2``).

    Parameters
    ----------
    z : array_like
        Position along the stem as a fraction of its length, 0 at the base [-].
    stem_radius : float
        Base radius of the stem (without flare) [m].
    stem_length : float
        Length of the stem [m].
    taper : float
        ``nTaper`` [-], 0-3.

    Returns
    -------
    numpy.ndarray
        Radius [m].
    """
    z = np.asarray(z, dtype=float)
    if taper < 1.0:
        unit = taper
    elif taper < 2.0:
        unit = 2.0 - taper
    else:
        unit = 0.0
    taper_z = stem_radius * (1.0 - unit * z)
    if taper < 1.0:
        return taper_z
    z2 = (1.0 - z) * stem_length
    if taper < 2.0:
        depth = np.ones_like(z)
        z3 = z2
    else:
        depth = np.where(z2 < taper_z, 1.0, taper - 2.0)
        safe = np.maximum(taper_z, 1e-300)
        z3 = np.abs(z2 - 2.0 * taper_z * np.floor(z2 / (2.0 * safe) + 0.5))
    inside = np.sqrt(np.maximum(taper_z ** 2 - (z3 - taper_z) ** 2, 0.0))
    radius = (1.0 - depth) * taper_z + depth * inside
    if taper < 2.0:
        radius = np.where(z3 >= taper_z, taper_z, radius)
    return radius


def flare_factor(z, flare: float) -> np.ndarray:
    """Trunk flare: ``Flare * (100**y - 1)/100 + 1`` with ``y = max(0, 1 - 8 z)`` (§4.4).

    Parameters
    ----------
    z : array_like
        Position along the trunk as a fraction of its length [-].
    flare : float
        ``Flare`` [-].
    """
    y = np.maximum(0.0, 1.0 - 8.0 * np.asarray(z, dtype=float))
    return flare * (100.0 ** y - 1.0) / 100.0 + 1.0


def lobe_factor(angle, lobes: int, lobe_depth: float) -> np.ndarray:
    """Sinusoidal section radius of the trunk: ``1 + LobeDepth * sin(Lobes * angle)`` (§4.4).

    Parameters
    ----------
    angle : array_like
        Angle around the section [rad].
    lobes : int
        ``Lobes`` [-].
    lobe_depth : float
        ``LobeDepth`` [-].
    """
    return 1.0 + lobe_depth * np.sin(lobes * np.asarray(angle, dtype=float))


def lobed_area_factor(lobes: int, lobe_depth: float) -> float:
    """Area of a lobed section over ``pi r**2``: ``1 + LobeDepth**2 / 2`` (0 lobes: 1).

    Parameters
    ----------
    lobes : int
        ``Lobes`` [-].
    lobe_depth : float
        ``LobeDepth`` [-].
    """
    return 1.0 + 0.5 * lobe_depth ** 2 if lobes > 0 else 1.0


def helix_radius(stem_length, curve_res: int, curve_variation_deg: float):
    """Radius of the helix a stem forms when ``nCurveV`` is negative [m] (§4.2).

    The stem winds once per segment (pitch ``L / nCurveRes``) with its tangent at
    ``|nCurveV|`` from the stem axis: ``r = tan|nCurveV| * L / (2 pi nCurveRes)``.

    Parameters
    ----------
    stem_length : float or array_like
        Axial length of the stem [m].
    curve_res : int
        ``nCurveRes`` [-].
    curve_variation_deg : float
        ``nCurveV`` [deg], negative.
    """
    angle = np.deg2rad(abs(curve_variation_deg))
    return np.tan(angle) * np.asarray(stem_length, dtype=float) / (2.0 * np.pi * curve_res)


def branch_counts_per_segment(per_segment: float, n_segments: int,
                              weights=None, error: float = 0.0) -> tuple[np.ndarray, float]:
    """Whole number of child stems per segment, carrying the fractional part (§4.5).

    Each segment takes ``floor(per_segment * weight + error + 0.5)`` stems and passes the
    rounding error (wanted minus taken) on to the next segment.

    Parameters
    ----------
    per_segment : float
        Wanted (fractional) number of stems per full segment [-].
    n_segments : int
        Number of segments [-].
    weights : array_like, optional
        Fraction of each segment that can carry stems (e.g. above the trunk's bare base)
        [-]; default all 1.
    error : float
        Error carried in from before [-].

    Returns
    -------
    counts : numpy.ndarray of int
        Stems per segment.
    error : float
        Error left after the last segment.
    """
    w = [1.0] * n_segments if weights is None else np.asarray(weights, dtype=float).tolist()
    per_segment, error = float(per_segment), float(error)
    counts = [0] * n_segments
    for k in range(n_segments):
        if w[k] <= 0.0:
            continue
        wanted = per_segment * w[k] + error
        counts[k] = max(math.floor(wanted + 0.5), 0)
        error = wanted - counts[k]
    return np.array(counts, dtype=int), float(error)


def substem_total(child_level: int, branches: float, parent_length=None,
                  grandparent_length=None, parent_length_max=None,
                  parent_offset=None) -> np.ndarray:
    """Wanted number of child stems on one parent stem (§4.5).

    * children of the trunk (``child_level == 1``): ``1Branches``;
    * children of a branch of the trunk (``child_level == 2``):
      ``nBranches * (0.2 + 0.8 * (L_parent / L_grandparent) / length_parent_max)``;
    * deeper: ``nBranches * (1 - 0.5 * offset_parent / L_grandparent)``.

    Parameters
    ----------
    child_level : int
        Level of the children.
    branches : float
        ``nBranches`` of the children's level [-].
    parent_length, grandparent_length : array_like
        Lengths of the parent and of its own parent [m].
    parent_length_max : array_like
        The parent's ``nLength + U(nLengthV)`` [-].
    parent_offset : array_like
        The parent's offset along the grandparent [m].
    """
    if child_level == 1:
        return np.asarray(float(branches))
    if child_level == 2:
        rel = np.asarray(parent_length, float) / np.asarray(grandparent_length, float)
        return branches * (0.2 + 0.8 * rel / np.maximum(parent_length_max, 1e-12))
    return branches * (1.0 - 0.5 * np.asarray(parent_offset, float)
                       / np.asarray(grandparent_length, float))


def segment_curve_angles(curve: float, curve_back: float, curve_res: int) -> np.ndarray:
    """Deterministic curve angle of each segment about its x axis [deg] (§4.2).

    Without curve-back each segment turns ``nCurve / nCurveRes``; with it, the first half
    turns ``nCurve / (nCurveRes/2)`` and the second half ``nCurveBack / (nCurveRes/2)``.
    The random part ``U(nCurveV) / nCurveRes`` is added by the generator.

    Parameters
    ----------
    curve : float
        ``nCurve`` [deg].
    curve_back : float
        ``nCurveBack`` [deg].
    curve_res : int
        ``nCurveRes`` [-].
    """
    k = np.arange(curve_res)
    if curve_back == 0.0:
        return np.full(curve_res, curve / curve_res)
    half = curve_res / 2.0
    return np.where(k < half, curve / half, curve_back / half)


def down_angle(down: float, down_variation: float, parent_length, offset,
               base_length: float, draw) -> np.ndarray:
    """Down angle of a child from its parent's axis [deg] (§4.6).

    ``nDownAngleV >= 0``: ``nDownAngle + U(nDownAngleV)`` (``draw`` is the uniform draw in
    [-1, 1]); ``nDownAngleV < 0``: ``nDownAngle + nDownAngleV * (1 - 2 ShapeRatio(0,
    (L_parent - offset)/(L_parent - base)))`` (no random part).

    Parameters
    ----------
    down, down_variation : float
        ``nDownAngle``, ``nDownAngleV`` [deg].
    parent_length, offset : array_like
        Parent length and the child's offset on it [m].
    base_length : float
        Bare base of the parent (trunk only, else 0) [m].
    draw : array_like
        Uniform draws in [-1, 1] [-].
    """
    if down_variation >= 0.0:
        return down + down_variation * np.asarray(draw, float)
    span = np.maximum(np.asarray(parent_length, float) - base_length, 1e-12)
    ratio = (np.asarray(parent_length, float) - np.asarray(offset, float)) / span
    return down + down_variation * (1.0 - 2.0 * shape_ratio(0, ratio))


def split_counts(seg_splits: float, n_segments: int, base_splits: int = 0,
                 error: float = 0.0) -> tuple[np.ndarray, float]:
    """Clones made at the end of each segment of a stem, error carried (§4.2).

    Segment 0 of the trunk uses ``0BaseSplits`` (when positive); otherwise each segment
    but the last makes ``floor(nSegSplits + error + 0.5)`` clones and carries the error.

    Parameters
    ----------
    seg_splits : float
        ``nSegSplits`` [-].
    n_segments : int
        ``nCurveRes`` [-].
    base_splits : int
        ``0BaseSplits`` for the trunk, else 0 [-].
    error : float
        Carried-in error [-].
    """
    counts = np.zeros(n_segments, dtype=int)
    for k in range(n_segments - 1):
        if k == 0 and base_splits > 0:
            counts[k] = base_splits
            continue
        wanted = seg_splits + error
        counts[k] = int(np.floor(wanted + 0.5))
        error = wanted - counts[k]
    return counts, float(error)
