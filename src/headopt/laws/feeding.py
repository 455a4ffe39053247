"""Spiked feed roller against a trunk: spike areas, roller contact, c_adh (paper §2.1).

The spike solid
---------------
A spike is a steel rod of diameter ``Φs`` (radius ``R = Φs/2``) standing ``hs`` proud of
the roller drum, its tip made by two oblique plane cuts. In the spike frame the axis is
``z`` (radial, ``z = 0`` on the drum, ``z = hs`` at the tip), ``x`` is the feed direction
and ``y`` the lateral direction (along the roller axis). With ``t1 = tan φ1`` and
``t2 = tan φ2`` (``φ1`` front cut angle, ``φ2`` back cut angle, both measured from the
rod's cross-section plane) the solid is::

    x² + y² ≤ R²,   0 ≤ z ≤ hs,
    z ≤ hs − t1·(x + R)            (front cut: an elliptical face from the tip edge x = −R)
    z ≤ hs − a_f − t2·x            (back cut: a steeper bevel from the rod axis x = 0)

with ``a_f = R·t1`` the radial drop of the front face between the tip (``x = −R``) and
the rod axis. The back cut passes through the line ``x = 0, z = hs − a_f`` of the front
face and is active only for ``x > 0`` (it requires ``φ2 ≥ φ1``; ``φ2 = φ1`` means a single
cut). Admissible angles: ``0 < φ1 ≤ φ2 < π/2`` and ``a_f ≤ hs`` (the front face must not
reach the drum before the axis).

Closed forms (exact for this solid, penetration depth ``h`` measured along the axis from
the tip, the trunk surface taken as a plane normal to the spike axis):

* Frontal area (projection along x, Eq. 1). The silhouette seen along x is a rectangle
  ``Φs × (hs − a_f)`` under a half-ellipse of semi-axes ``R`` (lateral) and ``a_f``
  (radial); the back cut lies at ``x ≥ 0`` and never reaches the silhouette edge
  ``x = −sqrt(R² − y²)``. The embedded part ``z ≥ hs − h`` projects to the cap of that
  half-ellipse beyond the chord at ``a'_f = a_f − h`` from its centre, plus the shank
  rectangle ``Φs·a_r`` with ``a_r = h − a_f`` once ``h > a_f``::

      A_f = [Φs·max(h − a_f, 0) + (a_f·Φs/4)(π − r_f − sin r_f)]·cos θ_r,
      r_f = 2 arcsin(max(a_f − h, 0)/a_f).

* Transverse area (projection along z, Eq. 2). The top of the solid falls monotonically
  with x, so the embedded part projects onto the disc cut by a chord ``x = X(h)``::

      X(h) = h/t1 − R              for h ≤ a_f   (chord on the front face)
      X(h) = (h − a_f)/t2          for h > a_f   (chord on the back face)
      A_t = (R²/2)(π + r_t + sin r_t),  r_t = 2 arcsin(clip(X/R, −1, 1))

  (the disc minus the cap beyond the chord: Eq. 2 with ``a_t = b_t = R``).

Both are exact where the trunk surface over the spike's footprint is a plane normal to the
spike axis. On the roller the trunk is a cylinder and the rows are tilted; the model of the
paper (used here) takes each spike's depth at its axis, ``h_i = h0 − clearance_i``, and
projects with ``cos θ``. :mod:`headopt.geometry.stud_areas` measures the error of that
approximation against a boolean of the real solids.

Non-smooth points (for gradient-based use): ``A_f`` and ``A_t`` are C¹ at ``h = 0``
(they grow like ``h^{3/2}``); ``A_f`` is C¹ at ``h = a_f`` and has a kink at ``h = hs``
(depth capped); ``A_t`` has a kink where the chord moves from the front to the back face
(``h = a_f``) and where it leaves the disc (``X = R``). The lateral clearance has a kink
where a spike leaves the trunk (``|y| = r_t``). The segment areas are written with
``2·arcsin(sqrt(w/2))`` of the relative segment depth ``w`` (accurate for shallow caps;
the arcsin argument never exceeds ``sqrt(1/2)``); ``sqrt`` arguments are clipped to at
least ``1e-30``, and end values are selected with :func:`~headopt.laws.backend.where`, so
neither value nor CasADi derivative is ever NaN.

Roller contact
--------------
``N_r`` rows at angles ``θ_k = phase + 2πk/N_r`` from the contact normal; rows with even
``k`` (the paper's odd rows: 1st, 3rd, ...) carry ``n_a = spikes_per_row_odd`` spikes,
the others ``n_b = spikes_per_row_even``, at lateral offsets ``y = (i − (n − 1)/2)·p``
with pitch ``p = (W − Φs)/(max(n_a, n_b) − 1)``: a staggered pattern when the counts
differ by one, the outer spikes flush with the roller's width. The reference depth ``h0``
is the depth of a spike tip at ``y = 0`` on the contact normal (the centre spike of an odd
row when ``phase = 0``). Spike ``(k, i)`` penetrates ::

    h_i = h0 − (r_t − sqrt(r_t² − y_i²)) − (D_r/2 + hs)(1 − cos θ_k)

(lateral clearance from the trunk's curvature, rotational clearance of the tip of its row).
Clamp equilibrium ``F_s = σ⊥·Σ A_t(h_i)·cos θ_k`` (areas projected on the clamp
direction) fixes ``h0``; ``F_e,max = σ//·Σ A_f(h_i)·cos θ_k``; ``c_adh = F_e,max/F_s``.

Two contact models (``model=`` of :func:`roller_contact_areas` and the clamp functions):

* ``"paper"`` (default, and the batch route): the paper's model above, each spike's
  closed-form areas at its tip depth times ``cos θ``. It approximates the tilt of the
  rows against the trunk and the trunk's curvature across a spike: against meshes,
  a few % on ΣA_f and up to ~25 % on ΣA_t for shallow penetration on small drums.
* ``"sections"``: exact for the placed, tilted spikes against the cylindrical trunk
  (:func:`spike_section_areas`: at each lateral position across a spike, the section is
  a convex polygon clipped by the trunk surface line; its extents along the contact
  normal and the feed are integrated by Gauss-Legendre quadrature). Within 0.15 % of
  256-segment meshes; ~5× slower than ``"paper"`` (numpy, one roller). With CasADi use
  MX symbols (the per-spike Function stays one node; SX would expand it).

Roller body contact: at ``h0 = hs`` the drum touches the trunk on the contact normal.
The spikes alone carry at most ``σ⊥·ΣA_t(hs)`` (:func:`spike_clamp_capacity`). A larger
clamp force either raises :class:`SpikeOverloadError` (``on_overload="raise"``, the
default of the single-design functions) or is accepted with ``h0 = hs`` and the excess
carried by the drum, which is assumed to transmit no feed force
(``on_overload="saturate"``, the default of the batch route, which flags it).

References
----------
.. [1] Modelling and simulation of an harvester head mechanism (ECOMEF project), §2.1,
   Eq. 1-2, Figs. 3, 5, 6, 10, 11.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import casadi as ca
import numpy as np

from headopt.errors import UnknownNameError
from headopt.laws import backend as bk

__all__ = [
    "SpikeOverloadError",
    "StudAreaTable",
    "RollerGeometry",
    "FeedingBatch",
    "front_face_drop",
    "spike_frontal_area",
    "spike_transverse_area",
    "spike_transverse_area_slope",
    "spike_section_areas",
    "SECTION_NODES",
    "roller_layout",
    "roller_spike_depths",
    "roller_contact_areas",
    "row_reach_angle",
    "spike_clamp_capacity",
    "reference_depth_for_clamp",
    "max_feed_force",
    "adhesion_coefficient",
    "adhesion_coefficient_batch",
]

# smallest relative segment depth fed to sqrt (keeps its derivative finite, see module doc)
_W_MIN = 1e-30


class SpikeOverloadError(ValueError):
    """The clamp force exceeds what the spikes can carry before the drum touches."""


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------


def _raise_on_overload(over, fs, capacity, on_overload: str) -> None:
    """Raise SpikeOverloadError naming the first design whose clamp exceeds capacity."""
    if np.any(over) and on_overload == "raise":
        first = int(np.argmax(over))
        raise SpikeOverloadError(
            f"clamp_force exceeds the spikes' capacity for {int(over.sum())} design(s) "
            f"(first index {first}: {fs[first]:.6g} N > {capacity[first]:.6g} N); "
            "use on_overload='saturate'")


def _scalar_spike_ok(d, hs, p1, p2) -> bool:
    """Fast path for plain scalars: True when valid (else the full check explains why)."""
    if not all(type(v) in (float, int, np.float64) for v in (d, hs, p1, p2)):
        return False
    return (0.0 < d < math.inf and 0.0 < hs < math.inf and 0.0 < p1 <= p2 < 0.5 * math.pi
            and 0.5 * d * math.tan(p1) <= hs * (1 + 1e-12))


def _check_spike(spike_diameter, spike_height, front_cut_angle, back_cut_angle) -> None:
    if _scalar_spike_ok(spike_diameter, spike_height, front_cut_angle, back_cut_angle):
        return
    bk.require_positive("spike_diameter", spike_diameter)
    bk.require_positive("spike_height", spike_height)
    bk.require_in_range("front_cut_angle", front_cut_angle, 0.0, np.pi / 2)
    bk.require_in_range("back_cut_angle", back_cut_angle, 0.0, np.pi / 2)
    if bk.is_symbolic(spike_diameter, spike_height, front_cut_angle, back_cut_angle):
        return
    phi1 = np.asarray(front_cut_angle, dtype=float)
    phi2 = np.asarray(back_cut_angle, dtype=float)
    if np.any(phi1 <= 0) or np.any(phi1 >= np.pi / 2):
        raise ValueError(f"front_cut_angle must lie in (0, pi/2) rad, got {front_cut_angle!r}")
    if np.any(phi2 >= np.pi / 2):
        raise ValueError(f"back_cut_angle must be < pi/2 rad, got {back_cut_angle!r}")
    if np.any(phi2 < phi1):
        raise ValueError(f"back_cut_angle ({back_cut_angle!r}) must be >= front_cut_angle "
                         f"({front_cut_angle!r}): a shallower back cut would not cut the rod")
    drop = 0.5 * np.asarray(spike_diameter, dtype=float) * np.tan(phi1)
    if np.any(drop > np.asarray(spike_height, dtype=float) * (1 + 1e-12)):
        raise ValueError(
            "front_cut_angle too steep for the spike: the front face drop "
            f"(spike_diameter/2)*tan(front_cut_angle) = {drop!r} m exceeds spike_height "
            f"{spike_height!r} m")


def _check_depth(depth, spike_height) -> None:
    if type(depth) in (float, int, np.float64) and type(spike_height) in (float, int, np.float64):
        if math.isfinite(depth) and depth <= spike_height * (1 + 1e-12):
            return
    if bk.is_symbolic(depth, spike_height):
        return
    d = np.asarray(depth, dtype=float)
    if not np.all(np.isfinite(d)):
        raise ValueError(f"depth must be finite, got {depth!r}")
    if np.any(d > np.asarray(spike_height, dtype=float) * (1 + 1e-12)):
        raise ValueError(f"depth {depth!r} m is beyond the spike (spike_height "
                         f"{spike_height!r} m): the roller body would be in the trunk")


# ---------------------------------------------------------------------------
# single spike: backend-neutral cores (no validation)
# ---------------------------------------------------------------------------


def front_face_drop(spike_diameter, front_cut_angle):
    """Radial drop ``a_f`` of the front cut face from the tip to the rod axis.

    Parameters
    ----------
    spike_diameter : float or array or casadi.SX
        Rod diameter Φs [m].
    front_cut_angle : float or array or casadi.SX
        Front cut angle φ1 from the rod's cross-section plane [rad].

    Returns
    -------
    float or array or casadi.SX
        ``a_f = (Φs/2)·tan φ1`` [m], the radial semi-axis of the frontal half-ellipse.
    """
    return 0.5 * spike_diameter * bk.tan(front_cut_angle)


def _segment(w):
    """Area of the segment of depth ``w`` of a unit circle, for ``0 < w <= 1``.

    ``arccos(1 - w) - (1 - w)·sqrt(w(2 - w))`` written as ``2·arcsin(sqrt(w/2)) - ...``
    so that small depths keep their relative accuracy (no ``1 - w`` inside an arcsin
    near 1) and the arcsin argument stays below ``sqrt(1/2)``. Callers clip ``w`` into
    ``[_W_MIN, 1]`` so that the sqrt's derivative stays finite.
    """
    return 2.0 * bk.arcsin(bk.sqrt(0.5 * w)) - (1.0 - w) * bk.sqrt(w * (2.0 - w))


def _frontal_core(h, R, hs, t1):
    a_f = R * t1
    hc = bk.fmin(h, hs)
    v = bk.clip(hc / a_f, _W_MIN, 1.0)
    cap = a_f * R * _segment(v)  # Eq. 1: (a_f Φs/4)(π - r_f - sin r_f), r_f = 2 asin(1 - v)
    rect = 2.0 * R * bk.fmax(hc - a_f, 0.0)
    return bk.where(h > 0, cap + rect, 0.0 * h)


def _chord_depth(h, R, hs, t1, t2):
    """Depth ``w = (X + R)/R`` of the chord into the unit disc (0 at the tip edge)."""
    a_f = R * t1
    hc = bk.fmin(h, hs)
    return bk.where(hc <= a_f, hc / a_f, 1.0 + (hc - a_f) / (t2 * R))


def _transverse_core(h, R, hs, t1, t2):
    return _transverse_from_w(h, _chord_depth(h, R, hs, t1, t2), R)


def _transverse_from_w(h, w, R):
    # the smaller of the two pieces the chord cuts: the embedded part before the centre
    # (w <= 1), or the cap left out beyond it (disc minus a cap, 1 < w < 2)
    sg = _segment(bk.clip(bk.fmin(w, 2.0 - w), _W_MIN, 1.0))
    part = bk.where(w <= 1.0, sg, bk.where(w < 2.0, bk.PI - sg, bk.PI + 0.0 * w))
    return bk.where(h > 0, R * R * part, 0.0 * h)


def _transverse_slope_np(h, R, hs, t1, t2, w=None):
    """dA_t/dh (numpy): chord length ``2R·sqrt(w(2 - w))`` times dX/dh."""
    if w is None:
        w = _chord_depth(h, R, hs, t1, t2)
    inside = (h > 0) & (h < hs) & (w < 2.0)
    dxdh = np.where(h <= R * t1, 1.0 / t1, 1.0 / t2)
    chord = 2.0 * R * np.sqrt(np.clip(w * (2.0 - w), 0.0, 1.0))
    return np.where(inside, chord * dxdh, 0.0)


# ---------------------------------------------------------------------------
# single spike: public laws
# ---------------------------------------------------------------------------


def spike_frontal_area(depth, spike_diameter, spike_height, front_cut_angle, back_cut_angle,
                       row_angle=0.0):
    """Frontal area A_f of the embedded part of an elliptical spike (paper Eq. 1).

    The embedded part (the spike beyond ``spike_height − depth`` from the drum) projected
    on the plane normal to the feed direction: an elliptical cap, plus the shank rectangle
    ``Φs·(h − a_f)`` once the depth passes the front face drop ``a_f``; times
    ``cos(row_angle)`` for a row rotated from the contact normal.

    Parameters
    ----------
    depth : float or array or casadi.SX
        Penetration depth h of the tip into the trunk [m]; ``depth <= 0`` gives 0
        (no contact); ``depth > spike_height`` raises (the drum would be in the trunk).
    spike_diameter : float or array or casadi.SX
        Rod diameter Φs [m].
    spike_height : float or array or casadi.SX
        Height hs of the tip above the drum [m].
    front_cut_angle : float or array or casadi.SX
        Front cut angle φ1 from the rod's cross-section plane [rad].
    back_cut_angle : float or array or casadi.SX
        Back cut angle φ2 ≥ φ1 [rad] (does not change A_f; checked for validity).
    row_angle : float or array or casadi.SX
        Angle θ_r of the spike's row from the contact normal [rad].

    Returns
    -------
    float or array or casadi.SX
        A_f [m²].

    Raises
    ------
    ValueError
        Naming the argument: non-positive sizes, angles out of range, depth beyond the
        spike.

    References
    ----------
    .. [1] ECOMEF harvester-head paper, §2.1, Eq. 1, Fig. 6a.
    """
    _check_spike(spike_diameter, spike_height, front_cut_angle, back_cut_angle)
    _check_depth(depth, spike_height)
    R = 0.5 * spike_diameter
    return _frontal_core(depth, R, spike_height, bk.tan(front_cut_angle)) * bk.cos(row_angle)


def spike_transverse_area(depth, spike_diameter, spike_height, front_cut_angle, back_cut_angle,
                          row_angle=0.0):
    """Transverse area A_t of the embedded part of an elliptical spike (paper Eq. 2).

    The embedded part projected on the plane normal to the spike axis (the gripping
    direction): the rod's disc minus the cap beyond the chord where the cut faces meet
    the trunk surface; times ``cos(row_angle)`` to project it on the clamp direction.

    Parameters
    ----------
    depth : float or array or casadi.SX
        Penetration depth h [m]; ``<= 0`` gives 0, ``> spike_height`` raises.
    spike_diameter : float or array or casadi.SX
        Rod diameter Φs [m].
    spike_height : float or array or casadi.SX
        Height hs [m].
    front_cut_angle : float or array or casadi.SX
        Front cut angle φ1 [rad].
    back_cut_angle : float or array or casadi.SX
        Back cut angle φ2 ≥ φ1 [rad].
    row_angle : float or array or casadi.SX
        Angle of the spike's row from the contact normal [rad] (default 0).

    Returns
    -------
    float or array or casadi.SX
        A_t [m²].

    Raises
    ------
    ValueError
        Naming the argument, as :func:`spike_frontal_area`.

    References
    ----------
    .. [1] ECOMEF harvester-head paper, §2.1, Eq. 2, Fig. 6b.
    """
    _check_spike(spike_diameter, spike_height, front_cut_angle, back_cut_angle)
    _check_depth(depth, spike_height)
    R = 0.5 * spike_diameter
    t1 = bk.tan(front_cut_angle)
    t2 = bk.tan(back_cut_angle)
    return _transverse_core(depth, R, spike_height, t1, t2) * bk.cos(row_angle)


def spike_transverse_area_slope(depth, spike_diameter, spike_height, front_cut_angle,
                                back_cut_angle):
    """Derivative dA_t/dh of :func:`spike_transverse_area` (numpy only).

    Equal to the chord length ``2·sqrt(R² − X²)`` times ``dX/dh`` (``1/tan φ1`` on the
    front face, ``1/tan φ2`` on the back face); 0 outside ``0 < h < hs`` and once the
    chord has left the disc. Used by the Newton steps of the batch clamp solver.

    Parameters
    ----------
    depth : float or array
        Penetration depth h [m].
    spike_diameter : float or array
        Rod diameter Φs [m].
    spike_height : float or array
        Height hs [m].
    front_cut_angle : float or array
        Front cut angle φ1 [rad].
    back_cut_angle : float or array
        Back cut angle φ2 [rad].

    Returns
    -------
    numpy.ndarray
        dA_t/dh [m].
    """
    _check_spike(spike_diameter, spike_height, front_cut_angle, back_cut_angle)
    return _transverse_slope_np(np.asarray(depth, dtype=float), 0.5 * np.asarray(spike_diameter),
                                np.asarray(spike_height, dtype=float), np.tan(front_cut_angle),
                                np.tan(back_cut_angle))


# ---------------------------------------------------------------------------
# studs without closed form: a tabulated area-versus-depth function
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class StudAreaTable:
    """Areas of a stud shape tabulated against depth (numeric route, numpy only).

    Built by :func:`headopt.geometry.stud_areas.tabulate_stud` from a mesh of the stud;
    :func:`roller_contact_areas` uses it in place of the elliptical closed forms when a
    :class:`RollerGeometry` carries one. Linear interpolation between samples; 0 at and
    below depth 0; the last sample beyond the table.

    Attributes
    ----------
    name : str
        Shape name (e.g. ``"cone"``).
    height : float
        Stud height above the drum [m] (the last depth sample).
    base_width : float
        Lateral width of the stud at the drum [m] (sets the lateral pitch).
    depths : numpy.ndarray
        Increasing depths from 0 to ``height`` [m].
    frontal : numpy.ndarray
        Frontal area at each depth [m²] (non-decreasing).
    transverse : numpy.ndarray
        Transverse area at each depth [m²] (non-decreasing).
    """

    name: str
    height: float
    base_width: float
    depths: np.ndarray = field(repr=False)
    frontal: np.ndarray = field(repr=False)
    transverse: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        d = np.asarray(self.depths, dtype=float)
        problems = []
        for name in ("frontal", "transverse"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != d.shape:
                problems.append(f"{name} has shape {a.shape}, depths {d.shape}")
            elif not np.all(np.isfinite(a)) or np.any(a < 0) or np.any(np.diff(a) < -1e-15):
                problems.append(f"{name} must be finite, >= 0 and non-decreasing")
        if d.ndim != 1 or d.size < 2 or np.any(np.diff(d) <= 0) or abs(d[0]) > 1e-15:
            problems.append("depths must be a 1-D increasing array starting at 0")
        elif abs(d[-1] - self.height) > 1e-9 * self.height:
            problems.append(f"depths must end at height {self.height!r}")
        if not self.base_width > 0:
            problems.append(f"base_width must be > 0, got {self.base_width!r}")
        if problems:
            raise ValueError(f"StudAreaTable {self.name!r}: " + "; ".join(problems))

    def _interp(self, depth, values):
        if bk.is_symbolic(depth):
            raise TypeError(f"StudAreaTable {self.name!r} is numpy-only; CasADi symbols need "
                            "the elliptical closed form")
        h = np.asarray(depth, dtype=float)
        return np.where(h > 0, np.interp(h, self.depths, values), 0.0)

    def frontal_area(self, depth):
        """Frontal area at ``depth`` [m] → [m²]."""
        return self._interp(depth, self.frontal)

    def transverse_area(self, depth):
        """Transverse area at ``depth`` [m] → [m²]."""
        return self._interp(depth, self.transverse)


# ---------------------------------------------------------------------------
# roller pattern
# ---------------------------------------------------------------------------


_ROLLER_FLOAT_FIELDS = ("diameter", "width", "phase", "spike_diameter", "spike_height",
                        "front_cut_angle", "back_cut_angle")
_ROLLER_INT_FIELDS = ("rows", "spikes_per_row_odd", "spikes_per_row_even")


@dataclass(frozen=True)
class RollerGeometry:
    """A spiked feed roller (SI units).

    Attributes
    ----------
    diameter : float or casadi.SX
        Drum diameter D_r at the spike base [m].
    width : float or casadi.SX
        Roller width W along its axis [m].
    rows : int
        Number of spike rows N_r around the circumference.
    spikes_per_row_odd : int
        Spikes n_a in the 1st, 3rd, ... rows (row 0 at ``phase`` is one of them).
    spikes_per_row_even : int
        Spikes n_b in the 2nd, 4th, ... rows.
    phase : float or casadi.SX
        Angle of row 0 from the contact normal [rad] (0, π/N_r, 2π/N_r in the paper).
    spike_diameter : float or casadi.SX
        Spike rod diameter Φs [m].
    spike_height : float or casadi.SX
        Spike height hs above the drum [m].
    front_cut_angle : float or casadi.SX
        Front cut angle φ1 [rad].
    back_cut_angle : float or casadi.SX
        Back cut angle φ2 ≥ φ1 [rad].
    stud : StudAreaTable or None
        A tabulated non-elliptical stud replacing the closed forms (numpy only); its
        ``height`` must equal ``spike_height`` and its ``base_width`` ``spike_diameter``.
    """

    diameter: Any
    width: Any
    rows: int
    spikes_per_row_odd: int
    spikes_per_row_even: int
    phase: Any
    spike_diameter: Any
    spike_height: Any
    front_cut_angle: Any
    back_cut_angle: Any
    stud: StudAreaTable | None = None

    def __post_init__(self) -> None:
        problems = []
        for name in _ROLLER_INT_FIELDS:
            v = getattr(self, name)
            if bk.is_symbolic(v) or not float(v).is_integer() or int(v) < 1:
                problems.append(f"{name} must be a whole number >= 1, got {v!r}")
            else:
                object.__setattr__(self, name, int(v))
        for name in ("diameter", "width"):
            try:
                bk.require_positive(name, getattr(self, name))
            except ValueError as exc:
                problems.append(str(exc))
        try:
            bk.require_in_range("phase", self.phase, -2 * np.pi, 2 * np.pi)
        except ValueError as exc:
            problems.append(str(exc))
        try:
            _check_spike(self.spike_diameter, self.spike_height, self.front_cut_angle,
                         self.back_cut_angle)
        except ValueError as exc:
            problems.append(str(exc))
        numeric = not bk.is_symbolic(*(getattr(self, n) for n in _ROLLER_FLOAT_FIELDS))
        if numeric and not problems:
            if self.spike_diameter > self.width:
                problems.append(f"spike_diameter {self.spike_diameter!r} m exceeds roller "
                                f"width {self.width!r} m")
            if self.stud is not None:
                if abs(self.stud.height - self.spike_height) > 1e-9 * self.spike_height:
                    problems.append(f"stud height {self.stud.height!r} m differs from "
                                    f"spike_height {self.spike_height!r} m")
                if abs(self.stud.base_width - self.spike_diameter) > 1e-9 * self.spike_diameter:
                    problems.append(f"stud base_width {self.stud.base_width!r} m differs from "
                                    f"spike_diameter {self.spike_diameter!r} m")
        if problems:
            raise ValueError("RollerGeometry: " + "; ".join(problems))

    @property
    def spike_count(self) -> int:
        """Total number of spikes on the roller."""
        n_odd_rows = (self.rows + 1) // 2
        return n_odd_rows * self.spikes_per_row_odd + (self.rows - n_odd_rows) * \
            self.spikes_per_row_even

    @classmethod
    def from_params(cls, mapping: Mapping[str, Any], spike: Mapping[str, Any] | None = None,
                    **overrides: Any) -> RollerGeometry:
        """Build a roller from a parameter-set group (SI values keyed by field name).

        Parameters
        ----------
        mapping : Mapping[str, float]
            Roller fields (``diameter`` [m], ``width`` [m], ``rows`` [-],
            ``spikes_per_row_odd`` [-], ``spikes_per_row_even`` [-], ``phase`` [rad]) and
            optionally the spike fields; e.g. ``ParameterSet.group("rollers.kesla_350")``.
        spike : Mapping[str, float], optional
            Spike fields (``spike_diameter`` [m], ``spike_height`` [m],
            ``front_cut_angle`` [rad], ``back_cut_angle`` [rad]), or the same without the
            ``spike_`` prefix (``diameter``, ``height``), e.g. a ``spikes.s22x14`` group.
        **overrides
            Field values that replace the mapping's.

        Returns
        -------
        RollerGeometry

        Raises
        ------
        KeyError
            ``UnknownNameError`` for an unknown field, naming the closest valid one.
        ValueError
            For missing fields (all listed) or invalid values.
        """
        valid = [f.name for f in fields(cls)]
        values: dict[str, Any] = {}
        if spike is not None:
            for key, v in spike.items():
                k = {"diameter": "spike_diameter", "height": "spike_height"}.get(key, key)
                values[k] = v
        values.update(mapping)
        values.update(overrides)
        unknown = [k for k in values if k not in valid]
        if unknown:
            raise UnknownNameError("roller field", unknown, valid)
        missing = [n for n in valid if n != "stud" and n not in values]
        if missing:
            raise ValueError(f"roller parameters missing field(s) {missing}")
        return cls(**values)


@functools.lru_cache(maxsize=256)
def _layout_constants(rows: int, n_odd: int, n_even: int):
    ks, us = [], []
    for k in range(rows):
        n = n_odd if k % 2 == 0 else n_even
        for i in range(n):
            ks.append(k)
            us.append(i - 0.5 * (n - 1))
    ks, us = np.asarray(ks, dtype=float), np.asarray(us, dtype=float)
    ks.setflags(write=False)
    us.setflags(write=False)
    return ks, us


def _near_rows(roller: RollerGeometry) -> list[int]:
    """Indices of the spikes whose row is within 90° + two row pitches of the normal."""
    ks, _ = _layout_constants(roller.rows, roller.spikes_per_row_odd,
                              roller.spikes_per_row_even)
    nominal = 2.0 * np.pi * ks / roller.rows
    near = np.cos(nominal) > np.cos(0.5 * np.pi + 4.0 * np.pi / roller.rows)
    return [int(i) for i in np.nonzero(near)[0]]


def roller_layout(roller: RollerGeometry):
    """Row angle and lateral offset of every spike of a roller.

    Parameters
    ----------
    roller : RollerGeometry
        The roller (its float fields may be CasADi symbols).

    Returns
    -------
    row_angle : numpy.ndarray or casadi.SX
        θ_k of each spike's row from the contact normal [rad], not wrapped.
    lateral_offset : numpy.ndarray or casadi.SX
        y of each spike from the roller's mid-plane [m].
    """
    ks, us = _layout_constants(roller.rows, roller.spikes_per_row_odd,
                               roller.spikes_per_row_even)
    n_max = max(roller.spikes_per_row_odd, roller.spikes_per_row_even)
    pitch = (roller.width - roller.spike_diameter) / max(n_max - 1, 1)
    refs = (roller.width, roller.spike_diameter, roller.phase)
    theta = roller.phase + bk.as_constant(2.0 * np.pi * ks / roller.rows, *refs)
    y = bk.as_constant(us, *refs) * pitch
    return theta, y


def _depths(h0, trunk_radius, theta, y, drum_radius, hs, R):
    inside = y * y < trunk_radius * trunk_radius
    lateral = bk.where(inside, trunk_radius - bk.safe_sqrt(trunk_radius**2 - y * y),
                       trunk_radius + hs + 0.0 * y)
    # the tip point sits at (x, z) = (-R, hs) in the spike frame: after the row's rotation
    # its height along the contact normal is (Rr + hs) cos θ + R sin θ
    rotational = (drum_radius + hs) * (1.0 - bk.cos(theta)) - R * bk.sin(theta)
    return h0 - lateral - rotational


def roller_spike_depths(reference_depth, trunk_diameter, roller: RollerGeometry):
    """Penetration depth of every spike given the reference depth h0.

    ``h_i = h0 − (r_t − sqrt(r_t² − y_i²)) − (D_r/2 + hs)(1 − cos θ_i)``; a spike beyond
    the trunk's edge (``|y| ≥ r_t``) gets a clearance larger than its height.

    Parameters
    ----------
    reference_depth : float or casadi.SX
        h0, depth of a tip at ``y = 0`` on the contact normal [m].
    trunk_diameter : float or casadi.SX
        Local trunk diameter [m].
    roller : RollerGeometry
        The roller.

    Returns
    -------
    numpy.ndarray or casadi.SX
        Signed depth of each spike [m], in :func:`roller_layout` order; negative means
        a gap (the spike does not touch).
    """
    bk.require_positive("trunk_diameter", trunk_diameter)
    theta, y = roller_layout(roller)
    return _depths(reference_depth, 0.5 * trunk_diameter, theta, y, 0.5 * roller.diameter,
                   roller.spike_height, 0.5 * roller.spike_diameter)


# ---------------------------------------------------------------------------
# exact route for placed, tilted spikes on a curved trunk: integral of sections
# ---------------------------------------------------------------------------

#: Gauss-Legendre nodes across a spike (in u, y = R sin u) of the section route;
#: 48 nodes: within 0.15 % of 256-segment meshes over the tested grid
SECTION_NODES = 48
_BIG = 1.0e3  # [m] sentinel for empty extents (far beyond any roller dimension)


def _outer(col, row):
    """Broadcast a per-spike column against a per-node row (numpy) -> 2-D arrays."""
    col = np.asarray(col, dtype=float).reshape(-1, 1)
    row = np.asarray(row, dtype=float).reshape(1, -1)
    return col + 0.0 * row, row + 0.0 * col


def _section_core(h0, trunk_radius, theta, y_global, u, drum_radius, R, hs, t1, t2):
    """Frontal and transverse extents of one section of a placed spike (both backends).

    The spike of row angle ``theta`` is cut at its local lateral coordinate
    ``R·sin u`` (global lateral ``y_global``). Its section is the convex polygon
    (local x, z) ``(-s, 0), (-s, hs - t1(R - s)), (0, hs - a_f), (x_b, hs - a_f - t2 x_b),
    (x_b, 0)`` with ``s = R cos u`` and ``x_b = min(s, (hs - a_f)/t2)``. In the roller
    frame a local point has height ``g = -x sin θ + (z + Rr) cos θ`` along the contact
    normal and feed coordinate ``e = x cos θ + (z + Rr) sin θ``; the trunk at that
    lateral position is ``g ≥ g_s`` (the cylinder is straight along the feed). The
    embedded section is the polygon clipped by that half-plane; its extent along ``g``
    is the frontal silhouette's height there, its extent along ``e`` the transverse one.
    """
    s = R * bk.cos(u)
    inside = y_global * y_global < trunk_radius * trunk_radius
    g_s = bk.where(inside, drum_radius + hs - h0 + trunk_radius
                   - bk.safe_sqrt(trunk_radius * trunk_radius - y_global * y_global),
                   drum_radius + 10.0 * hs + 0.0 * y_global)
    sn, cs = bk.sin(theta), bk.cos(theta)
    a_f = R * t1
    x_b = bk.fmin(s, (hs - a_f) / t2)
    zero = 0.0 * s
    xs = [-s, -s, zero, x_b, x_b]
    zs = [zero, hs - t1 * (R - s), hs - a_f + zero, hs - a_f - t2 * x_b, zero]
    g = [-x * sn + (z + drum_radius) * cs for x, z in zip(xs, zs, strict=True)]
    e = [x * cs + (z + drum_radius) * sn for x, z in zip(xs, zs, strict=True)]
    g_max, g_min = g[0], g[0]
    for gk in g[1:]:
        g_max, g_min = bk.fmax(g_max, gk), bk.fmin(g_min, gk)
    frontal = bk.fmax(g_max - bk.fmax(g_s, g_min), 0.0)
    e_max = zero - _BIG
    e_min = zero + _BIG
    for k in range(5):
        a, b = k, (k + 1) % 5
        ok = g[a] >= g_s
        e_max = bk.where(ok, bk.fmax(e_max, e[a]), e_max)
        e_min = bk.where(ok, bk.fmin(e_min, e[a]), e_min)
        da, db = g[a] - g_s, g[b] - g_s
        cross = da * db < 0
        den = bk.where(cross, g[b] - g[a], 1.0 + zero)
        lam = bk.clip(-da / den, 0.0, 1.0)
        ec = e[a] + lam * (e[b] - e[a])
        e_max = bk.where(cross, bk.fmax(e_max, ec), e_max)
        e_min = bk.where(cross, bk.fmin(e_min, ec), e_min)
    transverse = bk.fmax(e_max - e_min, 0.0)
    return frontal, transverse


def _nodes():
    u, w = np.polynomial.legendre.leggauss(SECTION_NODES)
    return 0.5 * np.pi * u, 0.5 * np.pi * w


def _section_sum_np(h0, trunk_radius, theta, y, drum_radius, R, hs, t1, t2):
    u, w = _nodes()
    TH, U = _outer(theta, u)
    Y, W = _outer(y, w)
    fr, tr = _section_core(h0, trunk_radius, TH, Y + R * np.sin(U), U, drum_radius, R, hs,
                           t1, t2)
    weight = W * R * np.cos(U)  # dy = R cos u du
    return float(np.sum(tr * weight)), float(np.sum(fr * weight))


_SECTION_FUNCTIONS: dict[int, Any] = {}


def _section_function():
    """CasADi Function of one placed spike (both areas), built once per node count."""
    key = SECTION_NODES
    if key not in _SECTION_FUNCTIONS:
        names = ("h0", "rt", "th", "y", "Rr", "R", "hs", "t1", "t2")
        x = [ca.SX.sym(n) for n in names]
        u, w = _nodes()
        U = ca.DM(u.reshape(1, -1))
        W = ca.DM(w.reshape(1, -1))
        h0, rt, th, y, Rr, R, hs, t1, t2 = x
        one = ca.DM.ones(1, SECTION_NODES)
        fr, tr = _section_core(h0 * one, rt * one, th * one, y * one + R * ca.sin(U), U,
                               Rr * one, R * one, hs * one, t1 * one, t2 * one)
        weight = W * R * ca.cos(U)
        _SECTION_FUNCTIONS[key] = ca.Function(
            "spike_section_areas", x, [ca.sum2(tr * weight), ca.sum2(fr * weight)], names,
            ["transverse", "frontal"])
    return _SECTION_FUNCTIONS[key]


def spike_section_areas(reference_depth, trunk_diameter, drum_diameter, row_angle,
                        lateral_offset, spike_diameter, spike_height, front_cut_angle,
                        back_cut_angle):
    """Exact areas of one spike placed on a roller against a cylindrical trunk.

    The spike of row angle θ and lateral offset y is tilted with its row and the trunk
    is a cylinder along the feed direction: no plane or small-tilt approximation. The
    areas are integrals over the spike's width of the extents of its exact sections
    (convex polygons clipped by the trunk surface at that lateral position), by
    Gauss-Legendre quadrature in ``u`` with ``y = R sin u`` (:data:`SECTION_NODES`
    nodes). ``A_t`` is projected on the plane normal to the contact normal (clamp
    direction), ``A_f`` on the plane normal to the feed. Numpy or CasADi.

    Parameters
    ----------
    reference_depth : float or casadi.SX
        h0: depth of a tip at ``y = 0`` on the contact normal [m].
    trunk_diameter : float or casadi.SX
        Trunk diameter [m].
    drum_diameter : float or casadi.SX
        Roller drum diameter at the spike base [m].
    row_angle : float or casadi.SX
        Row angle θ from the contact normal [rad]; positive turns the spike's tip edge
        (its front side, local ``x = -R``) toward the trunk.
    lateral_offset : float or casadi.SX
        Lateral position of the spike axis [m].
    spike_diameter : float or casadi.SX
        Φs [m].
    spike_height : float or casadi.SX
        hs [m].
    front_cut_angle : float or casadi.SX
        φ1 [rad].
    back_cut_angle : float or casadi.SX
        φ2 [rad].

    Returns
    -------
    transverse : float or casadi.SX
        A_t [m²].
    frontal : float or casadi.SX
        A_f [m²].
    """
    _check_spike(spike_diameter, spike_height, front_cut_angle, back_cut_angle)
    bk.require_positive("trunk_diameter", trunk_diameter)
    bk.require_positive("drum_diameter", drum_diameter)
    args = (reference_depth, 0.5 * trunk_diameter, row_angle, lateral_offset,
            0.5 * drum_diameter, 0.5 * spike_diameter, spike_height,
            bk.tan(front_cut_angle), bk.tan(back_cut_angle))
    if bk.is_symbolic(*args):
        out = _section_function()(*args)
        return out[0], out[1]
    h0, rt, th, y, Rr, R, hs, t1, t2 = (float(a) for a in args)
    return _section_sum_np(h0, rt, np.array([th]), np.array([y]), Rr, R, hs, t1, t2)


def _roller_sections(reference_depth, trunk_diameter, roller: RollerGeometry):
    theta, y = roller_layout(roller)
    R = 0.5 * roller.spike_diameter
    Rr = 0.5 * roller.diameter
    hs = roller.spike_height
    t1 = bk.tan(roller.front_cut_angle)
    t2 = bk.tan(roller.back_cut_angle)
    rt = 0.5 * trunk_diameter
    args = (reference_depth, rt, Rr, R, hs, t1, t2)
    if bk.is_symbolic(*args, theta, y):
        # rows facing away (nominal |θ| > 90° + two row pitches) can never touch
        idx = _near_rows(roller)

        def row(v):
            if isinstance(v, (ca.SX, ca.MX, ca.DM)):
                return ca.vertcat(*[v[i] for i in idx]).T
            return ca.DM(np.asarray(v, dtype=float)[idx].reshape(1, -1))

        fun = _section_function().map(len(idx))
        out = fun(reference_depth, rt, row(theta), row(y), Rr, R, hs, t1, t2)
        return ca.sum2(out[0]), ca.sum2(out[1])
    # numeric: keep only the spikes that can reach the trunk (conservative bound: every
    # point of a spike is within |x| <= R, z <= hs; the trunk is at least as far as at
    # the spike's nearest lateral position)
    theta = np.asarray(theta, dtype=float)
    y = np.asarray(y, dtype=float)
    ymin = np.maximum(np.abs(y) - R, 0.0)
    lateral = np.where(ymin < rt, rt - np.sqrt(np.maximum(rt * rt - ymin * ymin, 0.0)), np.inf)
    reach = R * np.abs(np.sin(theta)) + (hs + Rr) * np.cos(theta)
    keep = reach >= Rr + hs - float(reference_depth) + lateral
    if not np.any(keep):
        return 0.0, 0.0
    return _section_sum_np(float(reference_depth), float(rt), theta[keep], y[keep], float(Rr),
                           float(R), float(hs), float(t1), float(t2))


_MODELS = ("paper", "sections")


def row_reach_angle(drum_radius, spike_height, spike_radius) -> float:
    """Largest row angle |θ| [rad] at which a spike tip can still reach a trunk.

    A tip at row angle θ stands ``(Rr + hs)(1 − cos θ) − R·|sin θ|`` back from the
    contact normal's tip height (the rotational clearance), and no spike enters deeper
    than ``h0 <= hs``; it can touch only while ``Rr(1 − cos θ) − hs·cos θ − R·sin θ < 0``.
    That function is convex on [0, π/2], negative at 0 and positive at π/2 (Rr > R), so
    its root is the reach. The root grows as Rr falls and as hs and R grow: pass the
    smallest drum radius and the largest spike height and radius of a design box to get
    an angle valid for every design in it.

    Parameters
    ----------
    drum_radius : float
        Rr, roller radius at the spike base [m] (the smallest of a box).
    spike_height : float
        hs [m] (the largest of a box).
    spike_radius : float
        R = Φs/2 [m] (the largest of a box).

    Returns
    -------
    float
        The reach angle [rad], in (0, π/2).
    """
    Rr, hs, R = float(drum_radius), float(spike_height), float(spike_radius)
    for name, v in (("drum_radius", Rr), ("spike_height", hs), ("spike_radius", R)):
        bk.require_positive(name, v)
    if Rr <= R:
        raise ValueError(f"drum_radius {Rr!r} m must exceed spike_radius {R!r} m")

    def gap(theta):
        return Rr * (1.0 - math.cos(theta)) - hs * math.cos(theta) - R * math.sin(theta)

    # scipy.optimize (~0.4 s to import) serves only the scalar solves; the laws are
    # imported on the command line's start-up path (through the simulator)
    from scipy.optimize import brentq

    return float(brentq(gap, 0.0, 0.5 * math.pi, xtol=1e-12))


def roller_contact_areas(reference_depth, trunk_diameter, roller: RollerGeometry, *,
                         model: str = "paper", max_row_angle: float | None = None):
    """Summed transverse and frontal areas of all spikes in the trunk.

    ``ΣA_t = Σ A_t(h_i)·cos θ_i`` (projected on the clamp direction) and
    ``ΣA_f = Σ A_f(h_i)·cos θ_i`` (Eq. 1, projected on the plane normal to the feed).
    Accepts a CasADi symbolic ``reference_depth`` and symbolic float fields of
    ``roller`` (e.g. for an equality constraint ``F_s = σ⊥·ΣA_t(h0)`` in an optimiser;
    keep ``0 ≤ h0 ≤ hs`` by variable bounds; beyond ``hs`` the areas saturate).

    ``model="paper"`` (default) is the paper's model: each spike's closed-form areas
    (Eq. 1-2) at the depth of its tip, times ``cos θ``; it is exact for an upright spike
    on a plane trunk and approximates the tilt of the rows and the trunk's curvature
    across a spike (several % on ΣA_f, up to ~25 % on ΣA_t against meshes for shallow
    penetration on small drums). ``model="sections"`` integrates the exact sections of
    every tilted spike against the cylindrical trunk (:func:`spike_section_areas`;
    within 0.15 % of the mesh route), ~5× slower (numpy).

    Parameters
    ----------
    reference_depth : float or casadi.SX
        h0 [m], a scalar in ``[0, spike_height]`` (numeric values outside raise); for
        many depths or designs use :func:`adhesion_coefficient_batch`.
    trunk_diameter : float or casadi.SX
        Local trunk diameter [m], a scalar.
    roller : RollerGeometry
        The roller.
    model : {"paper", "sections"}
        Contact model (see above); ``"sections"`` needs elliptical spikes (no ``stud``).
    max_row_angle : float, optional
        Symbolic evaluations only (``model="paper"``): rows whose angle from the contact
        normal exceeds it [rad] are left out of the expression graph. Exact when no spike
        beyond it can touch, e.g. :func:`row_reach_angle` of the worst corner of the
        optimiser's variable bounds; without it only rows at |θ| >= 90° are left out.

    Returns
    -------
    sum_transverse : float or casadi.SX
        ΣA_t [m²].
    sum_frontal : float or casadi.SX
        ΣA_f [m²].

    Raises
    ------
    ValueError
        Naming ``reference_depth`` if negative or beyond the spike height (the drum
        would be in the trunk), or ``trunk_diameter`` if not positive.
    """
    if model not in _MODELS:
        raise ValueError(f"model must be one of {_MODELS}, got {model!r}")
    for name, value in (("reference_depth", reference_depth), ("trunk_diameter", trunk_diameter)):
        if not bk.is_symbolic(value) and np.ndim(value) != 0:
            raise ValueError(f"{name} must be a scalar, got shape {np.shape(value)}; use "
                             "adhesion_coefficient_batch for many values")
    bk.require_nonnegative("reference_depth", reference_depth)
    if not bk.is_symbolic(reference_depth, roller.spike_height):
        if np.any(np.asarray(reference_depth) > roller.spike_height * (1 + 1e-12)):
            raise ValueError(f"reference_depth {reference_depth!r} m is beyond spike_height "
                             f"{roller.spike_height!r} m: the roller body would be in the trunk")
    if model == "sections":
        if roller.stud is not None:
            raise ValueError("model='sections' needs elliptical spikes; this roller has a "
                             f"tabulated stud {roller.stud.name!r} (use model='paper')")
        bk.require_positive("trunk_diameter", trunk_diameter)
        return _roller_sections(reference_depth, trunk_diameter, roller)
    bk.require_positive("trunk_diameter", trunk_diameter)
    theta, y = roller_layout(roller)
    if bk.is_symbolic(reference_depth, trunk_diameter, theta, y):
        # Leave out of the expression graph the rows that can never touch: a tip at
        # |θ| >= 90° is at least Rr + hs - R > hs from the trunk (drum radius Rr > spike
        # radius R), so its depth is negative for any h0 <= hs. With a numeric phase the
        # cut is exact at 90°; with a symbolic phase (kept within one or two row pitches
        # by its bounds) a margin of two row pitches is kept. The sums are unchanged; the
        # graph, and an optimiser's Hessian, is about half as large.
        if isinstance(theta, (ca.SX, ca.MX)):
            idx = _near_rows(roller)
        else:  # numeric angles (a casadi.DM when other roller fields are symbolic)
            angles = np.asarray(ca.DM(theta) if isinstance(theta, ca.DM) else theta,
                                dtype=float).ravel()
            keep = np.cos(angles) > 0.0
            if max_row_angle is not None:
                keep &= np.cos(angles) >= np.cos(min(float(max_row_angle), 0.5 * np.pi))
            idx = [int(i) for i in np.nonzero(keep)[0]]
        theta, y = theta[idx], y[idx]
    h = _depths(reference_depth, 0.5 * trunk_diameter, theta, y, 0.5 * roller.diameter,
                roller.spike_height, 0.5 * roller.spike_diameter)
    c = bk.cos(theta)
    hs = roller.spike_height
    if roller.stud is not None:
        at = roller.stud.transverse_area(bk.fmin(h, hs))
        af = roller.stud.frontal_area(bk.fmin(h, hs))
    else:
        R = 0.5 * roller.spike_diameter
        t1 = bk.tan(roller.front_cut_angle)
        t2 = bk.tan(roller.back_cut_angle)
        at = _transverse_core(h, R, hs, t1, t2)
        af = _frontal_core(h, R, hs, t1)
    return bk.sum_all(at * c), bk.sum_all(af * c)


def spike_clamp_capacity(trunk_diameter, roller: RollerGeometry, stress_perpendicular, *,
                         model: str = "paper"):
    """Largest clamp force the spikes carry before the drum touches the trunk.

    Parameters
    ----------
    trunk_diameter : float
        Local trunk diameter [m].
    roller : RollerGeometry
        The roller.
    stress_perpendicular : float
        Admissible stress σ⊥ across the fibres [Pa].
    model : {"paper", "sections"}
        Contact model of :func:`roller_contact_areas`.

    Returns
    -------
    float
        ``σ⊥·ΣA_t(h0 = hs)`` [N].
    """
    bk.require_positive("stress_perpendicular", stress_perpendicular)
    at, _ = roller_contact_areas(roller.spike_height, trunk_diameter, roller, model=model)
    return stress_perpendicular * at


def _check_overload_mode(on_overload: str) -> None:
    if on_overload not in ("raise", "saturate"):
        raise ValueError(f"on_overload must be 'raise' or 'saturate', got {on_overload!r}")


def reference_depth_for_clamp(clamp_force, trunk_diameter, roller: RollerGeometry,
                              stress_perpendicular, *, on_overload: str = "raise",
                              model: str = "paper") -> float:
    """Solve the clamp equilibrium ``F_s = σ⊥·ΣA_t(h0)`` for h0 (numeric, brentq).

    ΣA_t is continuous and non-decreasing in h0 on ``[0, hs]``, zero at 0, so a root is
    bracketed whenever ``0 < F_s ≤`` :func:`spike_clamp_capacity`. Where ΣA_t is flat
    (every touching spike's disc fully embedded) any h0 of the flat part solves it; the
    one returned still satisfies the equilibrium to round-off.

    Parameters
    ----------
    clamp_force : float
        Clamp force F_s pressing the roller on the trunk [N], > 0.
    trunk_diameter : float
        Local trunk diameter [m].
    roller : RollerGeometry
        The roller.
    stress_perpendicular : float
        σ⊥ [Pa].
    on_overload : {"raise", "saturate"}
        What to do when F_s exceeds the spikes' capacity: raise
        :class:`SpikeOverloadError`, or return ``hs`` (drum in contact carries the rest).
    model : {"paper", "sections"}
        Contact model of :func:`roller_contact_areas`.

    Returns
    -------
    float
        h0 [m].

    Raises
    ------
    ValueError
        Naming the argument for bad input; :class:`SpikeOverloadError` (a ValueError)
        naming ``clamp_force`` when overloaded and ``on_overload="raise"``.
    """
    _check_overload_mode(on_overload)
    bk.require_positive("clamp_force", clamp_force)
    bk.require_positive("stress_perpendicular", stress_perpendicular)
    bk.require_positive("trunk_diameter", trunk_diameter)
    fs = float(clamp_force)
    hs = float(roller.spike_height)
    cap = float(spike_clamp_capacity(trunk_diameter, roller, stress_perpendicular, model=model))
    if fs > cap:
        if on_overload == "raise":
            raise SpikeOverloadError(
                f"clamp_force {fs:.6g} N exceeds the spikes' capacity {cap:.6g} N at this "
                f"trunk diameter ({float(trunk_diameter):.4g} m): the roller body would touch "
                "the trunk; lower the clamp force or use on_overload='saturate'")
        return hs

    def g(h0: float) -> float:
        at, _ = roller_contact_areas(h0, trunk_diameter, roller, model=model)
        return float(stress_perpendicular * at) - fs

    if g(hs) == 0.0:
        return hs
    from scipy.optimize import brentq  # costly import, see row_reach_angle

    return float(brentq(g, 0.0, hs, xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=200))


def max_feed_force(clamp_force, trunk_diameter, roller: RollerGeometry, stress_perpendicular,
                   stress_parallel, *, on_overload: str = "raise",
                   model: str = "paper") -> float:
    """Maximum transmissible feed force ``F_e,max = σ//·ΣA_f(h0)`` at a clamp force.

    Parameters
    ----------
    clamp_force : float
        F_s [N].
    trunk_diameter : float
        Local trunk diameter [m].
    roller : RollerGeometry
        The roller.
    stress_perpendicular : float
        σ⊥ [Pa] (fixes h0 by the clamp equilibrium).
    stress_parallel : float
        σ// along the fibres [Pa].
    on_overload : {"raise", "saturate"}
        See :func:`reference_depth_for_clamp`.
    model : {"paper", "sections"}
        Contact model of :func:`roller_contact_areas`.

    Returns
    -------
    float
        F_e,max [N].
    """
    bk.require_positive("stress_parallel", stress_parallel)
    h0 = reference_depth_for_clamp(clamp_force, trunk_diameter, roller, stress_perpendicular,
                                   on_overload=on_overload, model=model)
    _, af = roller_contact_areas(h0, trunk_diameter, roller, model=model)
    return float(stress_parallel * af)


def adhesion_coefficient(clamp_force, trunk_diameter, roller: RollerGeometry,
                         stress_perpendicular, stress_parallel, *,
                         on_overload: str = "raise", model: str = "paper") -> float:
    """Equivalent adhesion coefficient ``c_adh = F_e,max / F_s`` (paper §2.3, Figs. 10-11).

    Parameters
    ----------
    clamp_force : float
        F_s [N].
    trunk_diameter : float
        Local trunk diameter [m].
    roller : RollerGeometry
        The roller.
    stress_perpendicular : float
        σ⊥ [Pa].
    stress_parallel : float
        σ// [Pa].
    on_overload : {"raise", "saturate"}
        See :func:`reference_depth_for_clamp`.
    model : {"paper", "sections"}
        Contact model of :func:`roller_contact_areas`.

    Returns
    -------
    float
        c_adh [-].
    """
    return max_feed_force(clamp_force, trunk_diameter, roller, stress_perpendicular,
                          stress_parallel, on_overload=on_overload, model=model) / \
        float(clamp_force)


# ---------------------------------------------------------------------------
# batch route: many designs at once (numpy)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class FeedingBatch:
    """Results of :func:`adhesion_coefficient_batch`, one entry per design (SI).

    Attributes
    ----------
    adhesion_coefficient : numpy.ndarray
        c_adh [-].
    reference_depth : numpy.ndarray
        h0 [m].
    max_feed_force : numpy.ndarray
        F_e,max [N].
    sum_transverse_area : numpy.ndarray
        ΣA_t at h0 [m²].
    sum_frontal_area : numpy.ndarray
        ΣA_f at h0 [m²].
    capacity : numpy.ndarray
        Spike clamp capacity σ⊥·ΣA_t(hs) [N].
    body_contact : numpy.ndarray
        True where the clamp force exceeded the capacity (h0 = hs, drum touching).
    spikes_in_contact : numpy.ndarray
        Number of spikes with positive depth.
    """

    adhesion_coefficient: np.ndarray
    reference_depth: np.ndarray
    max_feed_force: np.ndarray
    sum_transverse_area: np.ndarray
    sum_frontal_area: np.ndarray
    capacity: np.ndarray
    body_contact: np.ndarray
    spikes_in_contact: np.ndarray


def _design_arrays(design):
    if isinstance(design, RollerGeometry):
        if design.stud is not None:
            raise ValueError("design: the batch route needs elliptical spikes (stud is set)")
        design = {n: getattr(design, n) for n in _ROLLER_FLOAT_FIELDS + _ROLLER_INT_FIELDS}
    names = _ROLLER_FLOAT_FIELDS + _ROLLER_INT_FIELDS
    missing = [n for n in names if n not in design]
    unknown = [n for n in design if n not in names]
    if missing or unknown:
        raise ValueError(f"design: missing field(s) {missing}, unknown field(s) {unknown}; "
                         f"expected {list(names)}")
    arrs = {n: np.asarray(design[n], dtype=float) for n in names}
    return arrs


def _batch_layout(D, W, rows, n_odd, n_even, phase, phi_s, hs, trunk_r, exact=False):
    """Flat arrays of the spikes that can touch (clearance < hs) over all designs.

    With ``exact`` the test is the conservative one of the section route (any point of
    the tilted spike, the trunk at the spike's nearest lateral edge).
    """
    n = D.shape[0]
    Rr = 0.5 * D
    # rows that may touch: (Rr + hs)(1 - cos θ) < hs
    rho = np.hypot(Rr + hs, 0.5 * phi_s)
    theta_max = np.arccos(np.clip((Rr + hs) / rho - hs / rho, -1.0, 1.0)) + \
        np.arctan2(0.5 * phi_s, Rr + hs)
    rows_i = rows.astype(np.int64)
    half = np.minimum(np.ceil(theta_max * rows / (2 * np.pi)).astype(np.int64) + 1,
                      (rows_i - 1) // 2)
    J = int(half.max())
    j = np.arange(-J, J + 1)[None, :]
    k0 = np.rint(-phase * rows / (2 * np.pi)).astype(np.int64)
    k = np.mod(k0[:, None] + j, rows_i[:, None])
    row_ok = np.abs(j) <= half[:, None]
    # half <= (rows - 1) // 2, so the 2*half + 1 rows kept per design are distinct
    theta = phase[:, None] + 2 * np.pi * k / rows[:, None]
    theta = theta - 2 * np.pi * np.rint(theta / (2 * np.pi))
    # rows whose tip point is already hs from the trunk line cannot touch (lateral >= 0)
    rot = -_depths(0.0, 1.0, theta, 0.0, Rr[:, None], hs[:, None], 0.5 * phi_s[:, None])
    if exact:  # highest point of the spike along the normal: R|sin θ| + (Rr + hs) cos θ
        rot = (Rr + hs)[:, None] * (1.0 - np.cos(theta)) - 0.5 * phi_s[:, None] * \
            np.abs(np.sin(theta))
    d_r, k_r = np.nonzero(row_ok & (rot < hs[:, None]))
    th_r = theta[d_r, k_r]
    nk = np.where(k[d_r, k_r] % 2 == 0, n_odd[d_r], n_even[d_r]).astype(np.int64)
    S = int(max(n_odd.max(), n_even.max()))
    i = np.arange(S)[None, :]
    spike_ok = i < nk[:, None]
    n_max = np.maximum(n_odd, n_even)
    pitch = ((W - phi_s) / np.maximum(n_max - 1, 1))[d_r]
    y = (i - 0.5 * (nk[:, None] - 1)) * pitch[:, None]
    clearance = -_depths(0.0, trunk_r[d_r][:, None], th_r[:, None], y, Rr[d_r][:, None],
                         hs[d_r][:, None], 0.5 * phi_s[d_r][:, None])
    if exact:
        y_in = np.maximum(np.abs(y) - 0.5 * phi_s[d_r][:, None], 0.0)
        rt = trunk_r[d_r][:, None]
        lateral = np.where(y_in < rt, rt - np.sqrt(np.maximum(rt * rt - y_in * y_in, 0.0)),
                           np.inf)
        keep = spike_ok & (rot[d_r, k_r][:, None] + lateral < hs[d_r][:, None])
    else:
        keep = spike_ok & (clearance < hs[d_r][:, None])
    r_idx, s_idx = np.nonzero(keep)
    return (d_r[r_idx], clearance[r_idx, s_idx], np.cos(th_r)[r_idx], n, th_r[r_idx],
            y[r_idx, s_idx])


def _increasing_roots(residual, lo, hi, g_lo, g_hi, first, active, residual_scale,
                      width_scale, tolerance, max_iterations):
    """Roots of many increasing residuals at once, each in its bracket ``[lo, hi]``.

    ``residual(x, active) -> (g, slope)`` gives ``g_i(x_i)`` for the indices ``active``
    and either its derivative or ``None``. With a derivative each step is Newton's from
    the last point; without, it is the Illinois regula falsi step from the bracket ends
    (the end whose sign was kept twice in a row has its residual halved). A step outside
    the open bracket, or a Newton step on a slope that is not positive, is replaced by
    bisection. Newton steps can still cycle inside the bracket (two points on either
    side of the root, each step landing on the other, found on a real design): a Newton
    step is therefore also replaced by bisection whenever the last evaluation neither
    halved ``|g|`` nor halved the bracket width against the evaluation before it, so
    the bracket keeps shrinking and every design converges. Design ``i`` stops once
    ``|g_i| <= tolerance·residual_scale_i`` or its bracket is narrower than
    ``4·eps·width_scale_i``. A design still iterating after ``max_iterations``
    evaluations is returned at its next (not evaluated) point.

    Parameters
    ----------
    residual : callable
        As above; numpy arrays of the shape of ``active``.
    lo, hi : numpy.ndarray
        Bracket ends of every design (``g(lo) < 0 < g(hi)`` where active).
    g_lo, g_hi : numpy.ndarray
        Residuals at the bracket ends (read by the regula falsi steps only).
    first : numpy.ndarray
        First point of each active design; returned as is for the others.
    active : numpy.ndarray
        Indices of the designs to solve.
    residual_scale, width_scale : numpy.ndarray
        Per-design scales of the residual and of the bracket width.
    tolerance : float
        Relative tolerance on the residual [-].
    max_iterations : int
        Cap on the residual evaluations per design.

    Returns
    -------
    numpy.ndarray
        ``first`` with the roots of the active designs.
    """
    x = np.array(first, dtype=float)
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    g_lo, g_hi = np.array(g_lo, dtype=float), np.array(g_hi, dtype=float)
    side = np.zeros(x.shape)  # +1 when hi moved last, -1 when lo moved last
    last_g = np.full(x.shape, np.inf)  # |g| and bracket width at the previous evaluation
    last_width = np.full(x.shape, np.inf)
    for _ in range(max_iterations):
        if active.size == 0:
            break
        a = active
        g, slope = residual(x, a)
        pos = g > 0
        # the end of g's sign moves to x; the other end's g is halved if it stayed twice
        g_hi[a], g_lo[a] = (np.where(pos, g, np.where(side[a] == -1, 0.5 * g_hi[a], g_hi[a])),
                            np.where(pos, np.where(side[a] == 1, 0.5 * g_lo[a], g_lo[a]), g))
        hi[a] = np.where(pos, x[a], hi[a])
        lo[a] = np.where(pos, lo[a], x[a])
        side[a] = np.where(pos, 1.0, -1.0)
        stop = (np.abs(g) <= tolerance * residual_scale[a]) | \
            ((hi[a] - lo[a]) <= 4 * np.finfo(float).eps * width_scale[a])
        lo_a, hi_a = lo[a], hi[a]
        if slope is None:
            step = _falsi_point(lo_a, hi_a, g_lo[a], g_hi[a])
            usable = True
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                step = x[a] - g / slope
            width = hi_a - lo_a
            progress = (np.abs(g) <= 0.5 * last_g[a]) | (width <= 0.5 * last_width[a])
            last_g[a], last_width[a] = np.abs(g), width
            usable = (slope > 0) & progress
        x[a] = np.where(stop, x[a], _inside_or_bisect(step, usable, lo_a, hi_a))
        active = a[~stop]
    return x


def _inside_or_bisect(step, usable, lo, hi):
    """``step`` where usable and strictly inside ``(lo, hi)``, else the bracket's midpoint."""
    return np.where(usable & (step > lo) & (step < hi), step, 0.5 * (lo + hi))


def _falsi_point(lo, hi, g_lo, g_hi):
    """The regula falsi point of brackets ``[lo, hi]`` with end residuals ``g_lo, g_hi``."""
    return hi - g_hi * (hi - lo) / (g_hi - g_lo)


def _entries(owner, designs, n):
    """Indices of the spikes (rows of ``owner``) that belong to ``designs``, in order."""
    member = np.zeros(n, dtype=bool)
    member[designs] = True
    return np.nonzero(member[owner])[0]


def adhesion_coefficient_batch(clamp_force, trunk_diameter, design, stress_perpendicular,
                               stress_parallel, *, on_overload: str = "saturate",
                               model: str = "paper", tolerance: float = 1e-12,
                               max_iterations: int = 100) -> FeedingBatch:
    """c_adh of many designs at once (vectorised numpy; all inputs broadcast together).

    Only spikes whose clearance is below the spike height (the ones that can touch for
    ``h0 ≤ hs``) are kept, flattened over all designs; the clamp equilibrium is solved
    for every design together by safeguarded Newton steps (bisection whenever a Newton
    step leaves the bracket) on ``g(h0) = σ⊥·ΣA_t(h0) − F_s`` over ``[0, hs]``.
    ``model="sections"`` uses the exact section route instead (Illinois regula falsi;
    every kept spike is integrated over :data:`SECTION_NODES` nodes: ~200× the cost).

    Parameters
    ----------
    clamp_force : array_like
        F_s [N], > 0.
    trunk_diameter : array_like
        Local trunk diameter [m].
    design : RollerGeometry or Mapping[str, array_like]
        Roller fields as arrays (names of :class:`RollerGeometry`: ``diameter`` [m],
        ``width`` [m], ``rows`` [-], ``spikes_per_row_odd`` [-], ``spikes_per_row_even``
        [-], ``phase`` [rad], ``spike_diameter`` [m], ``spike_height`` [m],
        ``front_cut_angle`` [rad], ``back_cut_angle`` [rad]); integer counts as whole
        numbers.
    stress_perpendicular : array_like
        σ⊥ [Pa].
    stress_parallel : array_like
        σ// [Pa].
    on_overload : {"saturate", "raise"}
        Overloaded designs get ``h0 = hs`` and ``body_contact = True`` (default), or
        raise :class:`SpikeOverloadError` listing how many and the first index.
    model : {"paper", "sections"}
        Contact model of :func:`roller_contact_areas`.
    tolerance : float
        Relative tolerance on the clamp equilibrium [-].
    max_iterations : int
        Iteration cap of the solver.

    Returns
    -------
    FeedingBatch
        Arrays of shape ``(n,)``.
    """
    _check_overload_mode(on_overload)
    if model not in _MODELS:
        raise ValueError(f"model must be one of {_MODELS}, got {model!r}")
    d = _design_arrays(design)
    bk.require_positive("clamp_force", clamp_force)
    bk.require_positive("trunk_diameter", trunk_diameter)
    bk.require_positive("stress_perpendicular", stress_perpendicular)
    bk.require_positive("stress_parallel", stress_parallel)
    arrays = np.broadcast_arrays(np.asarray(clamp_force, dtype=float),
                                 np.asarray(trunk_diameter, dtype=float),
                                 np.asarray(stress_perpendicular, dtype=float),
                                 np.asarray(stress_parallel, dtype=float),
                                 *d.values())
    arrays = [np.ravel(a).astype(float) for a in arrays]
    fs, trunk_diameters, s_perp, s_par = arrays[:4]
    dd = dict(zip(d.keys(), arrays[4:], strict=True))
    # validate every design at once (the checks name the field)
    for name in _ROLLER_INT_FIELDS:
        v = dd[name]
        if np.any(v < 1) or np.any(v != np.round(v)):
            raise ValueError(f"design field {name} must hold whole numbers >= 1")
    for name in ("diameter", "width"):
        bk.require_positive(f"design field {name}", dd[name])
    _check_spike(dd["spike_diameter"], dd["spike_height"], dd["front_cut_angle"],
                 dd["back_cut_angle"])
    if np.any(dd["spike_diameter"] > dd["width"]):
        raise ValueError("design field spike_diameter exceeds width for some designs")

    R = 0.5 * dd["spike_diameter"]
    hs = dd["spike_height"]
    t1 = np.tan(dd["front_cut_angle"])
    t2 = np.tan(dd["back_cut_angle"])
    if model == "sections":
        return _batch_sections(fs, trunk_diameters, s_perp, s_par, dd, on_overload, tolerance,
                               max_iterations)
    owner, clearance, cos_t, n, _, _ = _batch_layout(
        dd["diameter"], dd["width"], dd["rows"], dd["spikes_per_row_odd"],
        dd["spikes_per_row_even"], dd["phase"], dd["spike_diameter"], hs, 0.5 * trunk_diameters)
    Ro, hso, t1o, t2o = R[owner], hs[owner], t1[owner], t2[owner]
    w_t = s_perp[owner] * cos_t

    def g_and_slope(h0):
        h = h0[owner] - clearance
        w = _chord_depth(h, Ro, hso, t1o, t2o)
        at = _transverse_from_w(h, w, Ro)
        sl = _transverse_slope_np(h, Ro, hso, t1o, t2o, w)
        return (np.bincount(owner, weights=w_t * at, minlength=n) - fs,
                np.bincount(owner, weights=w_t * sl, minlength=n))

    g_hi, _ = g_and_slope(hs)
    capacity = g_hi + fs
    over = g_hi < 0
    _raise_on_overload(over, fs, capacity, on_overload)

    def residual_and_slope(h0, active):
        ent = _entries(owner, active, n)  # the spikes of the designs still iterating
        o = owner[ent]
        h = h0[o] - clearance[ent]
        w = _chord_depth(h, Ro[ent], hso[ent], t1o[ent], t2o[ent])
        at = _transverse_from_w(h, w, Ro[ent])
        sl = _transverse_slope_np(h, Ro[ent], hso[ent], t1o[ent], t2o[ent], w)
        return (np.bincount(o, weights=w_t[ent] * at, minlength=n)[active] - fs[active],
                np.bincount(o, weights=w_t[ent] * sl, minlength=n)[active])

    h0 = _increasing_roots(residual_and_slope, np.zeros(n), hs, -fs, g_hi,
                           np.where(over, hs, 0.5 * hs), np.nonzero(~over)[0], fs, hs,
                           tolerance, max_iterations)
    h = h0[owner] - clearance
    sum_at = np.bincount(owner, weights=cos_t * _transverse_core(h, Ro, hso, t1o, t2o),
                         minlength=n)
    sum_af = np.bincount(owner, weights=cos_t * _frontal_core(h, Ro, hso, t1o),
                         minlength=n)
    fe = s_par * sum_af
    touching = np.bincount(owner, weights=(h > 0).astype(float), minlength=n)
    return FeedingBatch(
        adhesion_coefficient=fe / fs,
        reference_depth=h0,
        max_feed_force=fe,
        sum_transverse_area=sum_at,
        sum_frontal_area=sum_af,
        capacity=capacity,
        body_contact=over,
        spikes_in_contact=touching.astype(np.int64),
    )


def _batch_sections(fs, trunk_diameters, s_perp, s_par, dd, on_overload, tolerance,
                    max_iterations):
    """The batch route with the exact section model (see adhesion_coefficient_batch)."""
    R = 0.5 * dd["spike_diameter"]
    hs = dd["spike_height"]
    t1 = np.tan(dd["front_cut_angle"])
    t2 = np.tan(dd["back_cut_angle"])
    Rr = 0.5 * dd["diameter"]
    trunk_radii = 0.5 * trunk_diameters
    owner, _, _, n, theta, y = _batch_layout(
        dd["diameter"], dd["width"], dd["rows"], dd["spikes_per_row_odd"],
        dd["spikes_per_row_even"], dd["phase"], dd["spike_diameter"], hs, trunk_radii,
        exact=True)
    u, w = _nodes()
    U = u[None, :]
    weight = w[None, :] * R[owner][:, None] * np.cos(U)
    y_nodes = y[:, None] + R[owner][:, None] * np.sin(U)

    def per_spike(h0, ent):
        o = owner[ent]

        def col(a):
            return a[o][:, None]

        fr, tr = _section_core(col(h0), col(trunk_radii), theta[ent][:, None], y_nodes[ent],
                               U, col(Rr), col(R), col(hs), col(t1), col(t2))
        wt = weight[ent]
        return np.sum(tr * wt, axis=1), np.sum(fr * wt, axis=1)

    def sum_transverse(h0, ent):
        at, _ = per_spike(h0, ent)
        return np.bincount(owner[ent], weights=at, minlength=n)

    every = np.arange(owner.size)
    capacity = s_perp * sum_transverse(hs, every)
    over = capacity < fs
    _raise_on_overload(over, fs, capacity, on_overload)
    # regula falsi (no slope) on g(h0) = σ⊥ΣA_t(h0) - F_s, bracket [0, hs]; overloaded
    # designs, and F_s equal to the capacity, stay at hs
    lo, g_lo, g_hi = np.zeros(n), -fs, capacity - fs
    active = np.nonzero(~over & (g_hi > 0))[0]
    first = hs.copy()
    lo_a, hi_a = lo[active], hs[active]
    first[active] = _inside_or_bisect(_falsi_point(lo_a, hi_a, g_lo[active], g_hi[active]),
                                      True, lo_a, hi_a)

    def residual(h0, active):
        ent = _entries(owner, active, n)
        return s_perp[active] * sum_transverse(h0, ent)[active] - fs[active], None

    h0 = _increasing_roots(residual, lo, hs, g_lo, g_hi, first, active, fs, hs, tolerance,
                           max_iterations)
    at, af = per_spike(h0, every)
    sum_at = np.bincount(owner, weights=at, minlength=n)
    sum_af = np.bincount(owner, weights=af, minlength=n)
    fe = s_par * sum_af
    return FeedingBatch(
        adhesion_coefficient=fe / fs,
        reference_depth=h0,
        max_feed_force=fe,
        sum_transverse_area=sum_at,
        sum_frontal_area=sum_af,
        capacity=capacity,
        body_contact=over,
        spikes_in_contact=np.bincount(owner, weights=(at > 0).astype(float),
                                      minlength=n).astype(np.int64),
    )
