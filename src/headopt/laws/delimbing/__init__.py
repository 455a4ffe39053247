"""Delimbing law: cutting force of a knife edge through a branch (paper §3, Eq. 3-4).

Geometry (paper Figs. 12-14)
----------------------------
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
Modules
-------
- :mod:`~headopt.laws.delimbing.knife`: the knife and the cutting coefficients (with the
  moisture law);
- :mod:`~headopt.laws.delimbing.section`: the branch's cut section, the cut areas and
  edge length, and the cutting force F(p);
- :mod:`~headopt.laws.delimbing.energy`: the work of a whole cut in closed form.

Every public name is importable from ``headopt.laws.delimbing`` itself.
"""

from headopt.laws.delimbing.energy import cut_energy
from headopt.laws.delimbing.knife import (
    ANGLE_SUM_TOLERANCE,
    CuttingCoefficients,
    KnifeGeometry,
    cutting_coefficients,
)
from headopt.laws.delimbing.section import (
    blade_thickness,
    branch_section_axes,
    cut_area_x,
    cut_area_z,
    cutting_force,
    equivalent_edge_length,
    rib_cover_length,
)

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
