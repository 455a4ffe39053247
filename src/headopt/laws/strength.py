"""Strength checks: knife blade and spike root bending (elementary beam theory).

Blade (section model)
---------------------
The blade (the thin lip of the knife, from the stiff knife body to the edge) is a
cantilever of length ``knife.length`` (root section to the edge) loaded at the edge by
the component of the cutting force normal to the blade face (pass the whole cutting
force for a conservative check, or its projection); the root
moment is ``M = F · arm`` and the largest bending stress is ``σ = M / Z``. The root
section is ``knife.width`` wide (along the edge):

* plain blade: a rectangle ``width × e``, ``Z = width · e² / 6``;
* ribbed blade: a web of thickness ``e`` with ribs of width ``w`` at pitch ``λ`` on one
  face, standing ``h = e_rib - e`` proud of the web (``e_rib`` is the total thickness
  across a rib). Per unit width the section is the web (``1 × e``) plus a rib fraction
  ``φ = w/λ`` of a ``1 × h`` strip on top: centroid ``ȳ`` from the plain face, second
  moment ``I'`` by the parallel-axis theorem, extreme fibre ``c = max(ȳ, e_rib - ȳ)``,
  and ``Z = width · I' / c``. This is exact when the width holds a whole number of
  pitches (the per-pitch section repeated); otherwise it is the pitch-averaged section.

Ribs always raise the second moment ``I`` above that of the bare web (and keep it below
that of a plain plate of the full thickness ``e_rib``) while the web stays thin where the
wood is cut. The section modulus ``Z = I/c`` rises too for ribs of useful size, but a
short, narrow rib can lower it: its tip becomes the extreme fibre (``c`` jumps from
``e/2`` to ``e_rib - ȳ``) before it adds much ``I``. The stress check uses ``Z`` as it is,
so an optimiser sees that penalty.

Spike
-----
A spike is a circular rod of diameter ``d`` cantilevered from the roller; its share of
the feed force acts at a lever arm from the root: ``σ = 32 F arm / (π d³)``. The arm
can be given, or computed as the distance from the root to the centroid of the frontal
area of the embedded part (:func:`frontal_area_lever_arm`).

All laws run on numpy arrays and on CasADi symbols.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from headopt.laws import backend as bk
from headopt.laws.delimbing import KnifeGeometry

__all__ = [
    "blade_second_moment",
    "blade_section_modulus",
    "blade_bending_stress",
    "spike_section_modulus",
    "spike_root_bending_stress",
    "frontal_area_lever_arm",
]


def _blade_section(knife: KnifeGeometry):
    e = knife.thickness
    has_ribs = knife.rib_pitch > 0
    phi = bk.where(has_ribs, knife.rib_width / bk.where(has_ribs, knife.rib_pitch, 1.0), 0.0)
    h = bk.where(has_ribs, bk.fmax(knife.rib_thickness - e, 0.0), 0.0)
    area = e + phi * h
    y_bar = (0.5 * e * e + phi * h * (e + 0.5 * h)) / area
    inertia = (e**3 / 12.0 + e * (y_bar - 0.5 * e) ** 2
               + phi * (h**3 / 12.0 + h * (e + 0.5 * h - y_bar) ** 2))
    extreme = bk.fmax(y_bar, e + h - y_bar)
    return knife.width * inertia, extreme


def blade_second_moment(knife: KnifeGeometry):
    """Second moment of area of the blade's root section about its centroid [m⁴].

    Parameters
    ----------
    knife : KnifeGeometry
        The knife (``width``, ``thickness`` and rib fields, in m).

    Returns
    -------
    array_like or casadi.SX
        I [m⁴]; ``width · e³ / 12`` for a plain knife. Ribs always raise it.
    """
    return _blade_section(knife)[0]


def blade_section_modulus(knife: KnifeGeometry):
    """Elastic section modulus of the blade's root section, I / c [m³] (see module).

    Parameters
    ----------
    knife : KnifeGeometry
        The knife (``width``, ``thickness`` and rib fields, in m).

    Returns
    -------
    array_like or casadi.SX
        Z [m³]; ``width · e² / 6`` for a plain knife.
    """
    inertia, extreme = _blade_section(knife)
    return inertia / extreme


def blade_bending_stress(force, knife: KnifeGeometry, lever_arm=None):
    """Largest bending stress at the blade root under the cutting load.

    Parameters
    ----------
    force : array_like or casadi.SX
        Load normal to the blade face at the edge (e.g. the cutting force F(p)) [N].
    knife : KnifeGeometry
        The knife.
    lever_arm : array_like or casadi.SX, optional
        Distance from the root section to the load [m]; default ``knife.length``.

    Returns
    -------
    array_like or casadi.SX
        σ = F · arm / Z [Pa].
    """
    bk.require_nonnegative("force", force)
    arm = knife.length if lever_arm is None else lever_arm
    bk.require_positive("lever_arm", arm)
    return force * arm / blade_section_modulus(knife)


def spike_section_modulus(spike_diameter):
    """Section modulus of a circular rod, π d³ / 32 [m³].

    Parameters
    ----------
    spike_diameter : array_like or casadi.SX
        d [m].

    Returns
    -------
    array_like or casadi.SX
        Z [m³].
    """
    bk.require_positive("spike_diameter", spike_diameter)
    return bk.PI * spike_diameter**3 / 32.0


def spike_root_bending_stress(force, spike_diameter, lever_arm):
    """Bending stress at the root of a spike (circular rod), 32 F arm / (π d³).

    Parameters
    ----------
    force : array_like or casadi.SX
        The spike's share of the feed force, normal to its axis [N].
    spike_diameter : array_like or casadi.SX
        Φs [m].
    lever_arm : array_like or casadi.SX
        Distance from the root to the load's line of action [m] (e.g.
        :func:`frontal_area_lever_arm`).

    Returns
    -------
    array_like or casadi.SX
        σ [Pa].
    """
    bk.require_nonnegative("force", force)
    bk.require_positive("lever_arm", lever_arm)
    return force * lever_arm / spike_section_modulus(spike_diameter)


@functools.lru_cache(maxsize=8)
def _gauss_legendre(nodes: int):
    """Gauss-Legendre nodes and weights on [0, 1] (fixed data: made once per count)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    return tuple(float(v) for v in 0.5 * (1.0 + x)), tuple(float(v) for v in 0.5 * w)


