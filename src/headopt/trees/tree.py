"""The generated tree: trunk profile, branches, volume and mass, planar view, exports."""

from __future__ import annotations

import json
import operator
import os
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from headopt.laws.delimbing import branch_section_axes
from headopt.trees import rules
from headopt.trees.generator import GrownTree, StemLevel
from headopt.trees.harvest import HarvestRule, StemEnd, find_stem_end

__all__ = ["Tree", "TreeBranch", "PlanarTrunk", "PlanarBranch", "AttachedTop", "branch_axes",
           "build_tree", "planar_mass_properties"]

BREAST_HEIGHT_M = 1.3


def branch_axes(diameter, insertion_angle) -> tuple[np.ndarray, np.ndarray]:
    """Axes of a branch's section in the trunk surface: ``(phi_par, phi_perp)`` [m].

    A thin wrapper of :func:`headopt.laws.delimbing.branch_section_axes` (the one
    definition: ``phi_perp = phi``, ``phi_par = phi / sin(theta_b)``) that keeps the
    insertion angle inside (0, pi) for stems leaving exactly along their parent.

    Parameters
    ----------
    diameter : array_like
        Branch base diameter [m], positive.
    insertion_angle : array_like
        Angle between branch and trunk axes [rad].
    """
    theta = np.clip(np.asarray(insertion_angle, dtype=float), 1e-3, np.pi - 1e-3)
    par, perp = branch_section_axes(np.asarray(diameter, dtype=float), theta)
    return np.asarray(par, dtype=float), np.asarray(perp, dtype=float)


@dataclass(frozen=True)
class TreeBranch:
    """One stem other than the main trunk (a branch, or a codominant stem of a fork).

    Attributes
    ----------
    index : int
        Global stem id (0 is the main trunk).
    parent : int
        Global id of the stem it grows from (0 = the main trunk; -1 for another trunk of
        a many-trunk tree, Arbaro's ``0Branches`` > 1).
    level : int
        Weber-Penn level (0 for a codominant trunk stem or another trunk, 1 for a branch of
        the trunk...).
    position_m : float
        Arc length of its base along the parent from the parent's base [m]; for
        ``parent == 0`` this is the position along the trunk from the butt.
    azimuth_rad : float
        Direction of the branch around its parent, from the global x axis [rad].
    insertion_angle_rad : float
        Angle between the branch and the parent's axis at the base [rad].
    diameter_m, length_m : float
        Base diameter [m] and length [m].
    axis_parallel_m, axis_perpendicular_m : float
        Section axes at the parent's surface, Φ// and Φ⊥ [m].
    is_fork : bool
        True for a codominant stem (a segment split).
    height_m : float
        Height of the base above the butt [m].
    """

    index: int
    parent: int
    level: int
    position_m: float
    azimuth_rad: float
    insertion_angle_rad: float
    diameter_m: float
    length_m: float
    axis_parallel_m: float
    axis_perpendicular_m: float
    is_fork: bool
    height_m: float


@dataclass(frozen=True)
class PlanarBranch:
    """A branch of the main trunk seen in the clamping plane.

    Attributes
    ----------
    position_m : float
        Position along the trunk axis from the butt [m].
    side : int
        +1 or -1: which side of the trunk axis in the plane.
    diameter_m, insertion_angle_rad, length_m : float
        Base diameter [m], insertion angle [rad], length [m].
    axis_parallel_m, axis_perpendicular_m : float
        Φ// and Φ⊥ [m].
    mass_kg : float
        Green mass of the branch stem (its own wood) [kg].
    """

    position_m: float
    side: int
    diameter_m: float
    insertion_angle_rad: float
    length_m: float
    axis_parallel_m: float
    axis_perpendicular_m: float
    mass_kg: float


_PLANAR_FIELDS = tuple(f.name for f in fields(PlanarBranch))  # in order


def _planar_branch(*values) -> PlanarBranch:
    """``PlanarBranch(*values)`` without the frozen ``__init__``'s one call per field."""
    branch = object.__new__(PlanarBranch)
    branch.__dict__.update(zip(_PLANAR_FIELDS, values, strict=True))
    return branch


