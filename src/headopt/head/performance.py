"""The head performance model: one definition of each quantity built on the laws.

The simulator set-up (:mod:`headopt.sim.core.scene`, :mod:`headopt.sim.core.cutting`), the UQ
models (:mod:`headopt.uq.models`) and the optimiser (:mod:`headopt.opt.head_model`,
:mod:`headopt.opt.robust`) all read these functions; none of them re-derives a radius,
a feed capacity, a peak cutting force or a stall margin of its own. Each function takes
numpy arrays or floats, and those marked *dual* also CasADi symbols (through
:mod:`headopt.laws.backend`, as the laws do).

Effective roller radius (why this one)
--------------------------------------
The paper obtains the drive force as the drive torque of a roller divided by "the
distance between the roller axis and the centre of the front surface" (§ on F_e,max):
the wood pushes on the embedded front faces of the spikes, and the resultant of that
pressure acts at the centroid of the embedded frontal area. For the reference spike (on
the contact normal, embedded to the clamp depth h0) that centroid lies
``arm = hs − h0 + ∫_0^h0 A_f(y) dy / A_f(h0)`` from the drum surface
(:func:`headopt.laws.strength.frontal_area_lever_arm`), so

    r_drive = D/2 + arm,   D/2 + hs − h0 <= r_drive <= D/2 + hs.

The alternatives used before are bounds of it, not the quantity: ``D/2`` (the drum, the
old UQ stall model) ignores the spikes the force acts on, and ``D/2 + hs − h0`` (the trunk
surface, the old simulator set-up) puts the whole load at the entry of the wood, where
the frontal area starts from zero. ``D/2 + hs − h0`` stays the *contact* radius: the
distance from the roller axis to the trunk surface, which places the arms and the
rigid roller circle of the simulator (:func:`contact_radius`).

Other quantities
----------------
- :func:`feed_capacity`: per roller, the smaller of the traction ``c_adh·F_s = F_e,max``
  and the motor's ``T_max / r_drive`` (dual).
- :func:`stall_margin`: ``n_rollers × feed capacity − F_peak`` (dual); :func:`stall_excess`
  the normalised form the robust chance constraint uses (same sign, opposite).
- :func:`peak_cutting_force`: max over the penetration of
  :func:`headopt.laws.delimbing.cutting_force`, by a grid uniform in the ellipse angle
  θ = arccos(1 − 2p/Φ//) and a golden-section search in the grid cells around the best
  node (F is unimodal in p but may peak at a kink where a wedge cap engages, which a
  parabola would not find); 1e-10 relative against a 20,001-point search in the tests.
  :func:`peak_epigraph_forces` is the same law on :data:`PEAK_FRACTIONS` (fixed data),
  the rows an NLP bounds its peak variable with (CasADi), and :func:`epigraph_peak`
  their maximum in numpy: the optimiser's peak, which its numpy re-evaluation must share
  with the NLP (a feasibility check at 1e-6 would otherwise fail on the grid error, up
  to 7e-4 relative below the exact peak).
- :func:`cut_excess_work`, :func:`ramp_kinetic_energy`, :func:`carried_mass`,
  :func:`momentum_stall_excess` and :func:`attacks_needed`: the stall with the stem's
  momentum (dual but the last). A branch stops the stem when the work its cut needs
  beyond the rollers' push exceeds the kinetic energy the stem brings to it; a re-attack
  brings the energy of a ramp over the back-off distance to where the last one stopped.
  :mod:`headopt.opt.stem_stall` combines them per stem.
- Actuator size: :func:`hydraulic_motor_torque` (a hydraulic motor's torque η D p / 2π,
  the head's :attr:`headopt.head.model.Hydraulics.max_torque`) and its inverse
  :func:`motor_displacement_for_torque`; :func:`pump_flow_for_speed`, the flow that
  turns ``motors`` parallel motors of displacement D at the feed speed v on the drive
  radius r, ``motors · D · v / (2π r)``; :func:`installed_hydraulic_power`, relief
  pressure × pump flow, the hydraulic power a circuit must be built for. Sized for a
  torque T at the relief pressure p and the feed speed v it is ``motors · T · v / (η r)``,
  the motors' full torque at full speed over their efficiency (dual).
- :class:`AdhesionTable` (built by :func:`adhesion_table`): the one c_adh table of the
  project, the law's clamp equilibrium solved once on a grid of trunk diameter ×
  normalised load ``F_s/σ⊥`` (the spike depth, ΣA_t and ΣA_f depend on the load only
  through it), scaled exactly to other stresses, interpolated by one stated rule. The
  simulator's table (many diameters), its depth curve and the UQ table method (one
  diameter each) are instances of it; the optimiser calls the law itself.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from headopt.laws import backend as bk
from headopt.laws.delimbing import branch_section_axes, cut_energy, cutting_force
from headopt.laws.feeding import (
    adhesion_coefficient_batch,
    spike_frontal_area,
)
from headopt.laws.strength import frontal_area_lever_arm

__all__ = ["roller_fields", "front_surface_arm", "effective_roller_radius",
           "contact_radius", "feed_capacity", "stall_margin", "stall_excess",
           "peak_cutting_force", "branch_peak_force", "branch_mean_cutting_force",
           "peak_epigraph_forces", "epigraph_peak", "cut_excess_work",
           "ramp_kinetic_energy", "carried_mass", "momentum_stall_excess", "attacks_needed",
           "EXCESS_POINTS",
           "PEAK_FRACTIONS", "PEAK_GRID_POINTS", "PEAK_ITERATIONS", "AdhesionTable",
           "AdhesionState", "adhesion_table", "hydraulic_motor_torque",
           "motor_displacement_for_torque", "pump_flow_for_speed", "installed_hydraulic_power"]

#: fractions of Φ// at which an NLP bounds a branch's peak force from below (epigraph
#: rows; fixed data, so no square root or arcsine of the law depends on a variable). F
#: peaks beyond Φ///2 because A_xeq and the wedge thickness grow with p.
PEAK_FRACTIONS = np.linspace(0.5, 0.95, 28)
#: nodes of the numeric peak search, uniform in the ellipse angle over [0, π].
PEAK_GRID_POINTS = 33
#: nodes of :func:`cut_excess_work`'s quadrature, uniform in the ellipse angle over [0, π].
EXCESS_POINTS = 65
#: golden-section steps of the numeric peak search (0.618^60 ~ 3e-13 of two cells).
PEAK_ITERATIONS = 60

_ROLLER_NAMES = ("diameter", "spike_diameter", "spike_height", "front_cut_angle",
                 "back_cut_angle")


def roller_fields(roller) -> dict[str, Any]:
    """The geometry fields a radius needs, from a RollerGeometry or a mapping."""
    if isinstance(roller, Mapping):
        return {k: roller[k] for k in _ROLLER_NAMES}
    return {k: getattr(roller, k) for k in _ROLLER_NAMES}


def front_surface_arm(depth, roller):
    """Distance from the drum surface to the centroid of the embedded frontal area [m].

    *Dual.* The reference spike embedded to ``depth`` h0 (:func:`headopt.laws.strength.
    frontal_area_lever_arm` over :func:`headopt.laws.feeding.spike_frontal_area`).

    Parameters
    ----------
    depth : array_like or casadi.SX
        h0 [m], in (0, hs].
    roller : RollerGeometry or Mapping
        ``diameter``, ``spike_diameter``, ``spike_height``, ``front_cut_angle``,
        ``back_cut_angle`` (floats, arrays or symbols).
    """
    r = roller_fields(roller)

    def frontal(y):
        return spike_frontal_area(y, r["spike_diameter"], r["spike_height"],
                                  r["front_cut_angle"], r["back_cut_angle"])

    # a roller of numbers: the quadrature's nodes in one call of the law
    at_once = all(type(v) in (float, int, np.float64) for v in r.values())
    return frontal_area_lever_arm(depth, r["spike_height"], frontal, at_once=at_once)


def effective_roller_radius(depth, roller):
    """Radius that turns a roller's drive torque into feed force, D/2 + arm [m].

    *Dual.* The distance from the roller axis to the centroid of the embedded front
    surface of the reference spike (the paper's rule; see the module docstring).

    Parameters
    ----------
    depth : array_like or casadi.SX
        Spike depth h0 at the clamp equilibrium [m], in (0, hs].
    roller : RollerGeometry or Mapping
        See :func:`front_surface_arm`.
    """
    return 0.5 * roller_fields(roller)["diameter"] + front_surface_arm(depth, roller)


def contact_radius(depth, roller):
    """Distance from the roller axis to the trunk surface, D/2 + hs − h0 [m].

    *Dual.* The geometry of the contact (where the arms and the simulator's rigid
    roller circle sit), not the drive radius (:func:`effective_roller_radius`).
    """
    r = roller_fields(roller)
    return 0.5 * r["diameter"] + r["spike_height"] - depth


def feed_capacity(max_feed_force, max_torque, radius):
    """Feed force one roller can give [N]: min(traction F_e,max, motor T_max / r).

    *Dual.* ``max_feed_force`` F_e,max = c_adh·F_s [N]; ``max_torque`` T_max [N·m]
    (``inf`` for an ideal drive, numpy only); ``radius`` the effective roller radius [m].
    """
    return bk.fmin(max_feed_force, max_torque / radius)


def stall_margin(peak_force, max_feed_force, max_torque, radius, rollers):
    """``rollers × feed capacity − F_peak`` [N]; negative: the feed stalls. *Dual.*."""
    return rollers * feed_capacity(max_feed_force, max_torque, radius) - peak_force


def hydraulic_motor_torque(displacement, pressure, efficiency):
    """A hydraulic motor's torque ``η D p / 2π`` [N·m] (D [m³/rev], p [Pa]). *Dual.*."""
    return efficiency * displacement * pressure / (2.0 * math.pi)


def motor_displacement_for_torque(torque, pressure, efficiency):
    """The displacement giving ``torque`` at ``pressure``, ``2π T / (η p)`` [m³]. *Dual.*."""
    return 2.0 * math.pi * torque / (efficiency * pressure)


def pump_flow_for_speed(displacement, feed_speed, radius, motors):
    """Flow that turns ``motors`` parallel motors at the feed speed [m³/s]. *Dual.*.

    ``motors · D · v / (2π r)``: each motor of displacement D [m³/rev] turns at
    v / (2π r) rev/s on the drive radius r [m] (no leakage).
    """
    return motors * displacement * feed_speed / (2.0 * math.pi * radius)


def installed_hydraulic_power(pressure, flow):
    """Installed hydraulic power: relief pressure × pump flow [W]. *Dual.*."""
    return pressure * flow


def stall_excess(peak_force, max_feed_force, max_torque, radius, rollers,
                 force_scale: float):
    """Normalised stall excess ``max((F − nF_e)/F_scale, (F·r/n − T)/T)`` [-]. *Dual.*.

    Positive exactly where :func:`stall_margin` is negative (grip or motor exceeded):
    the form the robust chance constraint smooths, each branch scaled to order one.
    """
    grip = (peak_force - rollers * max_feed_force) / force_scale
    motor = (peak_force * radius / rollers - max_torque) / max_torque
    return bk.fmax(grip, motor)


def peak_epigraph_forces(axis_parallel, axis_perpendicular, knife, coefficients, *,
                         cap_smoothing: float = 0.0, fractions=PEAK_FRACTIONS):
    """The law on the fixed penetrations ``fractions·Φ//`` of one branch [N]. *Dual.*.

    The rows ``F(p_k) <= peak`` bound an NLP's peak variable; at the optimum it equals
    the grid maximum, which lies below :func:`peak_cutting_force` by the grid error
    (stated in the tests). ``knife`` and ``coefficients`` may hold symbols; the branch
    axes are numbers.
    """
    p = np.asarray(fractions, dtype=float) * float(axis_parallel)
    knife_fields = [getattr(knife, f.name) for f in fields(knife)]
    if bk.is_symbolic(*knife_fields, *[getattr(coefficients, f.name)
                                       for f in fields(coefficients)]):
        p = ca.DM(p)
    return cutting_force(p, float(axis_parallel), float(axis_perpendicular), knife,
                         coefficients, cap_smoothing=cap_smoothing)


def epigraph_peak(axis_parallel, axis_perpendicular, knife, coefficients, *,
                  cap_smoothing: float = 0.0, fractions=PEAK_FRACTIONS):
    """Max of :func:`peak_epigraph_forces` (numpy, vectorised over branches) [N].

    The value an NLP's peak variable takes at its optimum; below
    :func:`peak_cutting_force` by the grid error (at most 7e-4 relative on the design
    problem's branches at the reference head, stated and tested in
    tests/unit/head/test_performance.py).
    """
    a_par = np.asarray(axis_parallel, dtype=float)[..., None]
    a_perp = np.asarray(axis_perpendicular, dtype=float)[..., None]
    f = cutting_force(np.asarray(fractions, dtype=float) * a_par, a_par, a_perp,
                      _expand(knife), _expand(coefficients), cap_smoothing=cap_smoothing)
    return np.max(np.asarray(f, dtype=float), axis=-1)


def peak_cutting_force(axis_parallel, axis_perpendicular, knife, coefficients, *,
                       cap_smoothing: float = 0.0, points: int = PEAK_GRID_POINTS,
                       iterations: int = PEAK_ITERATIONS):
    """Peak over the penetration of the cutting force of branches (numpy, vectorised).

    Parameters
    ----------
    axis_parallel, axis_perpendicular : array_like
        Φ//, Φ⊥ of the branch sections [m] (broadcast together and with the knife and
        coefficient fields).
    knife : KnifeGeometry
        The knife (fields may be arrays).
    coefficients : CuttingCoefficients
        k's of Eq. 3 (fields may be arrays).
    cap_smoothing : float
        C1 blend width of the wedge-thickness cap [m] (0: the sharp law).
    points, iterations : int
        Grid nodes uniform in θ = arccos(1 − 2p/Φ//) and golden-section steps.

    Returns
    -------
    peak : ndarray
        max_p F(p) [N].
    penetration : ndarray
        The p at which it is reached [m].
    """
    a_par = np.asarray(axis_parallel, dtype=float)
    a_perp = np.asarray(axis_perpendicular, dtype=float)
    shape = np.broadcast_shapes(a_par.shape, a_perp.shape, *_field_shapes(knife),
                                *_field_shapes(coefficients))
    a_par = np.broadcast_to(a_par, shape)
    a_perp = np.broadcast_to(a_perp, shape)
    # what every evaluation shares, made once (the search evaluates the law 63 times, and
    # each golden-section step needs the one before it: the steps cannot run at once)
    ap, aq = a_par[..., None], a_perp[..., None]
    knife_x, coefficients_x = _expand(knife), _expand(coefficients)

    def force(theta):
        p = np.clip(0.5 * ap * (1.0 - np.cos(theta)), 0.0, ap)
        return np.asarray(cutting_force(p, ap, aq, knife_x, coefficients_x,
                                        cap_smoothing=cap_smoothing), dtype=float)

    step = np.pi / (points - 1)
    grid = np.broadcast_to(force(np.linspace(0.0, np.pi, points)), (*shape, points))
    i = grid.argmax(axis=-1)
    lo = np.maximum(i - 1, 0) * step
    hi = np.minimum(i + 1, points - 1) * step
    r = (np.sqrt(5.0) - 1.0) / 2.0
    c, d = hi - r * (hi - lo), lo + r * (hi - lo)
    fc, fd = _one(force, c), _one(force, d)
    for _ in range(iterations):
        left = fc > fd
        hi = np.where(left, d, hi)
        lo = np.where(left, lo, c)
        new_c = np.where(left, hi - r * (hi - lo), d)
        new_d = np.where(left, c, lo + r * (hi - lo))
        f_new = _one(force, np.where(left, new_c, new_d))
        fc, fd = np.where(left, f_new, fd), np.where(left, fc, f_new)
        c, d = new_c, new_d
    best_t = np.where(fc >= fd, c, d)
    best_f = np.maximum(fc, fd)
    grid_best = grid.max(axis=-1)
    use_grid = grid_best > best_f
    theta = np.where(use_grid, i * step, best_t)
    peak = np.where(use_grid, grid_best, best_f)
    return peak, np.clip(0.5 * a_par * (1.0 - np.cos(theta)), 0.0, a_par)


def branch_peak_force(branch_diameter, insertion_angle, knife, coefficients, *,
                      cap_smoothing: float = 0.0):
    """:func:`peak_cutting_force` of branches given by diameter [m] and angle [rad] [N]."""
    a_par, a_perp = branch_section_axes(branch_diameter, insertion_angle)
    return peak_cutting_force(a_par, a_perp, knife, coefficients,
                              cap_smoothing=cap_smoothing)[0]


def branch_mean_cutting_force(branch_diameter, insertion_angle, knife, coefficients, *,
                              cap_smoothing: float = 0.0):
    """Mean cutting force over a whole cut, ∫_0^Φ// F(p) dp / Φ// [N].

    The cut's energy (:func:`headopt.laws.delimbing.cut_energy`, the same law the simulator
    tabulates) over its length Φ//: the force a feed drive must keep up, on average, while
    the knife passes through a branch given by diameter [m] and insertion angle [rad].
    """
    a_par, a_perp = branch_section_axes(branch_diameter, insertion_angle)
    return cut_energy(a_par, a_perp, knife, coefficients,
                      cap_smoothing=cap_smoothing) / a_par


def cut_excess_work(axis_parallel, axis_perpendicular, knife, coefficients, available_force,
                    *, cap_smoothing: float = 0.0, points: int = EXCESS_POINTS):
    """Work of a cut beyond what the feed gives, ``∫_0^Φ// max(F(p) − F_a, 0) dp`` [J].

    *Dual.* While the cutting force F(p) (:func:`headopt.laws.delimbing.cutting_force`)
    exceeds the force ``F_a`` the rollers have left for it (their push by grip and motor
    less the resistances, :func:`feed_capacity`), the stem slows down: this is the
    kinetic energy the stem must bring to the branch to pass it
    (:func:`momentum_stall_excess`). Trapezoids on ``points`` nodes uniform in the ellipse
    angle θ = arccos(1 − 2p/Φ//) (dense where the section's edges are); against a
    20,001-node trapezoid within 1e-3 of the cut's energy (tests/unit/head).

    Parameters
    ----------
    axis_parallel, axis_perpendicular : array_like
        Φ//, Φ⊥ of the branch sections [m] (numbers or arrays, broadcast together and with
        ``available_force``; one branch, as numbers, with symbols elsewhere).
    knife : KnifeGeometry
    coefficients : CuttingCoefficients
    available_force : array_like or casadi.SX
        F_a [N]; <= 0 gives the whole cut's energy plus ``−F_a·Φ//``.
    cap_smoothing : float
        As :func:`peak_cutting_force` [m].
    points : int
        Quadrature nodes (fixed data).
    """
    theta = np.linspace(0.0, np.pi, int(points))
    if bk.is_symbolic(available_force, *[getattr(knife, f.name) for f in fields(knife)],
                      *[getattr(coefficients, f.name) for f in fields(coefficients)]):
        a_par = float(axis_parallel)
        p = 0.5 * a_par * (1.0 - np.cos(theta))
        f = cutting_force(ca.DM(p), a_par, float(axis_perpendicular), knife, coefficients,
                          cap_smoothing=cap_smoothing)
        g = bk.fmax(f - available_force, 0.0)
        return bk.sum_all(0.5 * (g[1:] + g[:-1]) * ca.DM(np.diff(p)))
    a_par = np.asarray(axis_parallel, dtype=float)[..., None]
    a_perp = np.asarray(axis_perpendicular, dtype=float)[..., None]
    p = 0.5 * a_par * (1.0 - np.cos(theta))
    f = np.asarray(cutting_force(p, a_par, a_perp, _expand(knife), _expand(coefficients),
                                 cap_smoothing=cap_smoothing), dtype=float)
    g = np.maximum(f - np.asarray(available_force, dtype=float)[..., None], 0.0)
    return np.sum(0.5 * (g[..., 1:] + g[..., :-1]) * np.diff(p, axis=-1), axis=-1)


def ramp_kinetic_energy(mass, distance, feed_speed, acceleration):
    """Kinetic energy of a stem fed from rest over ``distance``, ``½ m min(V², 2 a d)`` [J].

    *Dual.* The feed's command rises at ``acceleration`` a [m/s²] (the drive's slew rate,
    or less where the rollers' force limits it) to the feed speed V [m/s]; ``mass`` m is
    what the rollers accelerate [kg] (:func:`carried_mass`), ``distance`` d >= 0 [m].
    """
    return 0.5 * mass * bk.fmin(feed_speed * feed_speed,
                                2.0 * acceleration * bk.fmax(distance, 0.0))


def carried_mass(mass, roller_inertia, radius, rollers, max_feed_force, max_torque):
    """Mass whose kinetic energy carries a cut, the stem's plus the rollers' if they grip [kg].

    *Dual.* Where the motors limit the push (``T_max / r <= F_e,max``) the rollers slow
    down with the stem and give their kinetic energy too, ``n·J/r²``; where the grip
    limits it they slip and keep turning, and only the stem's ``mass`` slows.
    """
    grips = max_torque / radius <= max_feed_force
    return mass + bk.where(grips, rollers * roller_inertia / (radius * radius), 0.0)


def momentum_stall_excess(excess_work, kinetic_energy, energy_scale: float):
    """Normalised momentum stall excess ``(W − E)/E_scale`` [-]; > 0: the attack stalls. *Dual*.

    A branch stops the stem when the work its cut needs beyond the rollers' push
    (:func:`cut_excess_work`) exceeds the kinetic energy the stem brings to it
    (:func:`ramp_kinetic_energy`): the per-branch form of the per-stem stall.
    """
    return (excess_work - kinetic_energy) / energy_scale


def attacks_needed(excess_work, first_energy, reattack_energy) -> np.ndarray:
    """New attacks a branch needs after its first one stalls [-] (numpy).

    Each attack brings its kinetic energy to where the last one stopped (the wood cut
    stays cut), so ``ceil((W − E_1)/E_r)`` after a first attack of energy ``E_1`` and
    re-attacks of ``E_r`` each; 0 where the first passes (``W <= E_1``), ``inf`` where a
    re-attack brings nothing.
    """
    w = np.asarray(excess_work, dtype=float)
    e1 = np.asarray(first_energy, dtype=float)
    er = np.asarray(reattack_energy, dtype=float)
    rest = w - e1
    with np.errstate(divide="ignore", invalid="ignore"):
        n = np.where(er > 0, np.ceil(rest / np.where(er > 0, er, 1.0)), np.inf)
    return np.where(rest <= 0, 0.0, n)


def _one(force, theta):
    return force(theta[..., None])[..., 0]


def _field_shapes(obj):
    return [np.shape(getattr(obj, f.name)) for f in fields(obj)]


def _expand(obj):
    if all(np.ndim(getattr(obj, f.name)) == 0 for f in fields(obj)):
        return obj
    return type(obj)(**{f.name: (np.asarray(getattr(obj, f.name))[..., None]
                                 if np.ndim(getattr(obj, f.name)) else getattr(obj, f.name))
                        for f in fields(obj)})


class AdhesionState(NamedTuple):
    """The clamp state a :class:`AdhesionTable` gives at a load (arrays, SI)."""

    adhesion_coefficient: np.ndarray  #: c_adh [-]
    max_feed_force: np.ndarray  #: F_e,max = c_adh·F_s [N]
    reference_depth: np.ndarray  #: h0 [m]
    body_contact: np.ndarray  #: True where F_s/σ⊥ exceeds the spikes' capacity ΣA_t(hs)


@dataclass(frozen=True, eq=False)
class AdhesionTable:
    """The c_adh table of one roller: the feeding law's clamp state on a grid.

    The grid is trunk diameter ``d`` × normalised load ``q = F_s/σ⊥`` [m²]. The law's
    clamp equilibrium ``F_s = σ⊥·ΣA_t(h0)`` fixes the spike depth h0, ΣA_t and ΣA_f by
    ``q`` alone, and ``c_adh = σ//·ΣA_f(h0)/F_s``; the table holds, on every node, h0
    (``depth``), ΣA_f (``sum_frontal``) and c_adh at its stresses (``values``), all from
    one call of :func:`headopt.laws.feeding.adhesion_coefficient_batch`
    (``on_overload="saturate"``), and per diameter the spikes' capacity ΣA_t(hs)
    (``capacity``, [m²]). Built by :func:`adhesion_table`; a table of one diameter is
    the one-row case.

    Stresses: ``c_adh(d, F; σ⊥', σ//') = (σ//'/σ⊥')/(σ///σ⊥)·c_adh(d, F σ⊥/σ⊥'; σ⊥, σ//)``
    exactly, so :meth:`scaled` turns the table into the one at other stresses without
    evaluating the law (its clamp forces scaled by σ⊥'/σ⊥, its values by the ratio), and
    :meth:`evaluate` / :meth:`state` accept per-sample stresses by the same identity.

    Interpolation rule (c_adh)
        Bilinear in (d, F_s) between the nodes, i.e. in (d, q) at the table's stresses;
        outside the grid: ``d`` clamped to the first or last diameter; below the first
        load the first node's c_adh (one spike tip carrying the load: c_adh is constant
        there); beyond the last load the last node's F_e,max held (``c_adh ∝ 1/F_s``:
        the law's own saturation when the last load is at or beyond the capacity, as
        both builders in the project place it). Measured against the law (the
        reference roller of ``kesla25rh_like``; bounds tested in
        tests/unit/head/test_cadh_table.py): the simulator's table (97 diameters
        0.04–1 m × 96 loads ratio 1.10) on 7 × 7 points inside every cell worst 4.7 %
        relative, 99 % within 0.8 %, 99.9 % within 2.3 %, the worst cases in the cell
        where the spikes bottom out (q at the capacity); the UQ table (one diameter,
        4096 loads uniform to the capacity) worst 5.1e-5 at trunks 0.1–0.8 m for the
        UQ tests' roller, up to 3.5e-4 for the reference roller at a 0.1 m trunk.
        ``F_e,max`` is ``c_adh·F_s`` of that value. The compiled planar loop
        (:func:`headopt.sim.planar.kernel._adhesion`) is the same arithmetic on
        :attr:`diameters`, :attr:`clamp_forces` and :attr:`values`.
    Interpolation rule (h0, :meth:`depth_at`)
        Linear in ln q (h0 grows about as √q until the spikes bottom out), linear in d
        between rows; outside the load range the end node's depth held. On the
        simulator's depth curve (one diameter, 1025 loads ratio 1.0066) below 1 µm of
        depth (0.5 µm measured, at the kink); on the UQ table (uniform loads, coarse in
        ln q at the smallest loads) 2.3 µm (4.2 µm for the reference roller).
    """

    roller: Any
    diameters: np.ndarray
    loads: np.ndarray
    depth: np.ndarray
    sum_frontal: np.ndarray
    capacity: np.ndarray
    clamp_forces: np.ndarray
    values: np.ndarray
    stress_perpendicular: float
    stress_parallel: float

    @property
    def log_loads(self) -> np.ndarray:
        """Ln q of the load nodes (the depth's interpolation coordinate)."""
        arr = self.__dict__.get("_log_loads")
        if arr is None:
            arr = np.log(self.loads)
            object.__setattr__(self, "_log_loads", arr)
        return arr

    def scaled(self, stress_perpendicular: float, stress_parallel: float) -> AdhesionTable:
        """The same roller's table at other wood stresses, without evaluating the law.

        Exact (see the class docstring): the same diameters, loads, depths and ΣA_f;
        the clamp forces scaled by ``σ⊥'/σ⊥`` and c_adh by
        ``(σ//'/σ⊥')/(σ///σ⊥)``.

        Parameters
        ----------
        stress_perpendicular, stress_parallel : float
            σ⊥', σ//' [Pa], finite and > 0.

        Returns
        -------
        AdhesionTable
        """
        sp, sl = float(stress_perpendicular), float(stress_parallel)
        if not (sp > 0 and sl > 0 and math.isfinite(sp) and math.isfinite(sl)):
            raise ValueError(f"adhesion table: stresses must be finite and > 0, got "
                             f"stress_perpendicular={stress_perpendicular!r}, "
                             f"stress_parallel={stress_parallel!r}")
        k = sp / self.stress_perpendicular
        ratio = (sl / sp) / (self.stress_parallel / self.stress_perpendicular)
        return replace(self, clamp_forces=self.clamp_forces * k, values=self.values * ratio,
                       stress_perpendicular=sp, stress_parallel=sl)

    def _rows(self, trunk_diameter):
        """Bracketing rows ``i``, ``i1`` and the weight ``u`` of ``i1`` (d clamped)."""
        grid = self.diameters
        if len(grid) == 1:
            i = np.zeros(np.shape(trunk_diameter), dtype=np.intp)
            return i, i, 0.0
        # np.minimum(np.maximum(...)): np.clip's arithmetic without its wrapper's cost
        d = np.minimum(np.maximum(np.asarray(trunk_diameter, dtype=float), grid[0]), grid[-1])
        i = np.minimum(np.maximum(np.searchsorted(grid, d, side="right") - 1, 0), len(grid) - 2)
        return i, i + 1, (d - grid[i]) / (grid[i + 1] - grid[i])

    def evaluate(self, trunk_diameter, clamp_force, stress_perpendicular=None,
                 stress_parallel=None) -> np.ndarray:
        """c_adh [-] by the table's interpolation rule (arrays broadcast).

        Parameters
        ----------
        trunk_diameter : array_like
            Local trunk diameter [m].
        clamp_force : array_like
            Clamp force F_s [N], > 0.
        stress_perpendicular, stress_parallel : array_like, optional
            σ⊥, σ// [Pa] per sample; both or neither (default: the table's own, the
            simulator's case).
        """
        f_in = np.asarray(clamp_force, dtype=float)
        ratio = None
        if (stress_perpendicular is None) != (stress_parallel is None):
            raise ValueError("adhesion table: give both stress_perpendicular and "
                             "stress_parallel, or neither")
        if stress_perpendicular is not None:
            bk.require_positive("stress_perpendicular", stress_perpendicular)
            bk.require_positive("stress_parallel", stress_parallel)
            sp = np.asarray(stress_perpendicular, dtype=float)
            sl = np.asarray(stress_parallel, dtype=float)
            f_in = f_in * (self.stress_perpendicular / sp)
            ratio = (sl / sp) / (self.stress_parallel / self.stress_perpendicular)
        f_in, d_in = np.broadcast_arrays(f_in, np.asarray(trunk_diameter, dtype=float))
        out = self._at_rows(self._rows(d_in), f_in)
        return out if ratio is None else out * ratio

    def _row_starts(self, rows):
        """The rows ``(i, i1, u)`` of :meth:`_rows` as :meth:`_at_rows` reads them.

        The flat table's offsets of rows ``i`` and ``i1``, the weights ``1 - u`` and ``u``.
        """
        i, i1, u = rows
        n_f = self.values.shape[1]
        return i * n_f, i1 * n_f, 1 - u, u

    def _at_rows(self, rows, f_in):
        """c_adh on the rows of :meth:`_rows` at clamp forces ``f_in``.

        ``rows``: ``(i, i1, u)``, or their :meth:`_row_starts`.
        """
        if len(rows) == 3:
            rows = self._row_starts(rows)
        start, start1, a, u = rows
        grid = self.clamp_forces
        f = np.minimum(np.maximum(f_in, grid[0]), grid[-1])
        j = np.minimum(np.maximum(np.searchsorted(grid, f, side="right") - 1, 0), len(grid) - 2)
        g0 = grid[j]
        v = (f - g0) / (grid[j + 1] - g0)
        # c[i, j] ... read from the flat table (the same nodes at a fraction of the cost)
        flat = self.values.reshape(-1)
        k, k1 = start + j, start1 + j
        w = 1 - v
        out = a * w * flat[k] + u * w * flat[k1] + a * v * flat[k + 1] + u * v * flat[k1 + 1]
        beyond = f_in > grid[-1]
        if np.any(beyond):
            out = np.where(beyond, out * (grid[-1] / np.where(beyond, f_in, 1.0)), out)
        return out

    def __call__(self, trunk_diameter: float, clamp_force: float) -> float:
        """c_adh [-] at a trunk diameter [m] and clamp force [N] (:meth:`evaluate`)."""
        return float(self.evaluate(trunk_diameter, clamp_force))

    def depth_at(self, clamp_force, stress_perpendicular, trunk_diameter=None) -> np.ndarray:
        """Spike depth h0 [m] at a clamp force [N] and σ⊥ [Pa] (linear in ln q).

        ``trunk_diameter`` may be omitted for a one-row table.
        """
        x = np.log(np.asarray(clamp_force, dtype=float) / stress_perpendicular)
        if len(self.diameters) == 1:
            return np.interp(x, self.log_loads, self.depth[0])
        if trunk_diameter is None:
            raise ValueError("adhesion table: depth_at needs trunk_diameter for a table of "
                             f"{len(self.diameters)} diameters")
        x, d = np.broadcast_arrays(x, np.asarray(trunk_diameter, dtype=float))
        rows = np.stack([np.interp(x, self.log_loads, row) for row in self.depth])
        i, i1, u = self._rows(d)
        return (1 - u) * np.take_along_axis(rows, i[None], 0)[0] \
            + u * np.take_along_axis(rows, i1[None], 0)[0]

    def state(self, trunk_diameter, clamp_force, stress_perpendicular,
              stress_parallel) -> AdhesionState:
        """c_adh, F_e,max, h0 and the overload flag at per-sample loads and stresses.

        c_adh by :meth:`evaluate`, h0 by :meth:`depth_at`; ``body_contact`` where
        ``F_s/σ⊥`` exceeds the capacity ΣA_t(hs) (linear in d between rows).
        """
        bk.require_positive("clamp_force", clamp_force)
        fs = np.asarray(clamp_force, dtype=float)
        c = self.evaluate(trunk_diameter, fs, stress_perpendicular, stress_parallel)
        depth = self.depth_at(fs, stress_perpendicular, trunk_diameter)
        i, i1, u = self._rows(np.asarray(trunk_diameter, dtype=float))
        capacity = (1 - u) * self.capacity[i] + u * self.capacity[i1]
        over = fs / np.asarray(stress_perpendicular, dtype=float) > capacity
        return AdhesionState(c, c * fs, depth, over)


def adhesion_table(roller, diameters, loads, *, reference_stress: float = 1e6
                   ) -> AdhesionTable:
    """Solve the clamp equilibrium of ``roller`` on a grid, once: its :class:`AdhesionTable`.

    Parameters
    ----------
    roller : RollerGeometry
        The roller.
    diameters : float or array_like
        Increasing trunk diameters of the grid [m] (a float: the one-row table).
    loads : array_like
        Increasing normalised loads q = F_s/σ⊥ of the grid [m²], > 0.
    reference_stress : float
        σ⊥ = σ// at which the law is solved [Pa]; the table is at these stresses
        (:meth:`AdhesionTable.scaled` moves it, exactly).

    Returns
    -------
    AdhesionTable
    """
    d = np.atleast_1d(np.asarray(diameters, dtype=float))
    q = np.asarray(loads, dtype=float)
    for name, grid in (("diameters", d), ("loads", q)):
        if grid.ndim != 1 or grid.size < (1 if name == "diameters" else 2):
            raise ValueError(f"adhesion table: {name} must be a 1-D grid "
                             f"({'one or more' if name == 'diameters' else 'two or more'} "
                             f"values), got shape {grid.shape}")
        if not (np.all(np.isfinite(grid)) and np.all(grid > 0) and np.all(np.diff(grid) > 0)):
            raise ValueError(f"adhesion table: {name} must be finite, > 0 and increasing")
    s = float(reference_stress)
    f = q * s
    dd, ff = np.meshgrid(d, f, indexing="ij")
    batch = adhesion_coefficient_batch(ff.ravel(), dd.ravel(), roller, s, s,
                                       on_overload="saturate")
    c = np.asarray(batch.adhesion_coefficient, dtype=float).reshape(dd.shape)
    if not np.all(np.isfinite(c)):
        raise ValueError("adhesion table: the feeding law returned non-finite c_adh on the "
                         f"grid d in [{d.min()}, {d.max()}] m, F in [{f.min()}, {f.max()}] N")
    capacity = np.asarray(batch.capacity, dtype=float).reshape(dd.shape)[:, 0] / s
    return AdhesionTable(
        roller=roller, diameters=d, loads=q,
        depth=np.asarray(batch.reference_depth, dtype=float).reshape(dd.shape),
        sum_frontal=np.asarray(batch.sum_frontal_area, dtype=float).reshape(dd.shape),
        capacity=capacity, clamp_forces=f, values=c, stress_perpendicular=s,
        stress_parallel=s)
