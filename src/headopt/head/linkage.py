"""The arms' linkage: poses about their pivots and the quasi-static clamp of a cylinder.

An arm turns about its pivot; its clamp cylinder (pressure × area) pulls between a frame
anchor and an anchor on the arm. These functions give the rotation that puts an arm's tip
at a height, and the normal force its tip presses on the stem with in a pose, one arm at
a time or many at once (:func:`stack_arms`). The simulator's scene and models and the
optimiser's designed heads use them.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from headopt.head.model import Arm

__all__ = ["rotate_about", "arm_angle_for_tip_y", "arm_angles_for_tip_y", "stack_arms",
           "static_clamps", "opening_sign", "static_clamp", "static_cut_holds",
           "static_traction_gains", "static_clamps_and_gains"]


def rotate_about(point, centre, angle: float) -> tuple[float, float]:
    """Rotate ``point`` about ``centre`` by ``angle`` [rad] (planar)."""
    c, s = math.cos(angle), math.sin(angle)
    dx, dy = point[0] - centre[0], point[1] - centre[1]
    return (centre[0] + c * dx - s * dy, centre[1] + s * dx + c * dy)


def arm_angle_for_tip_y(arm: Arm, y_target: float) -> float | None:
    """Rotation of an arm about its pivot that puts its tip at height ``y_target`` [m].

    Returns the root closest to the reference pose, or None if out of reach.
    """
    dx, dy = arm.tip[0] - arm.pivot[0], arm.tip[1] - arm.pivot[1]
    rho = math.hypot(dx, dy)
    q = (y_target - arm.pivot[1]) / rho
    if abs(q) > 1.0:
        return None
    phi0 = math.atan2(dy, dx)
    cands = []
    for base in (math.asin(q), math.pi - math.asin(q)):
        t = base - phi0
        t = (t + math.pi) % (2 * math.pi) - math.pi
        cands.append(t)
    return min(cands, key=abs)


def arm_angles_for_tip_y(arm: Arm, y_target: np.ndarray) -> np.ndarray:
    """Vectorised :func:`arm_angle_for_tip_y` (NaN where out of reach) [rad].

    The arm's coordinates may be arrays too (e.g. one column per arm of a head, as
    :func:`stack_arms` makes), broadcast against ``y_target``.
    """
    dx, dy = arm.tip[0] - arm.pivot[0], arm.tip[1] - arm.pivot[1]
    rho = np.hypot(dx, dy)
    q = (np.asarray(y_target, dtype=float) - arm.pivot[1]) / rho
    ok = np.abs(q) <= 1.0
    a = np.arcsin(np.clip(q, -1.0, 1.0))
    phi0 = np.arctan2(dy, dx)
    t1 = (a - phi0 + np.pi) % (2 * np.pi) - np.pi
    t2 = (np.pi - a - phi0 + np.pi) % (2 * np.pi) - np.pi
    t = np.where(np.abs(t1) <= np.abs(t2), t1, t2)
    return np.where(ok, t, np.nan)


def stack_arms(arms) -> SimpleNamespace:
    """The linkage coordinates of many arms as columns (shape ``(n_arms, 1)``).

    The result has the attributes :func:`arm_angles_for_tip_y` and
    :func:`static_clamps` read (``pivot``, ``tip``, ``side``, ``cylinder.frame_anchor``,
    ``cylinder.arm_anchor``, ``cylinder.force``), so one call of each evaluates every
    arm of a head over a grid of stations at once.

    Parameters
    ----------
    arms : sequence of Arm

    Returns
    -------
    types.SimpleNamespace
    """
    def col(values):
        return np.asarray(values, dtype=float).reshape(-1, 1)

    cyls = [a.cylinder for a in arms]
    return SimpleNamespace(
        pivot=(col([a.pivot[0] for a in arms]), col([a.pivot[1] for a in arms])),
        tip=(col([a.tip[0] for a in arms]), col([a.tip[1] for a in arms])),
        side=col([a.side for a in arms]),
        cylinder=SimpleNamespace(
            frame_anchor=(col([c.frame_anchor[0] for c in cyls]),
                          col([c.frame_anchor[1] for c in cyls])),
            arm_anchor=(col([c.arm_anchor[0] for c in cyls]),
                        col([c.arm_anchor[1] for c in cyls])),
            force=col([c.force for c in cyls])))


def _cylinder_moment(arm: Arm, c, s):
    """The cylinder's moment about the pivot at a pose of cosine ``c``, sine ``s`` [N m].

    Also the tip's offsets from the pivot in that pose (x, y) [m].
    """
    cyl = arm.cylinder
    px, py = arm.pivot
    ax, ay = cyl.arm_anchor[0] - px, cyl.arm_anchor[1] - py
    bx, by = px + c * ax - s * ay, py + s * ax + c * ay
    dx, dy = bx - cyl.frame_anchor[0], by - cyl.frame_anchor[1]
    length = np.hypot(dx, dy)
    fx, fy = cyl.force * dx / length, cyl.force * dy / length
    m_cyl = (bx - px) * fy - (by - py) * fx
    tx, ty = arm.tip[0] - px, arm.tip[1] - py
    return m_cyl, c * tx - s * ty, s * tx + c * ty


def static_clamps(arm: Arm, angles: np.ndarray, roller_radius: float = 0.0) -> np.ndarray:
    """Vectorised :func:`static_clamp` over arm rotations [N].

    The arm's coordinates may be arrays broadcast against ``angles``, as for
    :func:`arm_angles_for_tip_y`.
    """
    ang = np.asarray(angles, dtype=float)
    m_cyl, cx, _ = _cylinder_moment(arm, np.cos(ang), np.sin(ang))
    return _clamp_of(arm, m_cyl, cx)


def _clamp_of(arm: Arm, m_cyl, cx):
    """The tip's normal force from the cylinder's moment and the tip's x offset [N]."""
    return -m_cyl / (cx * arm.side)