def _rows_of(vectors, rows=None) -> np.ndarray:
    """The 3-vectors ``vectors`` (those at ``rows``, a list of indices) as an (n, 3) array.

    A tree's branch directions are one (n, 3) array; a list of 3-vectors (a tree
    pickled before they were) is concatenated.
    """
    if isinstance(vectors, np.ndarray):
        out = np.asarray(vectors, dtype=float).reshape(-1, 3)
        return out[rows] if rows is not None else out.copy()
    if rows is not None:
        vectors = [vectors[k] for k in rows]
    return np.concatenate(vectors, dtype=float).reshape(-1, 3)


@dataclass(frozen=True)
class AttachedTop:
    """What stays attached above a harvested stem's end: the top and the crown.

    The harvester tops the tree at the merchantable stem's end only when it gets there:
    until then it feeds the stem with the main trunk above the end and every stem growing
    from it (branches, codominant stems and theirs: the crown) attached.

    Attributes
    ----------
    mass_kg : float
        Green mass of the top and crown [kg].
    inertia_kgm2 : float
        Their moment of inertia about their own centre of mass, about the axis normal to
        the clamping plane [kg m²].
    centre_of_mass_m : tuple of float
        ``(s, offset)`` of their centre of mass in the planar trunk's coordinates [m].
    """

    mass_kg: float
    inertia_kgm2: float
    centre_of_mass_m: tuple[float, float]


@dataclass(frozen=True)
class PlanarTrunk:
    """The main trunk projected on the plane of its axis and a clamping direction.

    Attributes
    ----------
    s : numpy.ndarray
        Position along the trunk axis (butt-to-top chord) from the butt [m], increasing.
    offset : numpy.ndarray
        Lateral deviation of the centreline in the plane [m].
    radius : numpy.ndarray
        Trunk radius [m].
    branches : list[PlanarBranch]
        Branches of the main trunk.
    mass_kg : float
        Green mass of the main trunk [kg].
    inertia_kgm2 : float
        Moment of inertia of the main trunk about the axis normal to the plane through
        its centre of mass [kg m²].
    centre_of_mass_m : tuple of float
        ``(s, offset)`` of the centre of mass [m].
    azimuth_rad : float
        Direction of the clamping plane's lateral axis [rad].
    stem_end : StemEnd or None
        For an as-harvested tree (:meth:`Tree.as_harvested`): where and why the
        merchantable stem ends; the arrays and branches stop there and ``s`` runs along
        the harvested stem's own butt-to-cut chord. ``None`` for the whole trunk.
    log_length_m : float or None
        For an as-harvested tree whose rule bucks the stem: the log length [m] the
        harvester feeds before each stop and cross-cut (``HarvestRule.log_length_m``);
        the simulator then feeds the stem log by log. ``None``: one pass.
    top : AttachedTop or None
        For an as-harvested tree: the top and crown above ``stem_end``, attached while the
        head feeds the stem. ``None`` for the whole trunk.
    log_length_tolerance_m : float
        ``HarvestRule.log_length_tolerance_m`` of a bucked stem [m] (0: one pass).
    """

    s: np.ndarray
    offset: np.ndarray
    radius: np.ndarray
    branches: list[PlanarBranch]
    mass_kg: float
    inertia_kgm2: float
    centre_of_mass_m: tuple[float, float]
    azimuth_rad: float
    stem_end: StemEnd | None = None
    log_length_m: float | None = None
    top: AttachedTop | None = None
    log_length_tolerance_m: float = 0.0


