"""The knife and the cutting coefficients of the delimbing law (paper §3, Table 2).

:class:`KnifeGeometry` holds a knife's angles, edge and ribs; :class:`CuttingCoefficients`
the k's of Eq. 4 and :func:`cutting_coefficients` their value at a moisture ratio (Wood
Handbook moisture law). See :mod:`headopt.laws.delimbing` for the law itself.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from headopt.errors import UnknownNameError
from headopt.laws import backend as bk
from headopt.laws.wood import moisture_factor

__all__ = ["ANGLE_SUM_TOLERANCE", "KnifeGeometry", "CuttingCoefficients", "cutting_coefficients"]


#: Tolerance on α + β + γ = π/2 [rad].
ANGLE_SUM_TOLERANCE = 1e-9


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
