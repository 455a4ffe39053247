"""The roller–trunk contact of the planar model: force–penetration from the gripping law.

The feeding law's gripping model gives the clamp a roller's spikes carry at a spike depth
h (the depth of the reference row's tip) on a trunk of diameter d: F = σ⊥·ΣA_t(h, d)
(:func:`headopt.laws.feeding.roller_contact_areas`; paper Eq. 1–2). Read the other way
round it is the contact's force–penetration curve, which the compiled loop
(:mod:`headopt.sim.planar.kernel`) uses as the normal law of a compliant contact in
place of a rigid Chipmunk collision. The curve is tabulated here once per roller, in
areas (geometry only: σ⊥ multiplies it in the loop, so samples that vary the stresses
share the table), from the law's own batch solve (:func:`headopt.laws.feeding.
adhesion_coefficient_batch`, whose depth for a load F/σ⊥ is the inverse of ΣA_t).

The contact (all its constants are in :class:`GripLaw`):

* normal: N = σ⊥·ΣA_t(h, d) + c_n·ḣ, N ≥ 0 (no tension), h the penetration of the spike
  tips' circle (radius drum/2 + hs) into the trunk's outline, measured across the axis
  at the roller's station; beyond h = hs the drum bears on the wood: the curve goes on
  with ``drum_stiffness_factor`` × the curve's greatest slope (an assumption; the
  health check's limit bounds the depth);
* damping c_n = 2 ζ_n √(k(h)·m_n), ζ_n = ``normal_damping_ratio`` on the local stiffness
  k(h) = σ⊥·dΣA_t/dh and the contact's effective mass m_n (arm and roller at the tip in
  series with the trunk); it vanishes with k at first touch, so no force jumps in;
* traction: a stick spring with a slip limit (Cundall–Strack): the tangential elastic
  displacement δ accumulates the slip speed, F_t = −(k_t δ + c_t v_slip), capped at
  c_adh(N, d)·N (the feeding law's adhesion coefficient, as before); when capped the
  contact slides and δ is reset to the cap. k_t = c_adh(N0)·N0 / ``stick_displacement``
  (the nominal traction limit is reached after that much elastic travel: an assumption,
  of the order of a spike's bending plus the wood's crushing ahead of it), c_t =
  2 ζ_t √(k_t m_t), ζ_t = ``tangential_damping_ratio``, m_t the roller's rotational mass
  at the contact (J/R²) in series with the trunk.

The explicit step (the planar loop reads the contact where Chipmunk's step moves the
bodies, its dampers at the rates at the end of the step, ``headopt.sim.planar.contacts``)
is stable while ω·dt < 2 for ω = √(k/m) without damping, < 0.82 at ζ = 0.5 and < 0.63 at
ζ = 0.7 with the dampers read half a step on; :func:`stability` gives ω·dt of the
stiffest normal and tangential branches.

The constants named in ``code`` are :class:`headopt.sim.Settings` fields (assumptions,
without a published value). This room imports NumPy and the feeding law only.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from headopt.laws import feeding

__all__ = ["GripTable", "GripLaw", "grip_table", "grip_law", "stability", "edge_stiffness",
           "effective_tip_mass", "response_time"]

_DIAMETERS = np.linspace(0.04, 1.0, 49)  # trunk diameters of the table [m]
_N_DEPTH = 65  # depth nodes from 0 to hs
_LOADS = np.geomspace(1e-8, 3e-2, 513)  # normalised loads F/σ⊥ of the batch solve [m²]


class GripTable(NamedTuple):
    """ΣA_t over (diameter, depth) with its integral, for the compiled loop (SI)."""

    diameters: np.ndarray  #: (nd,) [m]
    h_step: float  #: depth grid step [m] (depths 0, h_step, ..., hs)
    area: np.ndarray  #: (nd, nh) ΣA_t [m²]
    volume: np.ndarray  #: (nd, nh) ∫0^h ΣA_t dh' [m³] (the stored energy over σ⊥)
    drum_slope: float  #: dΣA_t/dh beyond hs [m]
    spike_height: float  #: hs [m]


class GripLaw(NamedTuple):
    """The constants of one roller's contact (SI)."""

    tip_radius: float  #: drum radius + spike height [m]
    normal_mass: float  #: m_n [kg]
    tangential_mass: float  #: m_t [kg]
    normal_damping_ratio: float
    tangential_stiffness: float  #: k_t [N/m]
    tangential_damping: float  #: c_t [N s/m]