def frontal_area_lever_arm(depth, spike_height, frontal_area: Callable, nodes: int = 16,
                           breakpoint=None, *, at_once: bool = False):
    """Distance from the spike root to the centroid of the embedded frontal area.

    With ``A_f(y)`` the frontal area of the part within ``y`` of the tip, the strip at
    ``y`` has width ``dA_f/dy``; its centroid lies ``ȳ = h - ∫_0^h A_f dy / A_f(h)``
    below the tip (integration by parts), so the arm from the root is
    ``spike_height - h + ∫_0^h A_f(y) dy / A_f(h)``.

    The integral is Gauss-Legendre with ``nodes`` points after the substitution
    ``y = y1·u²`` on ``[0, y1]`` (which makes a tip area growing like ``y^(k/2)`` smooth,
    e.g. an elliptical cap), and plain Gauss-Legendre on ``[y1, h]``, where
    ``y1 = min(breakpoint, h)`` is the depth at which ``A_f`` changes form (e.g. where
    the shank rectangle starts). Each piece is then smooth and the rule converges
    to round-off.

    Parameters
    ----------
    depth : array_like or casadi.SX
        h, penetration of the spike tip into the wood [m], in (0, spike_height].
    spike_height : array_like or casadi.SX
        hs, protrusion of the spike from the roller [m].
    frontal_area : callable
        ``frontal_area(y) -> A_f`` [m²] for a depth y [m] (e.g. a closure over
        ``headopt.laws.feeding.spike_frontal_area``), backend-neutral.
    nodes : int
        Gauss-Legendre points per piece.
    breakpoint : array_like or casadi.SX, optional
        Depth where ``A_f`` changes form [m]; None for a single piece.
    at_once : bool
        ``frontal_area`` takes a 1-D array of depths (numbers: a scalar ``depth``,
        ``spike_height`` and ``breakpoint``): the nodes go in one call, elementwise the
        same values as one call each, summed in the same order.

    Returns
    -------
    array_like or casadi.SX
        Lever arm [m].
    """
    bk.require_positive("depth", depth)
    bk.require_positive("spike_height", spike_height)
    if not (bk.is_symbolic(depth) or bk.is_symbolic(spike_height)) and np.any(
            np.asarray(depth, dtype=float) > np.asarray(spike_height, dtype=float)):
        raise ValueError(f"depth must be <= spike_height, got depth={depth!r}, "
                         f"spike_height={spike_height!r}")
    u, w = _gauss_legendre(nodes)
    y1 = depth if breakpoint is None else bk.fmin(bk.fmax(breakpoint, 0.0), depth)
    at_once = at_once and not bk.is_symbolic(depth, spike_height, breakpoint) \
        and np.ndim(depth) == 0
    if at_once:  # the areas of all nodes of a piece in one call
        ua = np.asarray(u)
        areas = frontal_area(y1 * ua * ua)
    else:
        areas = [frontal_area(y1 * ui * ui) for ui in u]
    integral = 0.0
    for ui, wi, area in zip(u, w, areas, strict=True):
        integral = integral + wi * area * 2.0 * ui * y1
    if breakpoint is not None:
        rest = depth - y1
        areas = frontal_area(y1 + rest * np.asarray(u)) if at_once else [
            frontal_area(y1 + rest * ui) for ui in u]
        for wi, area in zip(w, areas, strict=True):
            integral = integral + wi * area * rest
    return spike_height - depth + integral / frontal_area(depth)
