"""Delimbing law: cutting force of a knife edge through a branch (paper §3, Eq. 3-4).

Geometry (paper Figs. 12-14, DESIGN.md §2.2)
--------------------------------------------
The branch is an elliptical cylinder. In the cutting plane its section is an ellipse
with axis ``Φ//`` along the feed (the trunk axis) and ``Φ⊥`` across it; a round branch
of diameter ``Φ`` leaving the trunk at insertion angle ``θ_b`` has ``Φ⊥ = Φ`` and
``Φ// = Φ / sin θ_b``. The straight knife edge lies across the feed and has penetrated a
depth ``p ∈ [0, Φ//]`` into the section, measured along the feed from the leading end
of the ellipse. With ``a = Φ// / 2`` and ``b = Φ⊥ / 2``:

* ``L_eq(p)`` - engaged edge length, the chord of the ellipse at depth ``p`` (Eq. 4)::

      L_eq = 2 (Φ⊥/Φ//) sqrt((Φ///2)^2 - (p - Φ///2)^2) = 2 (Φ⊥/Φ//) sqrt(p (Φ// - p))

* ``A_xeq(p)`` - area of the ellipse segment of depth ``p`` (the part of the section
  the edge has passed, Fig. 14). With ``s = sin(t/2) = sqrt(p / Φ//)`` for the nearer
  end, the segment of half-angle ``t`` has area ``a b (t - sin t cos t)``; beyond
  ``p = Φ// / 2`` the area is the whole ellipse minus the segment left ahead of the edge.
  ``dA_xeq/dp = L_eq``, and ``A_xeq(Φ//) = π Φ// Φ⊥ / 4``.

* ``A_zeq(p)`` - the blade's area normal to the feed inside the branch: ``L_eq`` times
  the blade thickness at distance ``p`` behind the edge (the paper's rectangle). The
  blade is a wedge of sharpness angle ``β`` whose thickness ``d tan β`` at distance
  ``d`` behind the edge is capped by the plate thickness ``e``.

Ribbed knife (the paper's design rule: lower ``A_zeq``)
-------------------------------------------------------
A ribbed blade is a thin web of thickness ``e`` (``KnifeGeometry.thickness``) carrying
straight ribs that run back from the edge, perpendicular to it: rib ``j`` covers the edge
coordinate ``u ∈ [jλ - w/2, jλ + w/2]`` (pitch ``λ``, width ``w``), and across a rib
the blade is ``e_rib`` thick (``KnifeGeometry.rib_thickness >= thickness``, the total
thickness at a rib, not the rib height). Both web and ribs are ground to the same wedge
angle ``β``, so the thickness profile at distance ``d`` behind the edge is::

    T(u, d) = min(d tan β, e_rib)   on a rib,      min(d tan β, e)   between ribs

and ``A_zeq(p) = ∫ T(u, p) du`` over the engaged chord ``|u - u0| <= L_eq/2``, where
``u0`` (``rib_offset``) is the branch centre's position along the edge relative to a rib
centre. The integral is exact: with the rib cover ``C(p)`` (length of chord lying on
ribs, from the closed-form cumulative rib length of a periodic pattern),
``A_zeq = T_rib·C + T_web·(L_eq - C)``. A branch meets the knife at a random place
along the edge, so by default (``rib_offset=None``) the law returns the expectation
over a uniform offset, which is exactly ``C = L_eq·w/λ`` (smooth in every argument, the
form an optimiser wants). A plain knife has ``rib_pitch = rib_width = rib_thickness = 0``.
Compared with a plain blade of the full thickness ``e_rib`` the ribbed blade has the same
edge and a lower ``A_zeq`` (the thin web between ribs), and a lower section modulus
(:mod:`headopt.laws.strength`): that is the trade-off the optimiser balances.

Modelling assumptions (stated, not inferred)
--------------------------------------------
* The thickness is taken at the full depth ``p`` over the whole engaged chord, as in
  the paper (a conservative simplification of a depth that varies along the chord).
* Clearance ``α``, rake ``γ``, implantation ``ε`` and oblique angle ``δ`` are carried by
  :class:`KnifeGeometry` (checked: ``α + β + γ = 90°``) for the kinematics and the
  strength check; Eq. 3 as identified in the paper folds their effect into the
  coefficients ``k`` (Table 2 is for one tested knife), so only ``β`` enters ``F``.
* Moisture: Table 2 holds at ``reference_moisture_ratio`` (green, above the fibre
  saturation point). Below the fibre saturation point each ``k`` scales like a clear-wood
  strength with the Wood Handbook Eq. 5-3 form (:func:`headopt.laws.wood.moisture_factor`),
  above it is constant. This is a modelling assumption (the paper states only that the
  k's depend on T_H), cited to Kretschmann (2010), Wood Handbook FPL-GTR-190, Eq. 5-3.

Breakpoints and guards (both backends)
--------------------------------------
* ``sqrt`` of the chord is guarded (``max(p(Φ//-p), 0)``): ``L_eq`` is 0, never NaN, at
  the ends; its slope there is genuinely infinite, so optimisers keep ``p`` strictly
  inside ``(0, Φ//)`` with variable bounds.
* ``A_xeq`` near the ends uses an exact power series in ``x = p/Φ//`` (``x^1.5`` times a
  polynomial to ``x^6``, remainder < 1e-20 relative) instead of ``t - sin t cos t``,
  which would cancel; the switch at ``x = 0.001`` is continuous to round-off, and a
  floor of 1e-300 under its square root keeps the CasADi gradient at ``p = 0`` at the
  true value 0 (to ~1e-150) instead of ``0·inf = NaN``.
* The wedge cap ``min(d tan β, e)`` is a kink (continuous, slope jump). With
  ``cap_smoothing = w > 0`` it is replaced by the C¹ quadratic blend
  ``u - (u - e + w)^2 / (4w)`` on ``|u - e| <= w`` (below the cap by at most ``w/4``,
  never negative for ``w <= e``); with ``w = 0`` (default) the exact ``min``.
* Rib edges make ``A_zeq`` kinked in ``p`` for a given ``rib_offset`` (continuous).

Cut energy ``∫_0^Φ// F dp`` is in closed form for the mean rib model: ``∫L_eq dp`` is
the ellipse area ``π Φ// Φ⊥ / 4``; ``∫A_xeq dp = π Φ//² Φ⊥ / 8`` (``A(p) + A(Φ//-p)`` is
the whole ellipse); ``∫L·T dp`` from the primitives of ``sqrt(a²-x²)·x^n``, n = 0, 1, 2.
For a given ``rib_offset`` it is Gauss-Legendre quadrature (numpy only) split at every
breakpoint, exact to round-off on each smooth piece.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from headopt.errors import UnknownNameError
from headopt.laws import backend as bk
from headopt.laws.wood import moisture_factor

__all__ = [
    "ANGLE_SUM_TOLERANCE",
    "KnifeGeometry",
    "CuttingCoefficients",
    "branch_section_axes",
    "equivalent_edge_length",
    "cut_area_x",
    "cut_area_z",
    "blade_thickness",
    "rib_cover_length",
    "cutting_coefficients",
    "cutting_force",
    "cut_energy",
]

#: Tolerance on α + β + γ = π/2 [rad].
ANGLE_SUM_TOLERANCE = 1e-9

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
# things: knife and coefficients
# ---------------------------------------------------------------------------

_KNIFE_REQUIRED = ("clearance_angle", "sharpness_angle", "rake_angle", "thickness",
                   "width", "length")
_KNIFE_OPTIONAL = ("implantation_angle", "oblique_angle", "rib_pitch", "rib_width",
                   "rib_thickness")


@dataclass(frozen=True)
class KnifeGeometry:
    """A delimbing knife (paper Fig. 12), SI units.

    Attributes
    ----------
    clearance_angle : float
        α, between the clearance face and the cut surface [rad].
    sharpness_angle : float
        β, wedge angle between clearance and rake faces [rad], in (0, π/2).
    rake_angle : float
        γ, rake angle [rad]; α + β + γ = π/2 is checked.
    implantation_angle : float
        ε, attitude of the knife relative to the trunk [rad], in [0, π/2).
    oblique_angle : float
        δ, oblique cutting angle of the edge [rad], in [0, π/2).
    thickness : float
        e, plate thickness (between ribs for a ribbed knife) [m].
    rib_pitch : float
        λ, rib spacing along the edge [m]; 0 for a plain knife.
    rib_width : float
        w, rib width along the edge [m], 0 < w <= λ; 0 for a plain knife.
    rib_thickness : float
        e_rib, total blade thickness across a rib [m], >= thickness; 0 for a plain knife.
    width : float
        Width of the blade's root section along the edge, for bending [m].
    length : float
        Lever arm from the blade's root section to the edge, for bending [m].
    """

    clearance_angle: float
    sharpness_angle: float
    rake_angle: float
    implantation_angle: float = 0.0
    oblique_angle: float = 0.0
    thickness: float = 0.0
    rib_pitch: float = 0.0
    rib_width: float = 0.0
    rib_thickness: float = 0.0
    width: float = 0.0
    length: float = 0.0

    def __post_init__(self) -> None:
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        if any(bk.is_symbolic(v) for v in values.values()):
            return  # symbolic design variables: bounds keep them valid
        problems: list[str] = []
        v = {k: np.asarray(x, dtype=float) for k, x in values.items()}
        for name, arr in v.items():
            if not np.all(np.isfinite(arr)):
                problems.append(f"{name} must be finite, got {values[name]!r}")
        if problems:
            raise ValueError("invalid KnifeGeometry: " + "; ".join(problems))
        alpha, beta, gamma = v["clearance_angle"], v["sharpness_angle"], v["rake_angle"]
        if np.any(alpha < 0):
            problems.append(f"clearance_angle must be >= 0, got {values['clearance_angle']!r}")
        if np.any(beta <= 0) or np.any(beta >= bk.PI / 2):
            problems.append(f"sharpness_angle must lie in (0, pi/2) rad, got "
                            f"{values['sharpness_angle']!r}")
        total = alpha + beta + gamma
        if np.any(np.abs(total - bk.PI / 2) > ANGLE_SUM_TOLERANCE):
            problems.append(
                "clearance_angle + sharpness_angle + rake_angle (alpha + beta + gamma) must "
                f"equal 90 deg, got {np.degrees(alpha)} + {np.degrees(beta)} + "
                f"{np.degrees(gamma)} = {np.degrees(total)} deg")
        for name in ("implantation_angle", "oblique_angle"):
            if np.any(v[name] < 0) or np.any(v[name] >= bk.PI / 2):
                problems.append(f"{name} must lie in [0, pi/2) rad, got {values[name]!r}")
        for name in ("thickness", "width", "length"):
            if np.any(v[name] <= 0):
                problems.append(f"{name} must be > 0 m, got {values[name]!r}")
        pitch, rw, rt = v["rib_pitch"], v["rib_width"], v["rib_thickness"]
        for name in ("rib_pitch", "rib_width", "rib_thickness"):
            if np.any(v[name] < 0):
                problems.append(f"{name} must be >= 0 m, got {values[name]!r}")
        plain = (pitch == 0) & (rw == 0) & (rt == 0)
        ribbed = (pitch > 0) & (rw > 0) & (rw <= pitch) & (rt >= v["thickness"])
        if not np.all(plain | ribbed):
            problems.append(
                "rib fields must be all 0 (plain knife) or satisfy rib_pitch > 0, "
                "0 < rib_width <= rib_pitch and rib_thickness >= thickness; got "
                f"rib_pitch={values['rib_pitch']!r}, rib_width={values['rib_width']!r}, "
                f"rib_thickness={values['rib_thickness']!r}, thickness={values['thickness']!r}")
        if problems:
            raise ValueError("invalid KnifeGeometry: " + "; ".join(problems))

    @classmethod
    def from_params(cls, mapping: Mapping[str, float]) -> KnifeGeometry:
        """Build a knife from a flat mapping of SI values (e.g. a parameter-set group).

        Parameters
        ----------
        mapping : Mapping[str, float]
            Keys are the field names (``clearance_angle`` [rad], ``thickness`` [m] ...);
            ``implantation_angle``, ``oblique_angle`` and the rib fields are optional
            (default 0). Other keys (e.g. ``description``) are not allowed.

        Returns
        -------
        KnifeGeometry

        Raises
        ------
        ValueError
            Naming every missing or unknown key: an unknown one raises
            ``headopt.errors.UnknownNameError`` (a ValueError) with the closest valid name.
        """
        valid = _KNIFE_REQUIRED + _KNIFE_OPTIONAL
        unknown = [str(key) for key in mapping if key not in valid]
        missing = [key for key in _KNIFE_REQUIRED if key not in mapping]
        note = f"; missing knife field(s) {', '.join(map(repr, missing))}" if missing else ""
        if unknown:
            raise UnknownNameError("knife field", unknown, valid, note=note)
        if missing:
            raise ValueError(note[2:] + f" (valid fields: {', '.join(valid)})")
        return cls(**{k: mapping[k] for k in mapping})

    @property
    def rib_fraction(self):
        """Fraction w/λ of the edge lying on ribs [-] (0 for a plain knife)."""
        return _rib_fraction(self)

    def plain_equivalent(self) -> KnifeGeometry:
        """Plain knife with the same edge and the full thickness (``rib_thickness``).

        For a plain knife, the knife itself.
        """
        if bk.is_symbolic(self.rib_pitch) or np.any(np.asarray(self.rib_pitch) > 0):
            return KnifeGeometry(self.clearance_angle, self.sharpness_angle, self.rake_angle,
                                 self.implantation_angle, self.oblique_angle,
                                 bk.fmax(self.rib_thickness, self.thickness),
                                 0.0, 0.0, 0.0, self.width, self.length)
        return self


def _rib_fraction(knife: KnifeGeometry):
    """Fraction w/λ of the edge on ribs (0 for a plain knife), backend-neutral."""
    pitch = knife.rib_pitch
    safe_pitch = bk.where(pitch > 0, pitch, 1.0)
    return bk.where(pitch > 0, knife.rib_width / safe_pitch, 0.0)


_COEFF_KEYS = {"k_x": "cutting_coefficient_x", "k_z": "cutting_coefficient_z",
               "k_edge": "cutting_coefficient_edge"}


@dataclass(frozen=True)
class CuttingCoefficients:
    """Coefficients of Eq. 3 (paper Table 2), SI units.

    Attributes
    ----------
    k_x : float
        k_Sx, multiplies A_xeq [Pa] (Table 2: 7.76 N/mm²).
    k_z : float
        k_Sz, multiplies A_zeq [Pa] (Table 2: 182.09 N/mm²).
    k_edge : float
        k_L, multiplies L_eq [N/m] (Table 2: 85.27 N/mm).
    """

    k_x: float
    k_z: float
    k_edge: float

    def __post_init__(self) -> None:
        for name in ("k_x", "k_z", "k_edge"):
            bk.require_nonnegative(name, getattr(self, name))

    @classmethod
    def from_params(cls, mapping: Mapping[str, float]) -> CuttingCoefficients:
        """Read ``cutting_coefficient_x``, ``_z``, ``_edge`` (SI) from a mapping.

        Parameters
        ----------
        mapping : Mapping[str, float]
            E.g. the ``paper_reference`` parameter set [Pa, Pa, N/m].

        Returns
        -------
        CuttingCoefficients
        """
        missing = [key for key in _COEFF_KEYS.values() if key not in mapping]
        if missing:
            raise ValueError(f"cutting coefficients: missing key(s) {missing} in params")
        return cls(**{f: mapping[key] for f, key in _COEFF_KEYS.items()})


def cutting_coefficients(moisture_ratio, params: Mapping[str, float], *,
                         dry_to_green_ratio=None, fibre_saturation=None
                         ) -> CuttingCoefficients:
    """Coefficients of Eq. 3 at moisture ratio ``T_H`` (modelling assumption, see module).

    ``k(T_H) = k_ref · f(T_H) / f(T_ref)`` with the Wood Handbook Eq. 5-3 factor
    ``f(M) = R ** ((Mp - min(M, Mp)) / (Mp - 0.12))``: constant above the fibre
    saturation point ``Mp``, rising to ``R`` times the green value at 12 %.

    Parameters
    ----------
    moisture_ratio : array_like or casadi.SX
        T_H, moisture content of the branch wood, dry basis, as a fraction [-].
    params : Mapping[str, float]
        Holds ``cutting_coefficient_x`` [Pa], ``cutting_coefficient_z`` [Pa],
        ``cutting_coefficient_edge`` [N/m] and ``reference_moisture_ratio`` [-]
        (the moisture at which they hold; e.g. the ``paper_reference`` set), and
        optionally ``dry_to_green_ratio`` [-] and ``fibre_saturation_moisture`` [-].
    dry_to_green_ratio : float, optional
        R = P12 / Pg of the wood property the k's scale with [-]; overrides params.
        E.g. compression parallel of white oak, Table 5-3a: 51.3 / 24.5 MPa.
    fibre_saturation : float, optional
        Mp as a fraction [-] (Table 5-13; 0.25 when not listed); overrides params.

    Returns
    -------
    CuttingCoefficients
        k_x [Pa], k_z [Pa], k_edge [N/m] at ``moisture_ratio`` (arrays if it is one).

    Raises
    ------
    ValueError
        If a key is missing (all named at once) or a value is out of range.
    """
    base = CuttingCoefficients.from_params(params)
    missing = []
    if "reference_moisture_ratio" not in params:
        missing.append("reference_moisture_ratio")
    ratio = dry_to_green_ratio if dry_to_green_ratio is not None else params.get(
        "dry_to_green_ratio")
    if ratio is None:
        missing.append("dry_to_green_ratio (argument or params key)")
    mp = fibre_saturation if fibre_saturation is not None else params.get(
        "fibre_saturation_moisture")
    if mp is None:
        missing.append("fibre_saturation (argument or params key 'fibre_saturation_moisture')")
    if missing:
        raise ValueError("cutting_coefficients: missing " + "; ".join(missing))
    bk.require_nonnegative("moisture_ratio", moisture_ratio)
    scale = (moisture_factor(moisture_ratio, ratio, mp)
             / moisture_factor(params["reference_moisture_ratio"], ratio, mp))
    return CuttingCoefficients(base.k_x * scale, base.k_z * scale, base.k_edge * scale)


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