def planar_mass_properties(s, offset, radius, density: float, lobe: float = 1.0
                           ) -> tuple[float, float, tuple[float, float]]:
    """Mass, inertia and centre of mass of a planar trunk cut in slices.

    Returns mass [kg], in-plane moment of inertia about the centre of mass [kg m²] and
    the centre of mass ``(s, offset)`` [m].

    Each slice between stations is a frustum of area ``pi (r1² + r1 r2 + r2²)/3`` (times
    the lobed-area factor ``lobe``) and length ``ds`` at the mid-point of its centreline;
    its own inertia is that of a solid cylinder about a transverse axis, ``r²/4 + ds²/12``.
    """
    ds = np.diff(s)
    sm = 0.5 * (s[1:] + s[:-1])
    om = 0.5 * (offset[1:] + offset[:-1])
    rm2 = (radius[1:] ** 2 + radius[1:] * radius[:-1] + radius[:-1] ** 2) / 3.0
    dm = density * np.pi * rm2 * lobe * ds
    mass = float(dm.sum())
    sc = float((dm * sm).sum() / mass)
    oc = float((dm * om).sum() / mass)
    inertia = float((dm * ((sm - sc) ** 2 + (om - oc) ** 2 + rm2 / 4.0 + ds ** 2 / 12.0))
                    .sum())
    return mass, inertia, (sc, oc)


