"""The planar model's per-arm output measures and the flags its detectors read.

From the records of the output samples (:class:`headopt.sim.planar.books.SampleRecords`)
and the online columns the compiled loop wrote, for all samples at once and with no
state carried between calls:

* each arm's clamp (normal contact force) and rotation relative to its parent;
* each roller's torque (the motor impulse's magnitude, signed by the roller's angular
  momentum balance), power, slip speed (the roller's surface speed against the trunk's
  at the contact, along the trunk's axis; with the grip law its sliding speed, that less
  the stick spring's elastic rate), traction and speed;
* the flags of the detectors (:mod:`headopt.sim.core.detectors`): a roller slipping (slip and
  command above the slip tolerance), an arm closing over centre (the tangential load's
  moment about its pivot closes it and has driven its normal force above ``lock_factor``
  × the cylinder's own clamp), a knife biting (the edge on the stem faces a surface that
  rises, over the look-ahead and relative to the edge's path, above its clearance angle).

This room imports NumPy, :mod:`headopt.sim.core.scene` (the cylinder's static clamp) and the
outline interpolation of :mod:`headopt.sim.planar.kernel`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from headopt.head.linkage import static_clamps
from headopt.sim.planar import kernel as K
from headopt.sim.planar.books import SampleRecords

__all__ = ["ArmView", "MeasureSettings", "ArmMeasures", "measure_arms"]


#: An arm within this angle of its opening stop is on the stop (Chipmunk's limit joint
#: lets it pass the limit by ~1e-4 rad under load) [rad].
_STOP_TOLERANCE = 1e-3


class ArmView(NamedTuple):
    """What the measures need of an arm (rows are the arm's rows in the body records)."""

    name: str
    kind: str
    side: float
    component: str
    order: int
    arm: object  #: the head's :class:`~headopt.head.model.Arm` (for its static clamp)
    body: int  #: the arm's row
    contact: int  #: the row of the body in contact: its roller, or the arm
    parent: int  #: the parent's row; -1 for the static frame
    pivot_world: tuple | None  #: the pivot in the world (on the static frame), else None
    pivot_parent: tuple  #: the pivot in the parent's frame
    tip: tuple  #: the tip (the knife edge) in the arm's frame
    open_sign: float
    lock_floor: float  #: normal force below which no pose is over centre [N]
    column: int  #: a knife's force column in the online samples
    motor: int  #: a roller's index among the motors; -1 for a knife


class MeasureSettings(NamedTuple):
    """The run's constants the measures use (SI units)."""

    dt: float
    roller_inertia: float
    roller_radius: float
    knife_friction: float
    slip_tolerance: float
    lock_factor: float
    bite_gap: float
    bite_lookahead: float
    clearance: dict  #: knife component -> clearance angle [rad]
    trunk_length: float
    edge_radius: float


class ArmMeasures(NamedTuple):
    """The per-arm columns and the detectors' flags, per sample."""

    columns: dict  #: column name -> per-sample values (the per-arm time series)
    total_power: np.ndarray  #: [W]
    slipping_any: np.ndarray  #: any roller slipping
    slipping: dict  #: roller name -> per-sample flag
    slip: dict  #: roller name -> slip speed [m/s]
    closing: dict  #: arm name -> per-sample flag
    normal: dict  #: arm name -> normal force [N]
    biting: dict  #: knife name -> per-sample flag


class _Contact(NamedTuple):
    has: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    normal: np.ndarray
    traction: np.ndarray
    jx: np.ndarray
    jy: np.ndarray


def _contact(sums: np.ndarray, order: int, dt: float) -> _Contact:
    """An arm's contact over each sample's step: mean point, normal and tangential force."""
    jn, jt, mx, my, cnt, jx, jy = (sums[q][:, order] for q in range(7))
    has = cnt > 0
    cnt1 = np.where(has, cnt, 1.0)
    cx = np.where(has, mx / cnt1, np.nan)
    cy = np.where(has, my / cnt1, np.nan)
    return _Contact(has, cx, cy, jn / dt, jt / dt, jx, jy)


def _roller(a: ArmView, rec: SampleRecords, c: _Contact, trunk: int, rvx, rvy,
            v_cmd, ms: MeasureSettings):
    """A roller's torque, power, slip speed and speed; its slipping flag."""
    st1, st0, cog1 = rec.after, rec.before, rec.cog_after
    n_s = st1.shape[0]
    dt = ms.dt
    ir = a.contact
    cr = st1[:, ir, 1:3]
    jang = np.where(c.has, (c.cx - cr[:, 0]) * c.jy - (c.cy - cr[:, 1]) * c.jx, 0.0)
    w_now, w_before = st1[:, ir, 5], st0[:, ir, 5]
    tau = ms.roller_inertia * (w_now - w_before) / dt - jang / dt
    # the torque's sign: that of the last step where the balance shows it (1 before any)
    known = np.abs(tau) > 1e-9
    pick = np.maximum.accumulate(np.where(known, np.arange(n_s), -1))
    sign = np.where(tau > 0, 1.0, -1.0)
    tq = np.where(pick >= 0, sign[np.maximum(pick, 0)], 1.0)
    jm = rec.motor_impulse[:, a.motor] / dt
    arm_w = st1[:, a.body, 5]
    power = jm * tq * (w_now - arm_w)
    # slip: the roller's surface speed against the trunk's at the contact
    ctx, cty = cog1[:, trunk, 0], cog1[:, trunk, 1]
    vrx = st1[:, ir, 3] - w_now * (c.cy - cr[:, 1])
    vry = st1[:, ir, 4] + w_now * (c.cx - cr[:, 0])
    w_t = st1[:, trunk, 5]
    vtx = st1[:, trunk, 3] - w_t * (c.cy - cty)
    vty = st1[:, trunk, 4] + w_t * (c.cx - ctx)
    slip = np.where(c.has, (vrx - vtx) * rvx + (vry - vty) * rvy, 0.0)
    sliding = rec.sliding[:, a.motor]
    if sliding.size and np.isfinite(sliding).all():
        # the grip law: slip is the contact's sliding, not the stick spring's elastic
        # travel (the spikes' deflection and the wood's crushing ahead of them)
        slip = np.where(c.has, sliding, 0.0)
    tol = ms.slip_tolerance
    slipping = (np.abs(slip) > tol) & (np.abs(v_cmd) > tol)
    columns = {f"torque_{a.name}_Nm": jm * tq * a.side, f"power_{a.name}_kW": power / 1e3,
               f"slip_{a.name}_m_s": slip, f"traction_{a.name}_N": c.traction,
               f"omega_{a.name}_rad_s": w_now * a.side}
    return columns, power, slip, slipping


def _over_centre(a: ArmView, rec: SampleRecords, c: _Contact, rel, tang, rvx, rvy,
                 ms: MeasureSettings) -> np.ndarray:
    """Whether the arm is closing over centre at each sample.

    The tangential load's moment about the pivot closes the arm and has driven its
    normal force above lock_factor x the cylinder's own clamp. An arm on its opening
    stop is not over centre: there the stop, not the closing moment, reacts the normal
    force (a trunk pushed sideways onto a fully opened arm, e.g. by the opposite arm
    locking; seen with the compliant grip law).
    """
    st1 = rec.after
    test = c.has & (c.normal > a.lock_floor)
    test &= a.open_sign * rel < a.arm.open_limit - _STOP_TOLERANCE
    closing = np.zeros(st1.shape[0], dtype=bool)
    if not test.any():
        return closing
    if a.pivot_world is not None:
        px, py = a.pivot_world
    else:
        pa, pt = a.parent, a.pivot_parent
        tp = st1[:, pa, 0]
        px = st1[:, pa, 1] + np.cos(tp) * pt[0] - np.sin(tp) * pt[1]
        py = st1[:, pa, 2] + np.sin(tp) * pt[0] + np.cos(tp) * pt[1]
    moment = ((c.cx - px) * tang * rvy - (c.cy - py) * tang * rvx) * a.open_sign
    test &= moment < 0.0
    if test.any():
        own = static_clamps(a.arm, np.where(test, rel, 0.0),
                            ms.roller_radius if a.kind == "roller" else 0.0)
        closing = test & (c.normal > ms.lock_factor * np.maximum(own, 1.0))
    return closing


def _biting(a: ArmView, rec: SampleRecords, c: _Contact, trunk: int, th_a, th_t, rvx, rvy,
            outline, ms: MeasureSettings) -> np.ndarray:
    """Whether the knife edge on the stem faces a surface steeper than its clearance.

    ``outline(s)``: the outline's offset and radius at trunk stations ``s``.
    """
    st1 = rec.after
    c_a, s_a = np.cos(th_a), np.sin(th_a)
    ex = st1[:, a.body, 1] + c_a * a.tip[0] - s_a * a.tip[1]
    ey = st1[:, a.body, 2] + s_a * a.tip[0] + c_a * a.tip[1]
    dx, dy = ex - st1[:, trunk, 1], ey - st1[:, trunk, 2]
    lx, ly = rvx * dx + rvy * dy, -rvy * dx + rvx * dy
    s = -lx
    off, r = outline(s)
    gap = a.side * (ly - off) - r - ms.edge_radius
    near = (gap < ms.bite_gap) & (c.normal > 1.0)
    if not near.any():
        return np.zeros(st1.shape[0], dtype=bool)
    la = ms.bite_lookahead
    off2, r2 = outline(np.minimum(s + la, ms.trunk_length))
    rise = a.side * (off2 - off) + (r2 - r)
    slope = rise / la + a.side * np.tan(th_t)
    return near & (np.arctan(slope) > ms.clearance[a.component])


def measure_arms(rec: SampleRecords, online: np.ndarray, arms: list[ArmView], trunk: int,
                 outline, ms: MeasureSettings) -> ArmMeasures:
    """The per-arm columns and the detectors' flags of every sample.

    ``online`` (samples x online columns): the compiled loop's samples (time, feed
    position, axial speed, command, ...); ``trunk``: the trunk's row in the records.
    A run that blows up may leave non-finite states in its last samples: numpy's
    warnings are silenced (the run is reported as failed).
    """
    with np.errstate(all="ignore"):
        return _measure_arms(rec, online, arms, trunk, outline, ms)


def _measure_arms(rec, online, arms, trunk, outline, ms) -> ArmMeasures:
    st1 = rec.after
    n_s = st1.shape[0]
    v_ax, v_cmd = online[:, 2], online[:, 3]
    th_t = st1[:, trunk, 0]
    rvx, rvy = np.cos(th_t), np.sin(th_t)
    dirn = np.where(v_ax >= 0, 1.0, -1.0)
    out = ArmMeasures({}, np.zeros(n_s), np.zeros(n_s, dtype=bool), {}, {}, {}, {}, {})
    total = out.total_power
    slipping_any = out.slipping_any
    for a in arms:
        c = _contact(rec.sums, a.order, ms.dt)
        th_a = st1[:, a.body, 0]
        rel = th_a - (st1[:, a.parent, 0] if a.parent >= 0 else 0.0)
        out.columns[f"clamp_{a.name}_N"] = c.normal
        out.columns[f"angle_{a.name}_rad"] = rel
        if a.kind == "roller":
            cols, power, slip, slipping = _roller(a, rec, c, trunk, rvx, rvy, v_cmd, ms)
            out.columns.update(cols)
            total = total + power
            slipping_any |= slipping
            out.slipping[a.name], out.slip[a.name] = slipping, slip
            tang = -c.traction * dirn
        else:
            tang = (ms.knife_friction * c.normal + online[:, a.column]) * dirn
        out.closing[a.name] = _over_centre(a, rec, c, rel, tang, rvx, rvy, ms)
        out.normal[a.name] = c.normal
        if a.kind != "roller":
            out.biting[a.name] = _biting(a, rec, c, trunk, th_a, th_t, rvx, rvy, outline, ms)
    return out._replace(total_power=total)


def outline_lookup(s0: float, h: float, offset: np.ndarray, radius: np.ndarray):
    """The outline's offset and radius at an array of trunk stations.

    NaN where a station is not finite; the compiled loop's arithmetic.
    """
    def lookup(s):
        return K.geom_many(np.ascontiguousarray(s, dtype=np.float64), s0, h, offset, radius)
    return lookup
