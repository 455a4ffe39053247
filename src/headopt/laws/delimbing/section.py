"""The cut section of a branch and the cutting force F(p) (paper §3, Eq. 3-4).

The branch's elliptical section (:func:`branch_section_axes`), the equivalent edge length
and the cut areas A_xeq, A_zeq at a penetration, the blade thickness and rib cover, and
:func:`cutting_force` F(p) = k_Sx·A_xeq + k_Sz·A_zeq + k_L·L_eq. One source for numpy and
CasADi (the kernels take no validation); see :mod:`headopt.laws.delimbing` for the
derivation.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from headopt.laws import backend as bk
from headopt.laws.delimbing.knife import CuttingCoefficients, KnifeGeometry, _rib_fraction

__all__ = ["branch_section_axes", "equivalent_edge_length", "cut_area_x",
           "cut_area_z", "blade_thickness", "rib_cover_length", "cutting_force"]



#: Relative tolerance on ``penetration <= axis_parallel`` (round-off only) [-].
_PENETRATION_RTOL = 1e-12

#: Switch between the series and the closed form of the ellipse segment, in x = q/Φ// [-].
#: Above it the closed form loses at most ~1.5·ε/t² ≈ 4e-14 relative to cancellation
#: (t = 2·asin(sqrt(x)) >= 0.063); below it 7 terms of the series leave < 1e-20.
_SERIES_SWITCH = 1e-3
_SQRT_SWITCH = float(np.sqrt(_SERIES_SWITCH))
#: Floor under the sqrt of the segment (keeps its CasADi derivative finite at 0) [-].
_TINY = 1e-300


def _sqrt_one_minus_coefficients(n: int) -> np.ndarray:
    """Taylor coefficients c_k of sqrt(1 - x) = Σ c_k x^k, k = 0..n-1."""
    c = np.empty(n)
    c[0] = 1.0
    for k in range(n - 1):
        c[k + 1] = c[k] * (k - 0.5) / (k + 1)
    return c


# f(s) = t - sin t cos t with s = sin(t/2) equals 16 ∫_0^s σ² sqrt(1-σ²) dσ
#      = s³ · Σ_k 16 c_k x^k / (2k + 3),  x = s².
_SERIES = tuple(16.0 * c / (2 * k + 3) for k, c in enumerate(_sqrt_one_minus_coefficients(7)))


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------


def _is_plain_number(value) -> bool:
    return type(value) is float or type(value) is int


def _positive(name: str, value) -> None:
    """``require_positive`` with a fast path for Python numbers (scalar calls)."""
    if _is_plain_number(value) and 0 < value < np.inf:
        return
    bk.require_positive(name, value)


def _nonnegative(name: str, value) -> None:
    """``require_nonnegative`` with a fast path for Python numbers (scalar calls)."""
    if _is_plain_number(value) and 0 <= value < np.inf:
        return
    bk.require_nonnegative(name, value)


def _check_axes(axis_parallel, axis_perpendicular) -> None:
    _positive("axis_parallel", axis_parallel)
    _positive("axis_perpendicular", axis_perpendicular)


def _check_penetration(penetration, axis_parallel) -> None:
    _nonnegative("penetration", penetration)
    if (_is_plain_number(penetration) and _is_plain_number(axis_parallel)
            and penetration <= axis_parallel * (1.0 + _PENETRATION_RTOL)):
        return
    if bk.is_symbolic(penetration, axis_parallel):
        return
    p = np.asarray(penetration, dtype=float)
    a = np.asarray(axis_parallel, dtype=float)
    if np.any(p > a * (1.0 + _PENETRATION_RTOL)):
        raise ValueError(
            "penetration must lie in [0, axis_parallel] (the branch is severed at "
            f"p = axis_parallel); got max(penetration - axis_parallel) = "
            f"{np.max(p - a):.6g} m")


def _check_smoothing(cap_smoothing, knife: KnifeGeometry) -> None:
    if (_is_plain_number(cap_smoothing) and cap_smoothing == 0):
        return
    if bk.is_symbolic(cap_smoothing):
        raise ValueError("cap_smoothing must be a number (a model option), not a symbol")
    if np.ndim(cap_smoothing) != 0:
        raise ValueError(f"cap_smoothing must be a scalar, got {cap_smoothing!r}")
    bk.require_nonnegative("cap_smoothing", cap_smoothing)
    if not bk.is_symbolic(knife.thickness) and np.any(
            np.asarray(cap_smoothing) > np.asarray(knife.thickness)):
        raise ValueError(f"cap_smoothing must be <= knife.thickness, got {cap_smoothing!r}")


# ---------------------------------------------------------------------------
# kernels (no validation): one source for numpy and CasADi
# ---------------------------------------------------------------------------


def _chord(p, a_par, a_perp):
    return 2.0 * (a_perp / a_par) * bk.safe_sqrt(p * (a_par - p))


def _segment_shape(x):
    """Shape factor t - sin t cos t of the segment with sin²(t/2) = x, x ∈ [0, 1/2]."""
    s = bk.sqrt(bk.fmax(x, _TINY))  # guarded: finite CasADi gradient (0) at x = 0
    x_series = bk.fmin(x, _SERIES_SWITCH)
    poly = _SERIES[-1]
    for c in _SERIES[-2::-1]:
        poly = poly * x_series + c
    series = x_series * bk.fmin(s, _SQRT_SWITCH) * poly
    x_exact = bk.fmax(x, _SERIES_SWITCH)
    s_exact = bk.fmax(s, _SQRT_SWITCH)
    exact = (2.0 * bk.arcsin(s_exact)
             - 2.0 * s_exact * bk.sqrt(1.0 - x_exact) * (1.0 - 2.0 * x_exact))
    return bk.where(x < _SERIES_SWITCH, series, exact)


def _area_x(p, a_par, a_perp):
    ab = 0.25 * a_par * a_perp
    q = bk.fmax(bk.fmin(p, a_par - p), 0.0)
    cap = ab * _segment_shape(q / a_par)
    return bk.where(p <= 0.5 * a_par, cap, bk.PI * ab - cap)


def _capped_wedge(depth, slope, cap, smoothing: float):
    u = depth * slope
    if smoothing == 0:
        return bk.fmin(u, cap)
    w = smoothing
    blend = u - (u - cap + w) ** 2 / (4.0 * w)
    return bk.where(u <= cap - w, u, bk.where(u >= cap + w, cap, blend))


def _cumulative_rib_length(x, pitch, width):
    """Length of rib (centred on multiples of pitch) in [0, x], up to a constant."""
    y = x + 0.5 * width
    n = bk.floor(y / pitch)
    return n * width + bk.fmin(y - n * pitch, width)


def _rib_cover(length, offset, knife: KnifeGeometry):
    has_ribs = knife.rib_pitch > 0
    pitch = bk.where(has_ribs, knife.rib_pitch, 1.0)
    width = bk.where(has_ribs, knife.rib_width, 0.0)
    cover = (_cumulative_rib_length(offset + 0.5 * length, pitch, width)
             - _cumulative_rib_length(offset - 0.5 * length, pitch, width))
    return bk.clip(cover, 0.0, length)


def _area_z(p, a_par, a_perp, knife, rib_offset, smoothing, length=None):
    L = _chord(p, a_par, a_perp) if length is None else length
    slope = bk.tan(knife.sharpness_angle)
    t_web = _capped_wedge(p, slope, knife.thickness, smoothing)
    t_rib = _capped_wedge(p, slope, bk.fmax(knife.rib_thickness, knife.thickness), smoothing)
    if rib_offset is None:
        cover = _rib_fraction(knife) * L
    else:
        cover = _rib_cover(L, rib_offset, knife)
    return t_web * (L - cover) + t_rib * cover


def _force(p, a_par, a_perp, knife, coeff, rib_offset, smoothing):
    L = _chord(p, a_par, a_perp)
    return (coeff.k_x * _area_x(p, a_par, a_perp)
            + coeff.k_z * _area_z(p, a_par, a_perp, knife, rib_offset, smoothing, L)
            + coeff.k_edge * L)


#: Elements per block when a large numpy evaluation is split to stay in cache.
_CHUNK = 16384


def _blocked(kernel, knife, coefficients, *arrays):
    """Evaluate ``kernel(*arrays)`` on numpy inputs block by block (same formula).

    Large arrays are broadcast, flattened and evaluated in blocks of ``_CHUNK`` so the
    many temporaries of the closed forms stay in cache (2-3x faster for 1e6 points).
    Symbolic inputs, small inputs, or knives/coefficients holding arrays are evaluated
    in one call.
    """
    present = [a for a in arrays if a is not None]
    if bk.is_symbolic(*present) or max(np.size(a) for a in present) <= 2 * _CHUNK:
        return kernel(*arrays)
    scalars = [] if knife is None else [getattr(knife, f.name) for f in fields(knife)]
    if coefficients is not None:
        scalars += [coefficients.k_x, coefficients.k_z, coefficients.k_edge]
    if bk.is_symbolic(*scalars) or any(np.ndim(v) for v in scalars):
        return kernel(*arrays)
    shape = np.broadcast_shapes(*(np.shape(a) for a in present))
    size = int(np.prod(shape))
    flat = [None if a is None else np.broadcast_to(np.asarray(a, dtype=float), shape).ravel()
            for a in arrays]
    out = np.empty(size)
    for start in range(0, size, _CHUNK):
        block = slice(start, start + _CHUNK)
        out[block] = kernel(*(None if a is None else a[block] for a in flat))
    return out.reshape(shape)


# ---------------------------------------------------------------------------
# public laws
# ---------------------------------------------------------------------------


def branch_section_axes(branch_diameter, insertion_angle):
    """Axes of the branch section in the cutting plane (paper §3).

    Parameters
    ----------
    branch_diameter : array_like or casadi.SX
        Φ, diameter of the (round) branch [m].
    insertion_angle : array_like or casadi.SX
        θ_b, angle between the branch and the trunk axis [rad], in (0, π).

    Returns
    -------
    tuple
        ``(axis_parallel, axis_perpendicular)`` = (Φ / sin θ_b, Φ) [m].
    """
    bk.require_positive("branch_diameter", branch_diameter)
    if not bk.is_symbolic(insertion_angle):
        theta = np.asarray(insertion_angle, dtype=float)
        if not np.all(np.isfinite(theta)) or np.any(theta <= 0) or np.any(theta >= bk.PI):
            raise ValueError(f"insertion_angle must lie in (0, pi) rad, got {insertion_angle!r}")
    return branch_diameter / bk.sin(insertion_angle), branch_diameter + 0.0 * insertion_angle


def equivalent_edge_length(penetration, axis_parallel, axis_perpendicular):
    """Engaged edge length L_eq(p), the chord of the branch ellipse (Eq. 4).

    Parameters
    ----------
    penetration : array_like or casadi.SX
        p, edge depth into the section along the feed [m], in [0, axis_parallel].
    axis_parallel : array_like or casadi.SX
        Φ//, section axis along the feed [m].
    axis_perpendicular : array_like or casadi.SX
        Φ⊥, section axis across the feed [m].

    Returns
    -------
    array_like or casadi.SX
        L_eq [m]; Φ⊥ at p = Φ// / 2, 0 at both ends.
    """
    _check_axes(axis_parallel, axis_perpendicular)
    _check_penetration(penetration, axis_parallel)
    return _chord(penetration, axis_parallel, axis_perpendicular)


def cut_area_x(penetration, axis_parallel, axis_perpendicular):
    """Equivalent area A_xeq(p): ellipse segment of depth p (paper Fig. 14).

    Parameters
    ----------
    penetration : array_like or casadi.SX
        p [m], in [0, axis_parallel].
    axis_parallel : array_like or casadi.SX
        Φ// [m].
    axis_perpendicular : array_like or casadi.SX
        Φ⊥ [m].

    Returns
    -------
    array_like or casadi.SX
        A_xeq [m²]; π Φ// Φ⊥ / 4 at p = Φ//.
    """
    _check_axes(axis_parallel, axis_perpendicular)
    _check_penetration(penetration, axis_parallel)
    return _blocked(lambda p, a, b: _area_x(p, a, b), None, None, penetration,
                    axis_parallel, axis_perpendicular)


def blade_thickness(distance, knife: KnifeGeometry, *, on_rib: bool = False,
                    cap_smoothing: float = 0.0):
    """Blade thickness at a distance behind the edge: ``min(d tan β, e)``.

    Parameters
    ----------
    distance : array_like or casadi.SX
        d, distance behind the edge [m], >= 0.
    knife : KnifeGeometry
        The knife.
    on_rib : bool
        Thickness across a rib (cap ``rib_thickness``) instead of the web (cap ``thickness``).
    cap_smoothing : float
        Width of the C¹ blend at the cap [m]; 0 for the exact minimum.

    Returns
    -------
    array_like or casadi.SX
        Thickness [m].
    """
    bk.require_nonnegative("distance", distance)
    _check_smoothing(cap_smoothing, knife)
    cap = bk.fmax(knife.rib_thickness, knife.thickness) if on_rib else knife.thickness
    return _capped_wedge(distance, bk.tan(knife.sharpness_angle), cap, cap_smoothing)


def rib_cover_length(penetration, axis_parallel, axis_perpendicular, knife: KnifeGeometry,
                     rib_offset=None):
    """Length of the engaged chord that lies on ribs [m] (exact, or the offset mean).

    Parameters
    ----------
    penetration : array_like or casadi.SX
        p [m], in [0, axis_parallel].
    axis_parallel : array_like or casadi.SX
        Φ// [m].
    axis_perpendicular : array_like or casadi.SX
        Φ⊥ [m].
    knife : KnifeGeometry
        The knife (0 for a plain one).
    rib_offset : array_like or casadi.SX, optional
        Branch centre along the edge relative to a rib centre [m]; None for the mean
        over a uniform offset (``L_eq · w / λ``).

    Returns
    -------
    array_like or casadi.SX
        Rib cover C(p) [m], in [0, L_eq].
    """
    _check_axes(axis_parallel, axis_perpendicular)
    _check_penetration(penetration, axis_parallel)
    L = _chord(penetration, axis_parallel, axis_perpendicular)
    if rib_offset is None:
        return _rib_fraction(knife) * L
    return _rib_cover(L, rib_offset, knife)


def cut_area_z(penetration, axis_parallel, axis_perpendicular, knife: KnifeGeometry, *,
               rib_offset=None, cap_smoothing: float = 0.0):
    """Equivalent area A_zeq(p): blade area normal to the feed inside the branch.

    Plain knife: ``L_eq(p) · min(p tan β, e)``. Ribbed knife: the exact integral of the
    thickness profile over the engaged chord (see module docstring).

    Parameters
    ----------
    penetration : array_like or casadi.SX
        p [m], in [0, axis_parallel].
    axis_parallel : array_like or casadi.SX
        Φ// [m].
    axis_perpendicular : array_like or casadi.SX
        Φ⊥ [m].
    knife : KnifeGeometry
        The knife.
    rib_offset : array_like or casadi.SX, optional
        Branch centre along the edge relative to a rib centre [m]; None (default) for
        the expectation over a uniformly random offset.
    cap_smoothing : float
        Width of the C¹ blend at the thickness cap [m]; 0 (default) for the exact min.

    Returns
    -------
    array_like or casadi.SX
        A_zeq [m²].
    """
    _check_axes(axis_parallel, axis_perpendicular)
    _check_penetration(penetration, axis_parallel)
    _check_smoothing(cap_smoothing, knife)
    return _blocked(lambda p, a, b, o: _area_z(p, a, b, knife, o, cap_smoothing), knife, None,
                    penetration, axis_parallel, axis_perpendicular, rib_offset)


def cutting_force(penetration, axis_parallel, axis_perpendicular, knife: KnifeGeometry,
                  coefficients: CuttingCoefficients, *, rib_offset=None,
                  cap_smoothing: float = 0.0):
    """Cutting force F(p) = k_Sx A_xeq + k_Sz A_zeq + k_L L_eq (paper Eq. 3).

    Parameters
    ----------
    penetration : array_like or casadi.SX
        p [m], in [0, axis_parallel]; the branch is severed at p = axis_parallel.
    axis_parallel : array_like or casadi.SX
        Φ// [m].
    axis_perpendicular : array_like or casadi.SX
        Φ⊥ [m].
    knife : KnifeGeometry
        The knife.
    coefficients : CuttingCoefficients
        k_Sx [Pa], k_Sz [Pa], k_L [N/m], e.g. from :func:`cutting_coefficients`.
    rib_offset : array_like or casadi.SX, optional
        See :func:`cut_area_z` [m].
    cap_smoothing : float
        See :func:`cut_area_z` [m].

    Returns
    -------
    array_like or casadi.SX
        F [N] against the feed, >= 0.
    """
    _check_axes(axis_parallel, axis_perpendicular)
    _check_penetration(penetration, axis_parallel)
    _check_smoothing(cap_smoothing, knife)
    return _blocked(lambda p, a, b, o: _force(p, a, b, knife, coefficients, o, cap_smoothing),
                    knife, coefficients, penetration, axis_parallel, axis_perpendicular,
                    rib_offset)