def _gain_of(arm: Arm, cx, ty, roller_radius):
    """dN/dT from the tip's offsets and the contact radius (:func:`static_traction_gains`)."""
    return -(ty - arm.side * roller_radius) / (cx * arm.side)


def static_clamps_and_gains(arm: Arm, angles: np.ndarray, roller_radius: float = 0.0
                            ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`static_clamps` and :func:`static_traction_gains` at once [N], [-].

    One moment balance at the poses for both (the reduced model's arm tables read both at
    every station).
    """
    ang = np.asarray(angles, dtype=float)
    m_cyl, cx, ty = _cylinder_moment(arm, np.cos(ang), np.sin(ang))
    return _clamp_of(arm, m_cyl, cx), _gain_of(arm, cx, ty, roller_radius)


def static_cut_holds(arm: Arm, angles: np.ndarray) -> np.ndarray:
    """The cutting force a knife arm holds on the stem at its poses, by moment balance [N].

    A cutting force F along the trunk's axis (+x, the sense the trunk feeds in) at the
    edge has the moment -F·y_t about the pivot, y_t the edge's offset from the pivot
    across the axis in the pose; the clamp cylinder's moment M_cyl closes the arm, and the
    stem's reaction on the edge, N = -(M_cyl - F·y_t) / (x_t·side), falls to 0 at
    F_hold = M_cyl / y_t: a larger force opens the arm off the stem (the quasi-static
    criterion; the planar model's arm dynamics open it by the same moments). Infinite
    where the cutting force's moment closes the arm (F_hold <= 0 with the cylinder
    closing it) and 0 where the cylinder does not close it. Vectorised like
    :func:`static_clamps`.

    Parameters
    ----------
    arm : Arm
        The knife arm (its coordinates may be arrays, as :func:`stack_arms` makes).
    angles : array_like
        Rotations of the arm from its reference pose [rad].

    Returns
    -------
    ndarray
        F_hold [N].
    """
    ang = np.asarray(angles, dtype=float)
    m_cyl, cx, ty = _cylinder_moment(arm, np.cos(ang), np.sin(ang))
    closing = -m_cyl / (cx * arm.side) > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        hold = np.where(ty != 0.0, m_cyl / np.where(ty != 0.0, ty, 1.0), np.inf)
    return np.where(closing, np.where(hold > 0.0, hold, np.inf), 0.0)


def static_traction_gains(arm: Arm, angles: np.ndarray, roller_radius: float = 0.0
                          ) -> np.ndarray:
    """How much a roller arm's clamp grows with its traction, by moment balance [-].

    The trunk's reaction on a roller driving it in +x (the sense it feeds in) is -T along
    the axis at the contact, the roller's radius from its axis towards the trunk; its
    moment about the arm's pivot, -T·y_c (y_c the contact's offset from the pivot across
    the axis), adds to the cylinder's, and the stem's normal reaction balances both:
    N = N_static + k·T with k = -y_c / (x_t·side) (x_t the tip's offset along the
    axis). k > 0: the traction closes the arm (it self-energises while pulling and eases
    while pushing back). Vectorised like :func:`static_clamps`.

    Parameters
    ----------
    arm : Arm
        The roller arm (its coordinates may be arrays, as :func:`stack_arms` makes).
    angles : array_like
        Rotations of the arm from its reference pose [rad].
    roller_radius : float or ndarray
        Contact radius of the roller [m].

    Returns
    -------
    ndarray
        dN/dT [-].
    """
    ang = np.asarray(angles, dtype=float)
    _, cx, ty = _cylinder_moment(arm, np.cos(ang), np.sin(ang))
    return _gain_of(arm, cx, ty, roller_radius)


def opening_sign(arm: Arm) -> float:
    """+1 if a positive (counter-clockwise) rotation opens the arm, else -1."""
    dx = arm.tip[0] - arm.pivot[0]
    return 1.0 if arm.side * dx > 0 else -1.0


def static_clamp(arm: Arm, angle: float, roller_radius: float = 0.0) -> float:
    """Quasi-static normal force of an arm tip on the stem at a pose [N].

    The cylinder force (pressure × area along the line between its anchors) gives a
    moment about the pivot; the stem's reaction, normal to the trunk axis at the contact
    point, balances it.

    Parameters
    ----------
    arm : Arm
        The arm.
    angle : float
        Rotation of the arm from its reference pose [rad].
    roller_radius : float
        Contact radius of the roller for a roller arm [m] (the contact lies that far
        from the axis towards the trunk); 0 for a knife.

    Returns
    -------
    float
        Normal force [N] (> 0 when the cylinder closes the arm).
    """
    cyl = arm.cylinder
    a = cyl.frame_anchor
    b = rotate_about(cyl.arm_anchor, arm.pivot, angle)
    dx, dy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dx, dy)
    fx, fy = cyl.force * dx / length, cyl.force * dy / length
    rx, ry = b[0] - arm.pivot[0], b[1] - arm.pivot[1]
    m_cyl = rx * fy - ry * fx
    tip = rotate_about(arm.tip, arm.pivot, angle)
    cx = tip[0] - arm.pivot[0]
    # reaction (0, side * N) at the contact point: moment cx * side * N
    return -m_cyl / (cx * arm.side)
