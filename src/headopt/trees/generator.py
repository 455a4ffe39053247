"""Weber & Penn (1995) stem growth, vectorised level by level, with trunk flexuosity.

All stems of one level grow together: one numpy row per stem, the profile curve built
point by point (point N+1 from point N and the stem's frame, rotated by the curve rule
of each segment). Segment splits add rows (clones) as they happen; the split schedule
needs no random draw, so the segments between two splits are grown in one batch (their
angle draws taken at once, the frame carried segment to segment, the nodes summed in
the same order as point by point: the same numbers, bit for bit, as one segment at a
time; ``tests/unit/trees/test_regression.py`` pins them). The trunk is built
with ``sub`` points per segment (the segment's turn spread over them) so its
centreline is smooth enough for the sweep metric; the flexuosity displacement is then
added, the trunk optionally rescaled into a sweep class, and only then are the
branches placed on it.

Not generated: leaves and pruning (their parameters are read and validated only).
Simplifications, stated: clones spread evenly around the stem axis (``360/(n+1)``
apart plus ±20° noise) rather than by the paper's spread formula; stems that form a
helix (negative ``nCurveV``) do not split; the tree scale ``Scale + U(ScaleV)`` is kept
above ``0.05 * Scale``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from headopt.errors import InputError
from headopt.trees import rules
from headopt.trees.distributions import TruncatedLognormal
from headopt.trees.flexuosity import (
    Flexuosity,
    draw_sweep_target,
    flexuosity_displacement,
    sweep_cm_per_m,
)
from headopt.trees.parameters import WeberPennParameters

__all__ = ["StemLevel", "GrownTree", "grow_tree", "TRUNK_POINTS"]

TRUNK_POINTS = 160  # about this many centreline points on the trunk
MAX_CLONES = 3  # clones per split, at most
TOP_DIAMETER_M = 0.07  # sweep is measured on the trunk down to this diameter [m]


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.sqrt((v * v).sum(axis=-1, keepdims=True))  # numpy.linalg.norm's own sum
    return v / np.where(n > 0, n, 1.0)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise ``a x b`` of (m, 3) arrays, the products and differences of numpy.cross."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    out = np.empty((a.shape[0], 3))
    out[:, 0] = a1 * b2 - a2 * b1
    out[:, 1] = a2 * b0 - a0 * b2
    out[:, 2] = a0 * b1 - a1 * b0
    return out


def _clip(v, low, high):
    """``numpy.clip`` (the same values) without its call overhead."""
    return np.minimum(np.maximum(v, low), high)


def _rotate_about_x(x, y, z, angle):
    """Turn frames about their own x axis by ``angle`` [rad] (z toward +y)."""
    c = np.cos(angle)[:, None]
    s = np.sin(angle)[:, None]
    return x, c * y - s * z, c * z + s * y


def _rotate_about_z(x, y, z, angle):
    c = np.cos(angle)[:, None]
    s = np.sin(angle)[:, None]
    return c * x + s * y, c * y - s * x, z


@dataclass
class StemLevel:
    """All stems of one level, one row each (SI units).

    Attributes
    ----------
    points : (m, K, 3) array
        Centreline nodes [m]; nodes before ``first`` are shared with the parent stem.
    radius : (m, K) array
        Radius at each node (without lobes) [m].
    first : (m,) int array
        Index of the stem's own base node (0, or the split node of a clone).
    length, base_radius, length_max : (m,) arrays
        Weber-Penn length [m], base radius [m] and ``nLength + U(nLengthV)`` [-].
    parent : (m,) int array
        Global id of the parent stem (-1 for the trunk).
    offset : (m,) array
        Nominal Weber-Penn offset of the base along the parent [m].
    clone_of : (m,) int array
        Row this stem was split from (-1 if none).
    xaxis : (m, S, 3) array
        Frame x axis of each segment (for the children's frames).
    sub : int
        Nodes per segment.
    """

    level: int
    points: np.ndarray
    radius: np.ndarray
    first: np.ndarray
    length: np.ndarray
    base_radius: np.ndarray
    length_max: np.ndarray
    parent: np.ndarray
    offset: np.ndarray
    clone_of: np.ndarray
    xaxis: np.ndarray
    sub: int
    segments: int
    id0: int = 0
    base_dir: np.ndarray | None = None

    @property
    def count(self) -> int:
        """Number of stems."""
        return int(self.points.shape[0])


@dataclass
class GrownTree:
    """Result of :func:`grow_tree`, the raw material of :class:`headopt.trees.Tree`."""

    params: WeberPennParameters
    levels: list[StemLevel]
    scale_tree: float
    base_length: float
    sweep_cm_per_m: float
    sweep_section_m: float
    sweep_target: float | None
    flexuosity: Flexuosity | None
    notes: list[str] = field(default_factory=list)


def _uniform(rng: np.random.Generator, spread, size=None) -> np.ndarray:
    """``U(spread)``: uniform in [-spread, spread]."""
    return np.asarray(spread) * rng.uniform(-1.0, 1.0, size)


def _grow_level(params: WeberPennParameters, level: int, p0, x0, z0, length, base_radius,
                rng: np.random.Generator, *, sub: int = 1, fork_segment: int = -1):
    """Grow every stem of a level from its base frame; returns arrays (clones appended)."""
    S = int(params.level(level, "CurveRes"))
    curve = params.level(level, "Curve")
    curve_back = params.level(level, "CurveBack")
    curve_v = params.level(level, "CurveV")
    base_splits = int(params["0BaseSplits"]) if level == 0 else 0
    attraction = params["AttractionUp"] if level >= 2 else 0.0
    m = p0.shape[0]
    K = S * sub + 1
    x = _unit(x0.astype(float))
    z = _unit(z0.astype(float))
    y = _cross(z, x)
    if curve_v < 0:  # helix: no curve rule, no splits
        return _helix_level(p0, x, y, z, length, S, K, curve_v)
    stems = _LevelStems(x, y, z, np.zeros((m, K, 3)), np.zeros((m, S, 3)),
                        np.zeros(m, dtype=int), np.full(m, -1, dtype=int), np.arange(m),
                        z.copy())
    stems.pts[:, 0] = p0
    det = np.deg2rad(rules.segment_curve_angles(curve, curve_back, S))
    seg_len = length / S
    splits = _Splits(_clone_schedule(S, level, base_splits, params.level(level, "SegSplits")),
                     S, level, fork_segment, params.level(level, "SplitAngle"),
                     params.level(level, "SplitAngleV"), sub, rng)
    if attraction != 0.0:
        _grow_attracted(stems, splits, det, seg_len, S, sub, curve_v, attraction, rng)
    else:
        _grow_in_runs(stems, splits, det, seg_len, S, sub, curve_v, rng)
    return (stems.pts, stems.xseg, stems.first, stems.clone_of, stems.src, stems.base_dir)


@dataclass
class _LevelStems:
    """The growing stems of one level, one row per stem (clones appended as they split).

    ``x, y, z``: each stem's current frame; ``pts`` (stems x nodes x 3) its nodes;
    ``xseg`` (stems x segments x 3) the frame's x axis along each segment; ``first`` the
    first node a clone owns; ``clone_of`` the row it was cloned from (-1: none); ``src``
    the input stem each row belongs to; ``base_dir`` the direction at its own base.
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    pts: np.ndarray
    xseg: np.ndarray
    first: np.ndarray
    clone_of: np.ndarray
    src: np.ndarray
    base_dir: np.ndarray


def _helix_level(p0, x, y, z, length, S: int, K: int, curve_v: float):
    """The stems of a helical level (``CurveV`` < 0): no curve rule, no splits."""
    m = p0.shape[0]
    xseg = np.zeros((m, S, 3))
    first = np.zeros(m, dtype=int)
    clone_of = np.full(m, -1, dtype=int)
    src = np.arange(m)
    radius_h = rules.helix_radius(length, S, curve_v)
    t = np.linspace(0.0, 1.0, K)
    theta = 2.0 * np.pi * S * t
    lx = radius_h[:, None] * (np.cos(theta)[None, :] - 1.0)
    ly = radius_h[:, None] * np.sin(theta)[None, :]
    lz = length[:, None] * t[None, :]
    pts = (p0[:, None, :] + lx[..., None] * x[:, None, :] + ly[..., None] * y[:, None, :]
           + lz[..., None] * z[:, None, :])
    xseg[:] = x[:, None, :]
    tangent0 = _unit(pts[:, 1] - pts[:, 0])
    return pts, xseg, first, clone_of, src, tangent0


def _clone_schedule(S: int, level: int, base_splits: int, seg_splits: float) -> list[int]:
    """Clones made by each stem at the end of each segment.

    The carried rounding error is the same for every stem of the level (all start at 0,
    clones copy it), so the schedule is one whole number per segment (plus the forced fork
    of the trunk) and depends on no random draw.
    """
    clones: list[int] = []
    carried = 0.0
    for k in range(S - 1):
        if level == 0 and k == 0 and base_splits > 0:
            clones.append(base_splits)
        else:
            wanted = seg_splits + carried
            whole = math.floor(wanted + 0.5)
            carried = wanted - whole
            clones.append(whole)
    return clones


@dataclass
class _Splits:
    """Where a level's stems split, and the split itself (its draws in documented order)."""

    clones: list[int]
    S: int
    level: int
    fork_segment: int
    split_angle: float
    split_angle_v: float
    sub: int
    rng: np.random.Generator

    def counts(self, k: int, n: int) -> np.ndarray | None:
        """Clones of each of the ``n`` stems at the end of segment ``k``; None if none."""
        if k >= self.S - 1:
            return None
        forced = self.level == 0 and k == self.fork_segment
        if self.clones[k] <= 0 and not forced:
            return None
        nsplit = np.full(n, self.clones[k])
        if forced:
            nsplit[0] = max(nsplit[0], 1)
        nsplit = np.minimum(nsplit, MAX_CLONES)
        return nsplit if np.any(nsplit > 0) else None

    def split(self, st: _LevelStems, k: int, nsplit: np.ndarray) -> None:
        """Split the stems at the end of segment ``k`` (draws in the documented order)."""
        rng = self.rng
        x, y, z = st.x, st.y, st.z
        n = x.shape[0]
        rows = np.nonzero(nsplit > 0)[0]
        members = nsplit[rows] + 1
        mrow = np.repeat(rows, members)  # one entry per member (original first)
        starts = np.cumsum(members) - members
        j = np.arange(mrow.size) - np.repeat(starts, members)
        decl = np.rad2deg(np.arccos(_clip(z[mrow, 2], -1, 1)))
        spread0 = np.repeat(rng.uniform(0.0, 360.0, rows.size), members)
        psi = np.deg2rad(spread0 + 360.0 * j / np.repeat(members, members)
                         + _uniform(rng, 20.0, mrow.size))
        ang = np.deg2rad(np.maximum(self.split_angle
                                    + _uniform(rng, self.split_angle_v, mrow.size) - decl,
                                    0.0))
        fx, fy, fz = _rotate_about_z(x[mrow], y[mrow], z[mrow], psi)
        fx, fy, fz = _rotate_about_x(fx, fy, fz, ang)
        # the original keeps its row (turned); the clones are appended after all rows
        x[rows], y[rows], z[rows] = fx[starts], fy[starts], fz[starts]
        clone = j != 0
        idx = mrow[clone]
        st.x = np.concatenate((x, fx[clone]))
        st.y = np.concatenate((y, fy[clone]))
        st.z = np.concatenate((z, fz[clone]))
        st.pts = np.concatenate((st.pts, st.pts[idx]))
        st.xseg = np.concatenate((st.xseg, st.xseg[idx]))
        st.first = np.concatenate((st.first, np.full(idx.size, (k + 1) * self.sub)))
        st.clone_of = np.concatenate((st.clone_of, idx))
        st.src = np.concatenate((st.src, st.src[idx]))
        st.base_dir = np.concatenate((st.base_dir, st.z[n:]))


def _grow_attracted(st: _LevelStems, splits: _Splits, det, seg_len, S: int, sub: int,
                    curve_v: float, attraction: float, rng: np.random.Generator) -> None:
    """Grow the stems whose frame turns up (``AttractionUp``) step by step, node by node."""
    for k in range(S):
        n = st.x.shape[0]
        angle = det[k] + np.deg2rad(_uniform(rng, curve_v, n)) / S
        step = seg_len[st.src] / sub
        for i in range(sub):
            x, y, z = _rotate_about_x(st.x, st.y, st.z, angle / sub)
            decl = np.arccos(_clip(z[:, 2], -1, 1))
            orient = np.arccos(_clip(y[:, 2], -1, 1))
            up = attraction * decl * np.cos(orient) / S / sub
            st.x, st.y, st.z = _rotate_about_x(x, y, z, up)
            j = k * sub + i
            st.pts[:, j + 1] = st.pts[:, j] + st.z * step[:, None]
        st.xseg[:, k] = st.x
        if k == S - 1:
            break
        nsplit = splits.counts(k, n)
        if nsplit is not None:
            splits.split(st, k, nsplit)


def _grow_in_runs(st: _LevelStems, splits: _Splits, det, seg_len, S: int, sub: int,
                  curve_v: float, rng: np.random.Generator) -> None:
    """Grow the stems without attraction, a run of segments between two splits at once.

    Every segment turns about a fixed x axis, a uniform turn spread over its ``sub`` nodes.
    The segments between two splits grow together: their angle draws are taken at once
    (the same numbers, in the same order, as one draw per segment), the frame is carried
    from segment to segment, and the nodes follow by the same sums, in the same order, as
    node by node.
    """
    k = 0
    while k < S:
        n = st.x.shape[0]
        e = k
        nsplit = splits.counts(e, n)
        while nsplit is None and e < S - 1:
            e += 1
            nsplit = splits.counts(e, n)
        run = e - k + 1
        angle = det[k:e + 1, None] + np.deg2rad(_uniform(rng, curve_v, (run, n))) / S
        th = np.arange(1, sub + 1)[None, None, :] * (angle / sub)[:, :, None]
        c = np.cos(th)
        sn = np.sin(th)
        ys = np.empty((run, n, 3))
        zs0 = np.empty((run, n, 3))
        y, z = st.y, st.z
        if n == 1:  # one stem (a trunk): the same products in Python floats
            yl, zl = y[0].tolist(), z[0].tolist()
            for i, (ce, se) in enumerate(zip(c[:, 0, -1].tolist(), sn[:, 0, -1].tolist(),
                                             strict=True)):
                ys[i, 0], zs0[i, 0] = yl, zl
                yl, zl = ([ce * a - se * b for a, b in zip(yl, zl, strict=True)],
                          [ce * b + se * a for a, b in zip(yl, zl, strict=True)])
            y, z = np.array([yl]), np.array([zl])
        else:
            for i in range(run):
                ys[i], zs0[i] = y, z
                ce, se = c[i, :, -1, None], sn[i, :, -1, None]
                y, z = ce * y - se * z, ce * z + se * y
        st.y, st.z = y, z
        zs = c[..., None] * zs0[:, :, None, :] + sn[..., None] * ys[:, :, None, :]
        step = seg_len[st.src] / sub
        walk = np.cumsum(zs * step[None, :, None, None], axis=2)
        starts = np.cumsum(np.concatenate([st.pts[None, :, k * sub], walk[:-1, :, -1]]),
                           axis=0)
        nodes = starts[:, :, None, :] + walk
        st.pts[:, k * sub + 1:(e + 1) * sub + 1] = nodes.transpose(1, 0, 2, 3).reshape(
            n, run * sub, 3)
        st.xseg[:, k:e + 1] = st.x[:, None, :]
        if nsplit is not None:
            splits.split(st, e, nsplit)
        k = e + 1


def _radius_profile(params: WeberPennParameters, level: int, K: int, length, base_radius):
    zf = np.linspace(0.0, 1.0, K)[None, :]
    r = rules.taper_radius(zf, base_radius[:, None], length[:, None],
                           params.level(level, "Taper"))
    if level == 0:
        r = r * rules.flare_factor(zf, params["Flare"])
    return np.maximum(r, 0.0)


def _apply_flexuosity(trunk: StemLevel, flex: Flexuosity, rng: np.random.Generator) -> None:
    height = float(trunk.length[0])
    base = trunk.points[0, 0]
    zrel = trunk.points[..., 2] - base[2]
    disp = flexuosity_displacement(zrel.ravel(), height, flex, rng)
    trunk.points[..., :2] += disp.reshape(zrel.shape + (2,))


def _sweep_section_end(trunk: StemLevel, clones: np.ndarray) -> int:
    """Last node of the main trunk counted for sweep: below the first fork and the top.

    ``clones`` are the rows split from the main trunk (other trunks of a many-trunk tree
    are not forks of it).
    """
    end = trunk.points.shape[1] - 1
    if clones.size:
        end = min(end, int(trunk.first[clones].min()))
    small = np.nonzero(2.0 * trunk.radius[0] < TOP_DIAMETER_M)[0]
    if small.size:
        end = min(end, int(small[0]))
    return max(end, 2)


def _rescale_trunk(trunk: StemLevel, end: int, factor: float) -> None:
    """Scale the main trunk's lateral deviation from its section chord by ``factor``."""
    p = trunk.points
    main = p[0]
    a = main[end] - main[0]
    a = a / np.linalg.norm(a)
    rel = main - main[0]
    lateral = rel - np.outer(rel @ a, a)
    disp_main = (factor - 1.0) * lateral
    disp_main[end + 1:] = disp_main[end]
    disp = np.zeros_like(p)
    disp[0] = disp_main
    for r in range(1, trunk.count):
        parent = trunk.clone_of[r]
        if parent < 0:  # another trunk (0Branches > 1): not moved
            continue
        f = trunk.first[r]
        disp[r, :f + 1] = disp[parent, :f + 1]
        disp[r, f + 1:] = disp[parent, f]
    trunk.points = p + disp


def _children(params: WeberPennParameters, parent: StemLevel, grandparent: StemLevel | None,
              base_length: float, rng: np.random.Generator):
    """Place the children of every stem of ``parent``; returns their base frames and sizes."""
    child_level = parent.level + 1
    S = parent.segments
    sub = parent.sub
    m = parent.count
    branches = params.level(child_level, "Branches")
    if branches <= 0 or m == 0:
        return None
    L = parent.length
    seg_nominal = L / S
    if child_level == 1:
        total = np.full(m, branches, dtype=float)
    elif child_level == 2:
        gp_len = grandparent.length[parent.parent - grandparent.id0]
        total = rules.substem_total(2, branches, L, gp_len, parent.length_max)
    else:
        gp_len = grandparent.length[parent.parent - grandparent.id0]
        total = rules.substem_total(child_level, branches, parent_offset=parent.offset,
                                    grandparent_length=gp_len)
    kk = np.arange(S)
    if parent.level == 0:
        lo = kk[None, :] * seg_nominal[:, None]
        weights = _clip((lo + seg_nominal[:, None] - base_length) / seg_nominal[:, None],
                          0.0, 1.0)
        denom = np.maximum(weights.sum(axis=1), 1e-12)
        per_seg = total / denom
    else:
        weights = np.ones((m, S))
        per_seg = total / S
    own_seg = parent.first // sub
    weights = np.where(kk[None, :] >= own_seg[:, None], weights, 0.0)
    per_seg = np.full(m, per_seg) if np.ndim(per_seg) == 0 else per_seg
    if m <= 4:  # a few parents (the trunk and its forks): the rule, stem by stem
        counts = np.array([rules.branch_counts_per_segment(per_seg[r], S, weights[r])[0]
                           for r in range(m)], dtype=int).reshape(m, S)
    else:  # the same rule for every parent at once
        counts = np.zeros((m, S), dtype=int)
        err = np.zeros(m)
        for k in range(S):
            wanted = per_seg * weights[:, k] + err
            c = np.where(weights[:, k] > 0, np.floor(wanted + 0.5), 0).astype(int)
            counts[:, k] = np.maximum(c, 0)
            err = np.where(weights[:, k] > 0, wanted - counts[:, k], err)
    n_total = int(counts.sum())
    if n_total == 0:
        return None
    prow, pseg = np.nonzero(counts)
    reps = counts[prow, pseg]
    row = np.repeat(prow, reps)
    seg = np.repeat(pseg, reps)
    starts = np.cumsum(reps) - reps
    within = np.arange(n_total) - np.repeat(starts, reps)
    nseg = np.repeat(reps, reps)
    seg_lo = seg * seg_nominal[row]
    if parent.level == 0:
        seg_lo = np.maximum(seg_lo, base_length)
    seg_hi = (seg + 1) * seg_nominal[row]
    # Arbaro's nBranchDist (StemImpl.makeSubstems): spacing (segment) * BranchDist / n from
    # the segment's base; 1 = evenly (the paper), the same numbers as without it
    spread = params.level(child_level, "BranchDist")
    offset = seg_lo + (seg_hi - seg_lo) * (spread * (within + 0.5)) / nseg
    # geometry of the parent at the offset
    fidx = offset / seg_nominal[row] * sub
    i0 = np.minimum(np.maximum(np.floor(fidx).astype(int), 0), parent.points.shape[1] - 2)
    frac = (fidx - i0)[:, None]
    pos = parent.points[row, i0] * (1 - frac) + parent.points[row, i0 + 1] * frac
    tangent = _unit(parent.points[row, i0 + 1] - parent.points[row, i0])
    rad_at = parent.radius[row, i0] * (1 - frac[:, 0]) + parent.radius[row, i0 + 1] * frac[:, 0]
    xax = parent.xaxis[row, np.minimum(seg, S - 1)]
    xax = _unit(xax - (xax * tangent).sum(axis=1, keepdims=True) * tangent)
    yax = _cross(tangent, xax)
    # rotation about the parent, running along each parent
    rot = params.level(child_level, "Rotate")
    rot_v = params.level(child_level, "RotateV")
    order = np.lexsort((offset, row))
    row, seg, offset, pos, tangent, rad_at, xax, yax = (
        a[order] for a in (row, seg, offset, pos, tangent, rad_at, xax, yax))
    first_of_row = np.concatenate(([True], row[1:] != row[:-1]))
    grp_start = np.maximum.accumulate(np.where(first_of_row, np.arange(n_total), 0))
    idx_in = np.arange(n_total) - grp_start
    if rot >= 0:
        inc = rot + _uniform(rng, rot_v, n_total)
    else:
        inc = (180.0 + rot + _uniform(rng, rot_v, n_total)) * np.where(idx_in % 2 == 0, 1, -1)
    start_rot = rng.uniform(0.0, 360.0, m)
    inc = np.where(first_of_row, start_rot[row], inc)
    csum = np.cumsum(inc)
    azim = np.deg2rad(csum - np.concatenate(([0.0], csum))[grp_start])
    down = rules.down_angle(params.level(child_level, "DownAngle"),
                            params.level(child_level, "DownAngleV"), L[row], offset,
                            base_length if parent.level == 0 else 0.0,
                            rng.uniform(-1.0, 1.0, n_total))
    down = np.deg2rad(down)
    normal = np.cos(azim)[:, None] * xax + np.sin(azim)[:, None] * yax
    zc = np.cos(down)[:, None] * tangent + np.sin(down)[:, None] * normal
    xc = _unit(_cross(tangent, normal))
    # length and radius
    lmax = params.level(child_level, "Length") + _uniform(
        rng, params.level(child_level, "LengthV"), n_total)
    lchild = rules.child_length(child_level, L[row], offset, lmax, int(params["Shape"]),
                                base_length)
    ratio = params.level(child_level, "DiameterRatio")
    median = params.level(child_level, "DiameterMedian")
    if median > 0:  # headopt extension: truncated lognormal base diameter [m]
        high = params.level(child_level, "DiameterMax")
        law = TruncatedLognormal(median, params.level(child_level, "DiameterSigma"),
                                 params.level(child_level, "DiameterMin"),
                                 high if high > 0 else math.inf)
        dia = law.ppf(rng.uniform(0.0, 1.0, n_total))
        rchild = np.minimum(0.5 * dia, rad_at)
    elif ratio > 0:
        draw = ratio + _uniform(rng, params.level(child_level, "DiameterRatioV"), n_total)
        rchild = _clip(draw, 0.0, 1.0) * rad_at
    else:
        rchild = rules.child_radius(parent.base_radius[row], lchild, L[row],
                                    params["RatioPower"], rad_at)
    keep = (lchild > 1e-3) & (rchild > 1e-4)
    return dict(pos=pos[keep], x=xc[keep], z=zc[keep], length=lchild[keep],
                radius=rchild[keep], length_max=lmax[keep],
                parent=(row + parent.id0)[keep], offset=offset[keep])


def _trunk_bases(params: WeberPennParameters, n: int, az: float, L0: float, r0: float,
                 scale_tree: float, rng: np.random.Generator):
    """Bases, frames, lengths and radii of ``n`` trunks (Arbaro's ``0Branches``).

    As Arbaro 1.9.9 ``TreeImpl.make``/``trunkDirection``: trunk k turns by ``0Rotate +
    U(0RotateV)`` from the previous one (alternating sides for a negative ``0Rotate``) and
    leans by ``0DownAngle + U(0DownAngleV)`` [deg] from the vertical; its base is shifted
    by ``U(0BranchDist)`` [m] in a random horizontal direction. The first trunk keeps
    length ``L0`` and radius ``r0``; the others draw ``0Length + U(0LengthV)`` and
    ``0Scale + U(0ScaleV)`` of their own.
    """
    rot, rot_v = params["0Rotate"], params["0RotateV"]
    down = np.deg2rad(params["0DownAngle"] + _uniform(rng, params["0DownAngleV"], n))
    if rot >= 0:
        turn = np.cumsum(rot + _uniform(rng, rot_v, n))
    else:
        sign = np.where(np.arange(n) % 2 == 0, -1.0, 1.0)
        turn = sign * (180.0 + rot + _uniform(rng, rot_v, n))
    psi = az + np.deg2rad(turn)
    shift = _uniform(rng, params["0BranchDist"], n)
    direction = rng.uniform(0.0, 2.0 * np.pi, n)
    p0 = np.stack([shift * np.cos(direction), shift * np.sin(direction), np.zeros(n)], axis=1)
    p0[0] = 0.0  # the main trunk stands at the origin
    z0 = np.stack([np.sin(down) * np.cos(psi), np.sin(down) * np.sin(psi), np.cos(down)],
                  axis=1)
    x0 = np.stack([-np.sin(psi), np.cos(psi), np.zeros(n)], axis=1)
    length = np.full(n, float(L0))  # (kept above 1 mm below)
    rad = np.full(n, float(r0))
    if n > 1:
        length[1:] = np.maximum(rules.trunk_length(scale_tree, params["0Length"],
                                                   _uniform(rng, params["0LengthV"], n - 1)),
                                1e-3)
        rad[1:] = length[1:] * params["Ratio"] * (params["0Scale"]
                                                  + _uniform(rng, params["0ScaleV"], n - 1))
    return p0, x0, z0, length, rad


def grow_tree(params: WeberPennParameters, rng: np.random.Generator, *,
              levels: int | None = None, flexuosity: Flexuosity | None = None,
              sweep_class=None) -> GrownTree:
    """Grow a Weber-Penn tree; see the module docstring for what is and is not generated.

    Parameters
    ----------
    params : WeberPennParameters
        Validated parameters.
    rng : numpy.random.Generator
        The tree's random stream.
    levels : int, optional
        Stem levels to grow (1 = trunk only, 2 = trunk and its branches); default
        ``Levels`` of the parameters.
    flexuosity : Flexuosity, optional
        Random sweep and crook added to the trunk; a sweep class without it uses
        ``Flexuosity()``.
    sweep_class : str or tuple, optional
        Requested sweep class [cm/m] (see :func:`headopt.trees.flexuosity.parse_sweep_class`).

    Returns
    -------
    GrownTree
    """
    n_levels = int(params["Levels"]) if levels is None else int(levels)
    if not 1 <= n_levels <= 4:
        raise InputError(f"levels: expected 1-4 stem levels, got {levels!r}")
    notes = ["leaves not generated", "pruning not generated"]
    scale = params["Scale"]
    scale_tree = max(scale + float(_uniform(rng, params["ScaleV"])), 0.05 * scale)
    base_length = params["BaseSize"] * scale_tree
    L0 = rules.trunk_length(scale_tree, params["0Length"],
                            float(_uniform(rng, params["0LengthV"])))
    r0 = L0 * params["Ratio"] * (params["0Scale"] + float(_uniform(rng, params["0ScaleV"])))
    S0 = int(params["0CurveRes"])
    sub = max(1, int(np.ceil(TRUNK_POINTS / S0)))
    fork = params["ForkHeight"]
    fork_segment = int(np.clip(np.floor(fork * S0) - 1, 0, S0 - 2)) if fork > 0 else -1
    az = rng.uniform(0.0, 2.0 * np.pi)
    n_trunks = int(params["0Branches"])
    if n_trunks == 1 and params["0DownAngle"] == 0 and params["0DownAngleV"] == 0:
        p0 = np.zeros((1, 3))  # one upright trunk: no draw (the paper's case)
        x0 = np.array([[np.cos(az), np.sin(az), 0.0]])
        z0 = np.array([[0.0, 0.0, 1.0]])
        length = np.array([L0])
        rad = np.array([r0])
    else:
        p0, x0, z0, length, rad = _trunk_bases(params, n_trunks, az, L0, r0, scale_tree, rng)
    pts, xseg, first, clone_of, src, bdir = _grow_level(params, 0, p0, x0, z0, length,
                                                  rad, rng, sub=sub,
                                                  fork_segment=fork_segment)
    K = pts.shape[1]
    trunk = StemLevel(0, pts, _radius_profile(params, 0, K, length[src], rad[src]), first,
                      length[src], rad[src], np.ones(src.size), np.full(src.size, -1),
                      np.zeros(src.size), clone_of, xseg, sub, S0, 0, bdir)
    flex_rng, child_rng = (np.random.default_rng(s) for s in
                           np.random.SeedSequence(rng.integers(2 ** 63)).spawn(2))
    if sweep_class is not None and flexuosity is None:
        flexuosity = Flexuosity()
    if flexuosity is not None:
        _apply_flexuosity(trunk, flexuosity, flex_rng)
    end = _sweep_section_end(trunk, np.nonzero(src == 0)[0][1:])
    measured = sweep_cm_per_m(trunk.points[0, :end + 1])
    target = None
    if sweep_class is not None:
        target = draw_sweep_target(sweep_class, flex_rng)
        if measured <= 0.0:
            raise ValueError("sweep_class: the trunk has no lateral deviation to scale")
        _rescale_trunk(trunk, end, target / measured)
        measured = sweep_cm_per_m(trunk.points[0, :end + 1])
    section = float(np.linalg.norm(trunk.points[0, end] - trunk.points[0, 0]))
    result = [trunk]
    next_id = trunk.count
    for lev in range(1, n_levels):
        parent = result[-1]
        grand = result[-2] if len(result) > 1 else None
        kids = _children(params, parent, grand, base_length, child_rng)
        if kids is None:
            break
        Sk = int(params.level(lev, "CurveRes"))
        subk = 8 if params.level(lev, "CurveV") < 0 else 1
        pts, xseg, first, clone_of, src, bdir = _grow_level(params, lev, kids["pos"], kids["x"],
                                                      kids["z"], kids["length"],
                                                      kids["radius"], child_rng, sub=subk)
        Kk = pts.shape[1]
        stems = StemLevel(lev, pts,
                          _radius_profile(params, lev, Kk, kids["length"][src],
                                          kids["radius"][src]),
                          first, kids["length"][src], kids["radius"][src],
                          kids["length_max"][src], kids["parent"][src], kids["offset"][src],
                          clone_of, xseg, subk, Sk, next_id, bdir)
        next_id += stems.count
        result.append(stems)
    return GrownTree(params, result, scale_tree, base_length, float(measured), section,
                     target, flexuosity, notes)