def _frustum_volumes(h: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Volumes of the frusta between nodes [m³]: lengths ``h`` [m], node radii [m]."""
    r1, r2 = radius[..., :-1], radius[..., 1:]
    return np.pi * h * (r1 * r1 + r1 * r2 + r2 * r2) / 3.0


def _stem_volumes(level: StemLevel, h: np.ndarray) -> np.ndarray:
    vol = _frustum_volumes(h, level.radius)
    k = np.arange(vol.shape[1])[None, :]
    return np.where(k >= level.first[:, None], vol, 0.0).sum(axis=1)


@dataclass
class Tree:
    """A generated tree (SI units). Build it with :func:`headopt.trees.generate_tree`.

    Leaves and pruning are not generated.

    Attributes
    ----------
    height_m : float
        Height of the highest trunk point above the butt [m].
    dbh_m : float
        Trunk diameter at 1.3 m along the trunk (the top diameter if shorter) [m].
    volume_m3 : float
        Wood volume of the trunk, codominant stems included, lobes included [m³].
    mass_kg : float
        Green mass of that volume [kg].
    sweep_cm_per_m : float
        Sweep of the main trunk below its first fork and 7 cm top [cm/m].
    stem_s, stem_points, stem_radius : numpy.ndarray
        Main trunk: arc length from the butt [m], centreline ``(n, 3)`` [m], radius [m].
    branches : list[TreeBranch]
        Every other stem.
    harvest : HarvestRule or None
        Set by :meth:`as_harvested`: the rule that topped the tree (``None``: the whole
        tree, as grown).
    stem_end : StemEnd or None
        Where and why the merchantable stem ends (with ``harvest``).
    """

    height_m: float
    dbh_m: float
    volume_m3: float
    mass_kg: float
    sweep_cm_per_m: float
    stem_s: np.ndarray
    stem_points: np.ndarray
    stem_radius: np.ndarray
    branches: list[TreeBranch]
    branch_volume_m3: float
    density_kg_m3: float
    seed: Any
    species: str
    grown: GrownTree = field(repr=False)
    info: dict = field(default_factory=dict)
    harvest: HarvestRule | None = None
    stem_end: StemEnd | None = None

    def __getstate__(self) -> dict:
        """The fields, the branches as one column per :class:`TreeBranch` field.

        A population's pickle (to the workers of a study) is then one list of numbers per
        field rather than one record per branch: made in half the time.
        """
        state = self.__dict__.copy()
        rows = list(map(_BRANCH_ROW, state.pop("branches")))
        state["branches_by_field"] = list(zip(*rows, strict=True))
        return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        columns = state.pop("branches_by_field", None)
        if columns is not None:  # (a pickle of a record per branch has "branches")
            state["branches"] = _branches(*columns) if columns else []
        self.__dict__.update(state)

    # ------------------------------------------------------------------ views
    def branches_of_trunk(self) -> list[TreeBranch]:
        """Branches growing from the main trunk (``parent == 0``, not forks)."""
        return [b for b in self.branches if b.parent == 0 and not b.is_fork]

    def as_harvested(self, rule: HarvestRule | None = None) -> Tree:
        """The tree as a harvester processes it: topped where ``rule`` says.

        The returned tree holds the same grown tree (pictures and meshes show it whole),
        records ``harvest`` and ``stem_end``, and its :meth:`planar` (what the simulator
        feeds) is the merchantable stem only. See :mod:`headopt.trees.harvest`.

        Parameters
        ----------
        rule : HarvestRule, optional
            Default: the species preset's ``harvest`` rule (``info["harvest_default"]``).

        Returns
        -------
        Tree
        """
        if rule is None:
            rule = self.info.get("_harvest_default")
            if rule is None:
                raise ValueError(f"as_harvested: tree {self.species!r} has no preset harvest "
                                 f"rule (plain Weber-Penn parameters); pass a "
                                 f"headopt.trees.HarvestRule")
        if not isinstance(rule, HarvestRule):
            raise ValueError(f"as_harvested: expected a HarvestRule, got "
                             f"{type(rule).__name__}")
        return replace(self, harvest=rule, stem_end=find_stem_end(self, rule))

    def planar(self, azimuth: float = 0.0, *, whole: bool = False) -> PlanarTrunk:
        """Project the main trunk on the plane of its axis and direction ``azimuth``.

        For an as-harvested tree (:meth:`as_harvested`) only the merchantable stem, up to
        ``stem_end``, projected on its own butt-to-cut chord, and only the branches whose
        centre lies below the end; ``whole=True`` gives the whole trunk regardless.

        Parameters
        ----------
        azimuth : float
            Direction of the in-plane lateral axis, from the global x axis [rad].
        whole : bool
            Ignore the harvest cut.

        Returns
        -------
        PlanarTrunk
        """
        p = self.stem_points
        radius = self.stem_radius
        arc = self.stem_s
        end = None if (whole or self.stem_end is None) else self.stem_end
        if end is not None:  # the merchantable stem: nodes below the cut, and the cut
            k = int(np.searchsorted(arc, end.position_m, side="left"))
            k = max(k, 1)
            cut = np.array([np.interp(end.position_m, arc, p[:, j]) for j in range(3)])
            p = np.vstack([p[:k], cut[None, :]])
            radius = np.concatenate((radius[:k], [np.interp(end.position_m, arc, radius)]))
            arc = np.concatenate((arc[:k], [end.position_m]))
            if arc[-1] <= arc[-2]:  # the cut falls on a node: keep one of them
                p, radius, arc = p[:-1], radius[:-1], arc[:-1]
        axis = p[-1] - p[0]
        axis = axis / np.linalg.norm(axis)
        d = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
        lat = d - (d @ axis) * axis
        if np.linalg.norm(lat) < 1e-9:
            raise ValueError("planar: the trunk axis is horizontal along the azimuth")
        lat /= np.linalg.norm(lat)
        rel = p - p[0]
        s = s_nodes = rel @ axis
        off = rel @ lat
        keep = (np.concatenate(([True], np.diff(np.maximum.accumulate(s)) > 0))
                & (s >= np.maximum.accumulate(s)))
        s, off, r = s[keep], off[keep], radius[keep]
        # mass properties of the main trunk: slices of area A ds
        lobe = rules.lobed_area_factor(int(self.grown.params["Lobes"]),
                                       self.grown.params["LobeDepth"])
        mass, inertia, (sc, oc) = planar_mass_properties(s, off, r, self.density_kg_m3, lobe)
        vols = self.info.get("_branch_own_volume", {})
        dirs = self.info.get("_branch_dirs", [])
        taken = [k for k, b in enumerate(self.branches[:len(dirs)])
                 if b.parent == 0 and not b.is_fork
                 and (end is None or not b.position_m >= end.position_m)]
        out = []
        if taken:
            below = [self.branches[k] for k in taken]
            pos = np.interp([b.position_m for b in below], arc, s_nodes).tolist()
            # the sums are those of ``@`` on 3-vectors
            across = ((_rows_of(dirs, taken) * lat).sum(axis=1) >= 0).tolist()
            for b, x, up in zip(below, pos, across, strict=True):
                out.append(_planar_branch(x, 1 if up else -1, b.diameter_m,
                                          b.insertion_angle_rad, b.length_m, b.axis_parallel_m,
                                          b.axis_perpendicular_m,
                                          float(vols.get(b.index, 0.0) * self.density_kg_m3)))
        buck = None if end is None or self.harvest is None else self.harvest.log_length_m
        top = None if end is None else self._attached_top(end.position_m, p[0], axis, lat,
                                                          lobe)
        return PlanarTrunk(s, off, r, out, mass, inertia, (sc, oc), float(azimuth), end, buck,
                           top, 0.0 if buck is None else self.harvest.log_length_tolerance_m)

    def _attached_top(self, end_m: float, origin, axis, lat, lobe: float) -> AttachedTop | None:
        """The main trunk above ``end_m`` [m of arc] and the stems growing from it.

        The trunk above the end in frusta (lobed area, as the merchantable stem); each
        other stem whose base (or whose ancestor's base on the trunk) lies above the end
        as a slender rod of its own wood's mass, from its base along its base direction
        (a child's base placed along its straight parent), its own inertia m·L²/12 of
        its length projected on the plane. Projected on the planar trunk's axis
        ``axis`` and lateral ``lat`` from the butt ``origin``.
        """
        arc, pts, rad = self.stem_s, self.stem_points, self.stem_radius
        k = int(np.searchsorted(arc, end_m, side="right"))
        cut = np.array([np.interp(end_m, arc, pts[:, j]) for j in range(3)])
        a = np.concatenate(([end_m], arc[k:]))
        q = np.vstack([cut[None, :], pts[k:]])
        rr = np.concatenate(([np.interp(end_m, arc, rad)], rad[k:]))
        m, centres, own = self._attached_stems(end_m, axis, lat)
        if a.size >= 2 and a[-1] > a[0]:
            h = np.diff(a)
            dm = self.density_kg_m3 * lobe * np.pi * h * (rr[:-1] ** 2 + rr[:-1] * rr[1:]
                                                          + rr[1:] ** 2) / 3.0
            m = np.concatenate([dm, m])
            centres = np.concatenate([0.5 * (q[1:] + q[:-1]), centres])
            own = np.concatenate([dm * (0.25 * 0.5 * (rr[1:] ** 2 + rr[:-1] ** 2)
                                          + h ** 2 / 12.0), own])
        if not m.size:
            return None
        rel = centres - origin
        s_c, o_c = rel @ axis, rel @ lat
        total = float(m.sum())
        sc, oc = float((m * s_c).sum() / total), float((m * o_c).sum() / total)
        inertia = float((m * ((s_c - sc) ** 2 + (o_c - oc) ** 2)).sum() + np.sum(own))
        return AttachedTop(total, inertia, (sc, oc))

    def _attached_stems(self, end_m: float, axis, lat):
        """The other stems above ``end_m`` (see :meth:`_attached_top`), as rods.

        Returns their masses [kg], centres ``(n, 3)`` [m] and own inertias [kg m²], in
        the order of :attr:`branches`.

        A stem counts when it grows from the trunk at or above the end, or from a stem
        that counts and comes before it in :attr:`branches`; its base is its parent's base
        plus its position along the parent's base direction. Computed a generation at a
        time with the same per-element operations as one stem at a time.
        """
        arc, pts = self.stem_s, self.stem_points
        vols = self.info.get("_branch_own_volume", {})
        dirs = self.info.get("_branch_dirs", [])
        n = min(len(self.branches), len(dirs))
        empty = (np.zeros(0), np.zeros((0, 3)), np.zeros(0))
        if n == 0:
            return empty
        columns = self.info.get("_branch_columns")
        if columns is not None and len(columns[0]) == len(self.branches):
            # the generator's columns of the branches' fields (the same numbers)
            parent, index, pos, length, volume = (c[:n] for c in columns)
        else:
            parent, index, pos, length = zip(*((b.parent, b.index, b.position_m, b.length_m)
                                               for b in self.branches[:n]), strict=True)
            parent, index = np.array(parent), np.array(index)
            pos, length = np.array(pos, dtype=float), np.array(length, dtype=float)
            volume = None
        vec = _rows_of(dirs[:n])
        root = np.zeros((n, 3))
        taken = (parent == 0) & ~(pos < end_m)
        if taken.any():
            root[taken] = np.stack([np.interp(pos[taken], arc, pts[:, j]) for j in range(3)],
                                   axis=1)
        # row of each stem's parent, kept only if it comes earlier (indices are unique)
        by_index = np.argsort(index, kind="stable")
        at = np.minimum(np.searchsorted(index[by_index], parent), n - 1)
        prow = np.where(index[by_index[at]] == parent, by_index[at], -1)
        prow = np.where((parent != 0) & (prow >= 0) & (prow < np.arange(n)), prow, -1)
        fresh = taken
        while True:
            new = (prow >= 0) & ~taken
            new[new] = fresh[prow[new]]
            if not new.any():
                break
            k = np.nonzero(new)[0]
            root[k] = root[prow[k]] + pos[k][:, None] * vec[prow[k]]
            taken = taken | new
            fresh = new
        k = np.nonzero(taken)[0]
        own = (np.array([float(vols.get(i, 0.0)) for i in index[k].tolist()]) if volume is None
               else np.asarray(volume[k], dtype=float))  # each row's own stem's volume
        m = own * self.density_kg_m3
        k, m = k[~(m <= 0)], m[~(m <= 0)]
        if k.size == 0:
            return empty
        v, L = vec[k], length[k]
        # the sums are those of ``@`` on 3-vectors
        in_plane = L * np.hypot((v * axis).sum(axis=1), (v * lat).sum(axis=1))
        return m, root[k] + (0.5 * L)[:, None] * v, m * in_plane ** 2 / 12.0

    # ---------------------------------------------------------------- exports
    def to_dict(self, *, include_geometry: bool = True) -> dict:
        """JSON-ready description (SI units, names carry their unit)."""
        g = self.grown
        d: dict[str, Any] = {
            "species": self.species,
            "seed": self.seed,
            "height_m": self.height_m,
            "dbh_m": self.dbh_m,
            "volume_m3": self.volume_m3,
            "mass_kg": self.mass_kg,
            "branch_volume_m3": self.branch_volume_m3,
            "density_kg_m3": self.density_kg_m3,
            "sweep_cm_per_m": self.sweep_cm_per_m,
            "sweep_section_m": g.sweep_section_m,
            "sweep_target_cm_per_m": g.sweep_target,
            "flexuosity": None if g.flexuosity is None else g.flexuosity.to_dict(),
            "levels_generated": len(g.levels),
            "stem_counts_per_level": [lv.count for lv in g.levels],
            "notes": list(g.notes),
            "weber_penn": g.params.to_dict(),
            "branches": [asdict(b) for b in self.branches],
        }
        d.update({k: v for k, v in self.info.items() if not k.startswith("_")})
        if self.harvest is not None:  # as harvested: the rule and where the stem ended
            d["harvest"] = self.harvest.to_dict()
            d["stem_end"] = self.stem_end.to_dict()
        if include_geometry:
            d["stem"] = {"s_m": self.stem_s.tolist(), "points_m": self.stem_points.tolist(),
                         "radius_m": self.stem_radius.tolist()}
        return d

    def to_json(self, path: str | os.PathLike | None = None, **kwargs) -> str:
        """JSON text of :meth:`to_dict`; also written to ``path`` when given."""
        text = json.dumps(self.to_dict(**kwargs), indent=1, allow_nan=False)
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    def write_mesh(self, path: str | os.PathLike) -> Path:
        """Write the tree as a triangle mesh: ``.obj`` (Wavefront) or ``.ply`` (ASCII).

        Parameters
        ----------
        path : str or PathLike
            Output file; the suffix chooses the format.
        """
        from headopt.trees.pictures import write_mesh

        return write_mesh(self, path)

    def write_png(self, path: str | os.PathLike, *, dpi: int = 110) -> Path:
        """Picture of the tree: two side views, and the trunk's sweep and taper.

        Parameters
        ----------
        path : str or PathLike
            Output ``.png`` file.
        dpi : int
            Resolution [dots per inch].
        """
        from headopt.trees.pictures import write_png

        return write_png(self, path, dpi=dpi)


_BRANCH_FIELDS = tuple(f.name for f in fields(TreeBranch))
#: a branch's fields in :data:`_BRANCH_FIELDS` order (:meth:`Tree.__getstate__`)
_BRANCH_ROW = operator.attrgetter(*_BRANCH_FIELDS)


def _branches(*columns: list) -> list[TreeBranch]:
    """TreeBranch records from field columns (in field order), without the per-field cost.

    A frozen dataclass's ``__init__`` sets each field through ``object.__setattr__``;
    filling the instance dictionary at once gives equal objects (same fields, equality,
    hash, pickling) in half the time. TreeBranch has no ``__post_init__`` to skip.
    """
    new = object.__new__
    out = []
    for rec in zip(*columns, strict=True):
        b = new(TreeBranch)
        b.__dict__.update(zip(_BRANCH_FIELDS, rec, strict=True))
        out.append(b)
    return out


def build_tree(grown: GrownTree, *, density_kg_m3: float, seed: Any, species: str,
               info: dict | None = None) -> Tree:
    """Assemble a :class:`Tree` from the grown stems.

    Parameters
    ----------
    grown : GrownTree
        Output of :func:`headopt.trees.generator.grow_tree`.
    density_kg_m3 : float
        Green wood density [kg/m³].
    seed : Any
        The seed recorded in the outputs.
    species : str
        Name recorded in the outputs.
    info : dict, optional
        Extra JSON-ready fields recorded in the outputs.
    """
    trunk = grown.levels[0]
    p = trunk.points[0]
    # node-to-node lengths of every stem: arc lengths and frustum volumes share them
    h_levels = [np.linalg.norm(np.diff(lv.points, axis=1), axis=2) for lv in grown.levels]
    arc = [np.concatenate([np.zeros((lv.count, 1)), np.cumsum(h, axis=1)], axis=1)
           for lv, h in zip(grown.levels, h_levels, strict=True)]
    s = arc[0][0]
    radius = trunk.radius[0]
    lobe = rules.lobed_area_factor(int(grown.params["Lobes"]), grown.params["LobeDepth"])
    vol_levels = [_stem_volumes(lv, h) for lv, h in zip(grown.levels, h_levels, strict=True)]
    trunk_volume = float(vol_levels[0].sum() * lobe)
    branch_volume = float(sum(v.sum() for v in vol_levels[1:]))
    height = float(trunk.points[..., 2].max() - p[0, 2])
    dbh = 2.0 * float(np.interp(min(BREAST_HEIGHT_M, s[-1]), s, radius))
    id0 = np.array([lv.id0 for lv in grown.levels])
    cols: dict[str, list[np.ndarray]] = {k: [] for k in (
        "gid", "parent", "level", "pos", "az", "ins", "diam", "length", "fork", "height",
        "dir", "vol")}
    for li, lv in enumerate(grown.levels):
        rows = np.arange(1 if li == 0 else 0, lv.count)  # every stem but the main trunk
        if rows.size == 0:
            continue
        f = lv.first[rows]
        fork = lv.clone_of[rows] >= 0
        pos = np.zeros(rows.size)
        pdir = np.zeros((rows.size, 3))
        parent_gid = np.zeros(rows.size, dtype=int)
        # a fork's parent is the stem it split from, at the split node
        c = np.nonzero(fork)[0]
        if c.size:
            prow, fc = lv.clone_of[rows[c]], f[c]
            pos[c] = arc[li][prow, fc]
            pdir[c] = lv.points[prow, fc] - lv.points[prow, np.maximum(fc - 1, 0)]
            parent_gid[c] = prow + lv.id0
        # a branch's parent is at its offset, on the parent's polyline
        nf = np.nonzero(~fork)[0]
        if li == 0 and nf.size:  # another trunk of a many-trunk tree (Arbaro 0Branches)
            sep = nf[lv.parent[rows[nf]] < 0]
            pos[sep] = 0.0
            pdir[sep] = (0.0, 0.0, 1.0)
            parent_gid[sep] = -1
            nf = nf[lv.parent[rows[nf]] >= 0]
        if nf.size:
            gid_p = lv.parent[rows[nf]]
            pli_all = np.searchsorted(id0, gid_p, side="right") - 1
            for pli in np.unique(pli_all).tolist():
                sel = nf[pli_all == pli]
                plv = grown.levels[pli]
                prow = lv.parent[rows[sel]] - plv.id0
                fidx = lv.offset[rows[sel]] / (plv.length[prow] / plv.segments) * plv.sub
                i0 = np.minimum(np.maximum(np.floor(fidx), 0), plv.points.shape[1] - 2).astype(int)
                fr = fidx - i0
                pos[sel] = arc[pli][prow, i0] * (1 - fr) + arc[pli][prow, i0 + 1] * fr
                pdir[sel] = plv.points[prow, i0 + 1] - plv.points[prow, i0]
                parent_gid[sel] = lv.parent[rows[sel]]
        # the sums below are those of numpy.linalg.norm and of ``@`` on 3-vectors
        pdir = pdir / np.maximum(np.sqrt((pdir * pdir).sum(axis=1)), 1e-12)[:, None]
        direction = lv.base_dir[rows]
        dn = direction / np.maximum(np.sqrt((direction * direction).sum(axis=1)),
                                    1e-12)[:, None]
        cos_ins = (dn * pdir).sum(axis=1)
        radial = dn - cos_ins[:, None] * pdir
        cols["gid"].append(rows + lv.id0)
        cols["parent"].append(parent_gid)
        cols["level"].append(np.full(rows.size, lv.level))
        cols["pos"].append(pos)
        cols["az"].append(np.arctan2(radial[:, 1], radial[:, 0]))
        cols["ins"].append(np.arccos(np.minimum(np.maximum(cos_ins, -1.0), 1.0)))
        cols["diam"].append(2.0 * lv.radius[rows, f])
        cols["length"].append(arc[li][rows, -1] - arc[li][rows, f])
        cols["fork"].append(fork)
        cols["height"].append(lv.points[rows, f, 2] - p[0, 2])
        cols["dir"].append(dn)
        cols["vol"].append(vol_levels[li][rows])
    branches: list[TreeBranch] = []
    dirs = np.zeros((0, 3))  # one row per branch: pickled as one array, not n small ones
    own: dict[int, float] = {}
    if cols["gid"]:
        col = {k: np.concatenate(v) for k, v in cols.items()}
        par, perp = branch_axes(col["diam"], col["ins"])
        gids = col["gid"].tolist()
        branches = _branches(
            gids, col["parent"].tolist(), col["level"].tolist(), col["pos"].tolist(),
            col["az"].tolist(), col["ins"].tolist(), col["diam"].tolist(),
            col["length"].tolist(), par.tolist(), perp.tolist(), col["fork"].tolist(),
            col["height"].tolist())
        dirs = col["dir"]
        own = dict(zip(gids, col["vol"].tolist(), strict=True))
    extra = dict(info or {})
    extra["_branch_dirs"] = dirs
    extra["_branch_own_volume"] = own
    if cols["gid"]:  # the branches' parent, index, position, length and own volume
        extra["_branch_columns"] = tuple(col[k] for k in ("parent", "gid", "pos", "length",
                                                          "vol"))
    extra.setdefault("section_axes_from", "headopt.laws.delimbing.branch_section_axes")
    return Tree(height, dbh, trunk_volume, trunk_volume * density_kg_m3, grown.sweep_cm_per_m,
                s, p.copy(), radius.copy(), branches, branch_volume, float(density_kg_m3),
                seed, species, grown, extra)
