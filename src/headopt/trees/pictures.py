"""Pictures of a generated tree: its triangle mesh (``.obj``, ``.ply``) and its figure.

:meth:`headopt.trees.Tree.write_mesh` and :meth:`~headopt.trees.Tree.write_png` call
these.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from headopt.trees import rules

__all__ = ["tubes", "write_mesh", "write_png"]


def tubes(tree, sides=(16, 6, 4, 3)):
    """The tree's stems as tubes: vertices (n, 3) [m] and triangles (m, 3)."""
    verts, faces = [], []
    nv = 0
    lobes = int(tree.grown.params["Lobes"])
    depth = tree.grown.params["LobeDepth"]
    for lv in tree.grown.levels:
        n = sides[min(lv.level, len(sides) - 1)]
        ang = 2 * np.pi * np.arange(n) / n
        factor = rules.lobe_factor(ang, lobes, depth) if lv.level == 0 else np.ones(n)
        for r in range(lv.count):
            p = lv.points[r, lv.first[r]:]
            rad = lv.radius[r, lv.first[r]:]
            if p.shape[0] < 2:
                continue
            t = np.gradient(p, axis=0)
            t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
            helper = np.where(np.abs(t[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
            u = np.cross(t, helper)
            u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
            w = np.cross(t, u)
            ring = (p[:, None, :] + (rad[:, None] * factor[None, :])[..., None]
                    * (np.cos(ang)[None, :, None] * u[:, None, :]
                       + np.sin(ang)[None, :, None] * w[:, None, :]))
            k = p.shape[0]
            verts.append(ring.reshape(-1, 3))
            i = np.arange(k - 1)[:, None]
            j = np.arange(n)[None, :]
            a = nv + i * n + j
            b = nv + i * n + (j + 1) % n
            c = a + n
            e = b + n
            faces.append(np.stack([a, b, e], -1).reshape(-1, 3))
            faces.append(np.stack([a, e, c], -1).reshape(-1, 3))
            nv += k * n
    return np.vstack(verts), np.vstack(faces)


def write_mesh(tree, path: str | os.PathLike) -> Path:
    """:meth:`headopt.trees.Tree.write_mesh`: ``.obj`` (Wavefront) or ``.ply`` (ASCII)."""
    path = Path(path)
    v, f = tubes(tree)
    if path.suffix.lower() == ".obj":
        with open(path, "w", encoding="ascii") as fh:
            fh.write(f"# headopt tree {tree.species} seed {tree.seed}; units m; z up\n")
            np.savetxt(fh, v, fmt="v %.5f %.5f %.5f")
            np.savetxt(fh, f + 1, fmt="f %d %d %d")
    elif path.suffix.lower() == ".ply":
        with open(path, "w", encoding="ascii") as fh:
            fh.write("ply\nformat ascii 1.0\ncomment headopt tree, units m\n"
                     f"element vertex {len(v)}\nproperty float x\nproperty float y\n"
                     f"property float z\nelement face {len(f)}\n"
                     "property list uchar int vertex_indices\nend_header\n")
            np.savetxt(fh, v, fmt="%.5f %.5f %.5f")
            np.savetxt(fh, np.column_stack([np.full(len(f), 3), f]), fmt="%d %d %d %d")
    else:
        raise ValueError(f"write_mesh: path {str(path)!r} must end in .obj or .ply")
    return path


def write_png(tree, path: str | os.PathLike, *, dpi: int = 110) -> Path:
    """:meth:`headopt.trees.Tree.write_png`: two side views, the trunk's sweep and taper."""
    # matplotlib loads only when a tree is drawn: headopt.trees is on the command
    # line's start-up path
    from matplotlib.collections import LineCollection

    from headopt._figures import subplots

    path = Path(path)
    fig, axes = subplots(1, 4, figsize=(15, 7.5),
                             gridspec_kw={"width_ratios": [3, 3, 1.3, 1.3]})
    colours = ["#5b3a1e", "#7a5230", "#4f7f3a", "#7fae5b"]
    for ax, (ia, name) in zip(axes[:2], ((0, "x"), (1, "y")), strict=True):
        for lv in reversed(tree.grown.levels):
            segs, widths = [], []
            for r in range(lv.count):
                p = lv.points[r, lv.first[r]:]
                rad = lv.radius[r, lv.first[r]:]
                if lv.level == 0:
                    continue
                segs.append(p[:, [ia, 2]])
                widths.append(max(rad[0] * 2 * 40, 0.3))
            if segs:
                ax.add_collection(LineCollection(segs, linewidths=widths,
                                                 colors=colours[min(lv.level, 3)],
                                                 alpha=0.85, capstyle="round"))
        trunk = tree.grown.levels[0]
        for r in range(trunk.count):
            p = trunk.points[r, trunk.first[r]:]
            rad = trunk.radius[r, trunk.first[r]:]
            ax.fill(np.r_[p[:, ia] - rad, (p[:, ia] + rad)[::-1]],
                    np.r_[p[:, 2], p[::-1, 2]], color=colours[0], lw=0)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xlabel(f"{name} [m]")
        ax.set_ylabel("height z [m]")
        ax.set_title(f"side view, looking along {'y' if ia == 0 else 'x'}")
        ax.grid(alpha=0.3)
    pl = tree.planar(0.0, whole=True)
    pl90 = tree.planar(np.pi / 2, whole=True)
    axes[2].plot(100 * pl.offset, pl.s, label="in x-z plane")
    axes[2].plot(100 * pl90.offset, pl90.s, label="in y-z plane")
    axes[2].set_xlabel("centreline offset from chord [cm]")
    axes[2].set_ylabel("along trunk axis [m]")
    axes[2].set_title(f"sweep {tree.sweep_cm_per_m:.2f} cm/m")
    axes[2].legend(fontsize=8)
    axes[2].grid(alpha=0.3)
    axes[3].plot(200 * tree.stem_radius, tree.stem_s, color=colours[0])
    for b in tree.branches_of_trunk():
        axes[3].plot([0, 100 * b.diameter_m], [b.position_m] * 2, color=colours[2], lw=1)
    if tree.stem_end is not None:
        for ax in axes[2:]:
            ax.axhline(tree.stem_end.position_m, color="#b22222", ls="--", lw=1)
        axes[3].annotate(f"stem end: {tree.stem_end.reason}",
                         (0.0, tree.stem_end.position_m), color="#b22222", fontsize=8,
                         xytext=(2, 3), textcoords="offset points")
    axes[3].set_xlabel("trunk / branch diameter [cm]")
    axes[3].set_title("taper, branches")
    axes[3].grid(alpha=0.3)
    seed = tree.seed.get("entropy", tree.seed) if isinstance(tree.seed, dict) else tree.seed
    forks = sum(b.is_fork and b.level == 0 for b in tree.branches)
    fig.suptitle(f"{tree.species} (seed {seed}): height {tree.height_m:.1f} m, "
                 f"DBH {100 * tree.dbh_m:.1f} cm, trunk {tree.volume_m3:.2f} m³ / "
                 f"{tree.mass_kg:.0f} kg green, {len(tree.branches_of_trunk())} branches "
                 f"on the trunk, {forks} codominant stem(s); leaves not drawn")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    return path
