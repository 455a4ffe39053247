"""One spike against the trunk: the exact areas A_f and A_t (paper §2.1, Eq. 1-2).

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

Shapes without a closed form (cones, pyramids, measured studs) are tabulated
(:class:`StudAreaTable`) from the mesh route of :mod:`headopt.geometry`.

References
----------
.. [1] Modelling and simulation of an harvester head mechanism (ECOMEF project), §2.1,
   Eq. 1-2, Figs. 3, 5, 6, 10, 11.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from headopt.laws import backend as bk

__all__ = ["SpikeOverloadError", "StudAreaTable", "spike_frontal_area", "spike_transverse_area",
           "spike_transverse_area_slope"]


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