@functools.lru_cache(maxsize=16)
def grip_table(roller: feeding.RollerGeometry, drum_stiffness_factor: float) -> GripTable:
    """The roller's ΣA_t(h, d) table, from the law's batch solve (cached per roller).

    ``drum_stiffness_factor``: the slope beyond hs as a multiple of the spike curve's
    greatest slope (``headopt.sim.Settings.drum_stiffness_factor``).

    For each diameter the law's depths of the loads F/σ⊥ (σ⊥ = 1) are inverted onto a
    uniform depth grid (the depth is increasing in the load until the spikes bottom out,
    where ΣA_t is the spikes' capacity).
    """
    hs = float(roller.spike_height)
    q = _LOADS[:, None] * np.ones((1, len(_DIAMETERS)))
    d = np.ones((len(_LOADS), 1)) * _DIAMETERS[None, :]
    b = feeding.adhesion_coefficient_batch(q.ravel(), d.ravel(), roller, 1.0, 1.0,
                                           on_overload="saturate")
    depth = np.asarray(b.reference_depth, dtype=float).reshape(q.shape)
    cap = np.asarray(b.capacity, dtype=float).reshape(q.shape)[0]
    hg = np.linspace(0.0, hs, _N_DEPTH)
    area = np.empty((len(_DIAMETERS), _N_DEPTH))
    for i in range(len(_DIAMETERS)):
        keep = depth[:, i] < hs * (1.0 - 1e-9)
        x = np.concatenate([[0.0], depth[keep, i], [hs]])
        y = np.concatenate([[0.0], _LOADS[keep], [cap[i]]])
        x, idx = np.unique(x, return_index=True)
        area[i] = np.interp(hg, x, y[idx])
    area = np.maximum.accumulate(area, axis=1)
    step = hg[1] - hg[0]
    volume = np.concatenate([np.zeros((len(_DIAMETERS), 1)),
                             np.cumsum(0.5 * (area[:, 1:] + area[:, :-1]) * step, axis=1)],
                            axis=1)
    slope = float(np.max(np.diff(area, axis=1)) / step)
    return GripTable(_DIAMETERS.copy(), float(step), area, volume,
                     drum_stiffness_factor * slope, hs)


def effective_tip_mass(arm_mass: float, arm_inertia: float, pivot, tip, roller_mass: float
                       ) -> float:
    """Mass of an arm (centre of gravity mid-way pivot–tip) and its roller at the tip [kg]."""
    L2 = (tip[0] - pivot[0]) ** 2 + (tip[1] - pivot[1]) ** 2
    return (arm_inertia + arm_mass * 0.25 * L2) / L2 + roller_mass


def grip_law(roller: feeding.RollerGeometry, *, tip_mass: float, trunk_mass: float,
             roller_inertia: float, contact_radius: float, nominal_clamp: float,
             nominal_c_adh: float, normal_damping_ratio: float,
             tangential_damping_ratio: float, stick_displacement: float) -> GripLaw:
    """One roller's contact constants (see the module docstring for each).

    The last three are :class:`headopt.sim.Settings`' fields of those names.
    """
    m_n = tip_mass * trunk_mass / (tip_mass + trunk_mass)
    m_r = roller_inertia / contact_radius ** 2
    m_t = m_r * trunk_mass / (m_r + trunk_mass)
    k_t = nominal_c_adh * nominal_clamp / stick_displacement
    c_t = 2.0 * tangential_damping_ratio * math.sqrt(k_t * m_t)
    return GripLaw(roller.tip_radius, m_n, m_t, normal_damping_ratio, k_t, c_t)


def response_time(trunk_mass: float, stiffness: float, drive_lag: float) -> float:
    """How long the feed's response to a branch's cut follows the cut [s].

    A branch contact's window for the peaks extends this far past the branch's severing.
    Half the period of the trunk's axial mode on the rollers' stick springs (the springs'
    rebound after a branch is cut) plus the drive's lag ``drive_lag`` (the time constant
    of its speed loop, :attr:`headopt.sim.core.scene.Scene.drive_lag`: the motors' torque
    answers the speed the cut took with that delay). ``trunk_mass`` [kg]; ``stiffness``:
    the rollers' tangential stiffnesses k_t together [N/m] (:mod:`headopt.sim.result`).
    """
    return math.pi * math.sqrt(trunk_mass / stiffness) + drive_lag


def stability(table: GripTable, law: GripLaw, stress_perpendicular: float,
              dt: float, drum_stiffness_factor: float) -> dict[str, float]:
    """ω·dt of the stiffest branches of the contact (explicit stability: < 2).

    ``normal_spikes``: the spikes' greatest slope; ``normal_drum``: the drum beyond hs;
    ``tangential``: the stick spring; with their stiffnesses [N/m] and masses [kg].
    """
    k_sp = stress_perpendicular * table.drum_slope / drum_stiffness_factor
    k_dr = stress_perpendicular * table.drum_slope
    return {"k_spikes_N_m": k_sp, "k_drum_N_m": k_dr, "k_t_N_m": law.tangential_stiffness,
            "m_n_kg": law.normal_mass, "m_t_kg": law.tangential_mass,
            "normal_spikes": math.sqrt(k_sp / law.normal_mass) * dt,
            "normal_drum": math.sqrt(k_dr / law.normal_mass) * dt,
            "tangential": math.sqrt(law.tangential_stiffness / law.tangential_mass) * dt}


def edge_stiffness(knife, stress_perpendicular: float) -> float:
    """The knife edge's contact stiffness on the stem [N/m]: wood crushing under the wedge.

    Pressed a depth δ into the surface, the wedge of clearance angle α and sharpness β
    (its faces at α and α + β to the surface) bears on a strip of width
    w = δ·(cot α + cot(α + β)) along its width b; the wood crushes at σ⊥ under it, so
    N = σ⊥·b·(cot α + cot(α + β))·δ: a linear law (the derivation's assumption: a sharp
    wedge, crushing at the mean admissible stress from the first contact, the width b the
    knife's loaded width ``width``).
    """
    a = float(knife.clearance_angle)
    b = float(knife.sharpness_angle)
    return stress_perpendicular * float(knife.width) * (1.0 / math.tan(a)
                                                        + 1.0 / math.tan(a + b))
