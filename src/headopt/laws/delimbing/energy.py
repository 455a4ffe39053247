"""The work of one cut, the integral of F(p) over the penetration (closed forms).

:func:`cut_energy` integrates each term of the law over the whole cut exactly (chord-weighted
polynomial integrals of the section), with the same knife, coefficients and smoothing as
:func:`headopt.laws.delimbing.cutting_force`.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from headopt.laws import backend as bk
from headopt.laws.delimbing.knife import CuttingCoefficients, KnifeGeometry, _rib_fraction
from headopt.laws.delimbing.section import _area_x, _area_z, _check_axes, _check_smoothing

__all__ = ["cut_energy"]


# ---------------------------------------------------------------------------
# cut energy
# ---------------------------------------------------------------------------


def _chord_weighted_integral(lo, hi, a_par, a_perp, c0, c1, c2):
    """∫_lo^hi L_eq(p) (c0 + c1 p + c2 p²) dp, exactly (0 <= lo <= hi <= Φ//).

    With x = p - a, a = Φ//2, the primitives from -a of sqrt(a²-x²)·x^n are written
    through the segment area A_xeq (n = 0) and R = (a²-x²)^(3/2) (n = 1, 2:
    S1 = -R/3, S2 = (a²/4)·S0 - x·R/4), so that their CasADi gradients stay finite at
    the ends of the ellipse (no sqrt or arcsin of 0 or ±1 is differentiated).
    """
    a = 0.5 * a_par
    d0 = c0 + c1 * a + c2 * a * a
    d1 = c1 + 2.0 * c2 * a
    d2 = c2
    ratio = a_perp / a  # 2b/a

    def primitives(p):
        area = _area_x(p, a_par, a_perp)  # = (2b/a) S0
        u = bk.fmax(p * (a_par - p), 0.0)
        # u**1.5 with second derivatives that stay finite where u = 0 (an end of the
        # ellipse): there the value and slope are 0, and the branch selected is 0
        tiny = 1e-30 * a_par * a_par
        r3 = bk.where(u > tiny, u * bk.sqrt(bk.fmax(u, tiny)), 0.0)
        return area, -ratio * r3 / 3.0, 0.25 * a * a * area - 0.25 * ratio * (p - a) * r3

    h0, h1, h2 = primitives(hi)
    l0, l1, l2 = primitives(lo)
    return d0 * (h0 - l0) + d1 * (h1 - l1) + d2 * (h2 - l2)


def _wedge_energy(a_par, a_perp, slope, cap, smoothing: float):
    """∫_0^Φ// L_eq(p) · capped_wedge(p) dp in closed form."""
    if smoothing == 0:
        pc = bk.clip(cap / slope, 0.0, a_par)
        return (_chord_weighted_integral(0.0, pc, a_par, a_perp, 0.0, slope, 0.0)
                + _chord_weighted_integral(pc, a_par, a_par, a_perp, cap, 0.0, 0.0))
    w = smoothing
    pa = bk.clip((cap - w) / slope, 0.0, a_par)
    pb = bk.clip((cap + w) / slope, 0.0, a_par)
    g = w - cap
    c0 = -(g * g) / (4.0 * w)
    c1 = slope - slope * g / (2.0 * w)
    c2 = -(slope * slope) / (4.0 * w)
    return (_chord_weighted_integral(0.0, pa, a_par, a_perp, 0.0, slope, 0.0)
            + _chord_weighted_integral(pa, pb, a_par, a_perp, c0, c1, c2)
            + _chord_weighted_integral(pb, a_par, a_par, a_perp, cap, 0.0, 0.0))


_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(12)


def _offset_energy_z(a_par, a_perp, knife, rib_offset, smoothing):
    """∫ A_zeq dp for one branch at a given rib offset (numpy, exact piecewise GL).

    Substituting p = (Φ//)/2 (1 - cos θ) makes L_eq dp smooth in θ; the integrand is
    split at the thickness cap(s) and wherever a chord end crosses a rib edge.
    """
    a_par = float(a_par)
    a_perp = float(a_perp)
    half = 0.5 * a_par
    slope = float(np.tan(knife.sharpness_angle))
    caps = [float(knife.thickness), float(max(knife.rib_thickness, knife.thickness))]
    p_breaks = []
    for cap in caps:
        for c in (cap - smoothing, cap, cap + smoothing):
            p_breaks.append(c / slope)
    theta_breaks = [0.0, bk.PI]
    for pb in p_breaks:
        if 0.0 < pb < a_par:
            theta_breaks.append(float(np.arccos(1.0 - pb / half)))
    pitch = float(knife.rib_pitch)
    if pitch > 0:
        o = float(rib_offset)
        w = float(knife.rib_width)
        reach = 0.5 * a_perp
        k_lo = int(np.floor((o - reach - w) / pitch)) - 1
        k_hi = int(np.ceil((o + reach + w) / pitch)) + 1
        for k in range(k_lo, k_hi + 1):
            for edge in (k * pitch - 0.5 * w, k * pitch + 0.5 * w):
                ell = abs(edge - o)
                if 0.0 < ell < reach:
                    t = float(np.arcsin(ell / reach))
                    theta_breaks.extend([t, bk.PI - t])
    tb = np.unique(np.asarray(theta_breaks))
    lo, hi = tb[:-1], tb[1:]
    mid, rad = 0.5 * (hi + lo), 0.5 * (hi - lo)
    theta = (mid[:, None] + rad[:, None] * _GL_NODES[None, :]).ravel()
    weights = (rad[:, None] * _GL_WEIGHTS[None, :]).ravel()
    p = half * (1.0 - np.cos(theta))
    integrand = _area_z(p, a_par, a_perp, knife, rib_offset, smoothing) * half * np.sin(theta)
    return float(np.sum(weights * integrand))


def cut_energy(axis_parallel, axis_perpendicular, knife: KnifeGeometry,
               coefficients: CuttingCoefficients, *, rib_offset=None,
               cap_smoothing: float = 0.0):
    """Energy to sever the branch, ∫_0^Φ// F(p) dp.

    Closed form for a plain knife and for the offset-mean rib model (both backends,
    vectorised over branch sizes); for a given ``rib_offset`` exact piecewise
    Gauss-Legendre quadrature (numpy only, one branch at a time internally).

    Parameters
    ----------
    axis_parallel : array_like or casadi.SX
        Φ// [m].
    axis_perpendicular : array_like or casadi.SX
        Φ⊥ [m].
    knife : KnifeGeometry
        The knife.
    coefficients : CuttingCoefficients
        k_Sx [Pa], k_Sz [Pa], k_L [N/m].
    rib_offset : array_like, optional
        Branch centre along the edge relative to a rib centre [m]; None for the mean.
    cap_smoothing : float
        See :func:`cut_area_z` [m].

    Returns
    -------
    array_like or casadi.SX
        Energy [J].
    """
    _check_axes(axis_parallel, axis_perpendicular)
    _check_smoothing(cap_smoothing, knife)
    a_par, a_perp = axis_parallel, axis_perpendicular
    e_x = bk.PI * a_par * a_par * a_perp / 8.0
    e_edge = bk.PI * a_par * a_perp / 4.0
    if rib_offset is None:
        slope = bk.tan(knife.sharpness_angle)
        phi = _rib_fraction(knife)
        e_web = _wedge_energy(a_par, a_perp, slope, knife.thickness, cap_smoothing)
        e_rib = _wedge_energy(a_par, a_perp, slope,
                              bk.fmax(knife.rib_thickness, knife.thickness), cap_smoothing)
        e_z = (1.0 - phi) * e_web + phi * e_rib
    else:
        knife_values = [getattr(knife, f.name) for f in fields(knife)]
        if bk.is_symbolic(a_par, a_perp, rib_offset, *knife_values):
            raise ValueError("cut_energy with a given rib_offset is numpy-only; use "
                             "rib_offset=None (closed form) with CasADi symbols")
        if any(np.ndim(v) for v in knife_values):
            raise ValueError("cut_energy with a given rib_offset takes a knife with scalar "
                             "fields; loop over knife designs or use rib_offset=None")
        shape = np.broadcast_shapes(np.shape(a_par), np.shape(a_perp), np.shape(rib_offset))
        ap = np.broadcast_to(a_par, shape).ravel()
        aq = np.broadcast_to(a_perp, shape).ravel()
        oo = np.broadcast_to(rib_offset, shape).ravel()
        e_z = np.array([_offset_energy_z(x, y, knife, o, cap_smoothing)
                        for x, y, o in zip(ap, aq, oo, strict=True)]).reshape(shape)
    return coefficients.k_x * e_x + coefficients.k_z * e_z + coefficients.k_edge * e_edge
