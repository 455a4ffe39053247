"""Write ``regression_trees.json``: a regression fixture of the tree generator's outputs.

This is NOT a measurement and NOT an independent reference: it records what
``headopt.trees`` produced (at commit 983e015, before the generator was made faster,
issue 6) for a few species, seeds and options, so that later changes to the code can be
checked to give the same trees for the same seeds. Regenerate it only when a change of
the generated trees is intended::

    python tests/unit/trees/data/make_regression_fixture.py

Every array is stored with its shape, dtype, the SHA-256 of its float64/int64 bytes
(bit-identity), its sum and a sample of its values (every ``step``-th element, all of
them for arrays of at most ``SAMPLE_SIZE`` elements) written with full ``repr``
precision, so that a mismatch can still be measured.

Issue 17 (Arbaro's parameters, anchored presets) changed no recorded array or scalar: the
preset cases grow from ``presets_v1/`` (the presets as they were), and the records' meta
gained the new parameter names (``nBranchDist``, ``nDiameterMedian``...; level-0
``Branches``/``DownAngle``/``Rotate`` now take Arbaro's level-0 defaults 1/0/0, which
the generator did not use before) and the ``presets_v1/`` preset path.

The two cases from parameter mappings (``MAPPINGS``: helical stems, and upward
attraction with splits at every level) were added after the speed-up, to cover growth
routes the presets do not take; their records were checked identical, bit for bit, to
those of the original code (commit 983e015) run side by side on the same machine.
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / "regression_trees.json"
WEBER_PENN = HERE.parents[3] / "src" / "headopt" / "data" / "weber-penn" / "ca_black_oak.xml"
# the presets as they were when the cases were recorded (issue 17 changed the shipped ones)
PRESETS_V1 = HERE / "presets_v1"
SAMPLE_SIZE = 32

# (label, spec, seed, keyword arguments); the spec "ca_black_oak.xml" means WEBER_PENN
CASES: list[tuple[str, str, int, dict]] = [
    ("oak-0", "oak", 0, {"levels": 2}),
    ("oak-1", "oak", 1, {"levels": 2}),
    ("oak-2", "oak", 2, {"levels": 2}),
    ("oak-17", "oak", 17, {"levels": 2}),
    ("beech-4", "beech", 4, {"levels": 2}),
    ("chestnut-5", "chestnut", 5, {"levels": 2}),
    ("ash-6", "ash", 6, {"levels": 2}),
    ("oak-5-levels3", "oak", 5, {"levels": 3}),
    ("oak-8-sweep2-4", "oak", 8, {"levels": 2, "sweep_class": "2-4"}),
    ("ash-9-sweep>4", "ash", 9, {"levels": 2, "sweep_class": ">4"}),
    ("blackoak-1", "ca_black_oak.xml", 1, {"levels": 2}),
    ("blackoak-2-trunk-sweep<=2", "ca_black_oak.xml", 2, {"levels": 1, "sweep_class": "<=2"}),
]
# plain Weber-Penn parameter mappings, named in CASES by their key
MAPPINGS: dict[str, dict[str, float]] = {
    "helix-splits": {"Scale": 10, "Levels": 3, "1Branches": 6, "1CurveV": -45,
                     "2Branches": 4, "2CurveV": -30, "AttractionUp": 0.8, "2SegSplits": 0.7,
                     "1SegSplits": 0.4, "0SegSplits": 0.3, "0BaseSplits": 2},
    "attraction-splits": {"Scale": 12, "Levels": 3, "1Branches": 10, "2Branches": 6,
                          "AttractionUp": 1.5, "2SegSplits": 0.8, "2CurveRes": 5,
                          "0SegSplits": 0.5, "0CurveRes": 7, "1SegSplits": 0.6},
}
CASES += [("helix-splits-3", "helix-splits", 3, {"levels": 3}),
          ("attraction-splits-4", "attraction-splits", 4, {"levels": 3})]
POPULATION = ("oak-population-42", "oak", 42, 2, {"levels": 2})
PLANAR_AZIMUTHS = (0.0, 0.7)


def environment() -> dict:
    """What decides the last bits of numpy's results here: version, machine, SIMD used."""
    from numpy._core import _multiarray_umath as umath

    features = getattr(umath, "__cpu_features__", {})
    dispatch = getattr(umath, "__cpu_dispatch__", [])
    return {"numpy": np.__version__, "machine": platform.machine(),
            "simd_dispatch": sorted(f for f in dispatch if features.get(f))}


def encode_array(values) -> dict:
    """Shape, dtype, hash, sum and a value sample of one array."""
    a = np.asarray(values)
    a = a.astype(np.int64) if a.dtype.kind in "biu" else a.astype(np.float64)
    flat = np.ascontiguousarray(a).ravel()
    step = max(1, math.ceil(flat.size / SAMPLE_SIZE))
    return {"shape": list(a.shape), "dtype": str(a.dtype),
            "sha256": hashlib.sha256(flat.tobytes()).hexdigest(),
            "sum": float(flat.sum()) if flat.size else 0.0, "step": step,
            "sample": flat[::step].tolist()}


def _columns(records: list, fields: list[str]) -> dict[str, np.ndarray]:
    return {f: np.array([getattr(r, f) for r in records]) for f in fields}


def _portable(value):
    """File paths of the shipped data as ``data/...`` and of the fixture's presets as
    ``presets_v1/...`` (the record must not depend on where the repository is checked
    out)."""
    from headopt.params import data_dir

    root = str(data_dir().resolve())
    if isinstance(value, str) and value.startswith(root):
        return "data" + value[len(root):].replace("\\", "/")
    here = str(PRESETS_V1)
    if isinstance(value, str) and value.startswith(here):
        return "presets_v1" + value[len(here):].replace("\\", "/")
    if isinstance(value, dict):
        return {k: _portable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_portable(v) for v in value]
    return value


def tree_record(tree) -> dict:
    """Everything the generator decides about one tree, scalars exact, arrays encoded."""
    grown = tree.grown
    meta = _portable(tree.to_dict(include_geometry=False))
    meta.pop("branches")
    arrays: dict[str, np.ndarray] = {"stem_s": tree.stem_s, "stem_points": tree.stem_points,
                                     "stem_radius": tree.stem_radius}
    branch_fields = ["index", "parent", "level", "position_m", "azimuth_rad",
                     "insertion_angle_rad", "diameter_m", "length_m", "axis_parallel_m",
                     "axis_perpendicular_m", "is_fork", "height_m"]
    for name, col in _columns(tree.branches, branch_fields).items():
        arrays[f"branch.{name}"] = col
    dirs = tree.info["_branch_dirs"]
    arrays["branch_dirs"] = np.array(dirs).reshape(len(dirs), 3)
    own = tree.info["_branch_own_volume"]
    arrays["branch_own_volume.keys"] = np.array(sorted(own), dtype=np.int64)
    arrays["branch_own_volume.values"] = np.array([own[k] for k in sorted(own)])
    for lv in grown.levels:
        for name in ("points", "radius", "first", "length", "base_radius", "length_max",
                     "parent", "offset", "clone_of", "xaxis", "base_dir"):
            arrays[f"level{lv.level}.{name}"] = getattr(lv, name)
    scalars = {"height_m": tree.height_m, "dbh_m": tree.dbh_m, "volume_m3": tree.volume_m3,
               "mass_kg": tree.mass_kg, "branch_volume_m3": tree.branch_volume_m3,
               "sweep_cm_per_m": tree.sweep_cm_per_m, "density_kg_m3": tree.density_kg_m3,
               "scale_tree": grown.scale_tree, "base_length": grown.base_length,
               "sweep_section_m": grown.sweep_section_m}
    levels = [{"level": lv.level, "sub": lv.sub, "segments": lv.segments, "id0": lv.id0}
              for lv in grown.levels]
    planar_fields = ["position_m", "side", "diameter_m", "insertion_angle_rad", "length_m",
                     "axis_parallel_m", "axis_perpendicular_m", "mass_kg"]
    for az in PLANAR_AZIMUTHS:
        pl = tree.planar(az)
        key = f"planar{az:g}"
        arrays[f"{key}.s"] = pl.s
        arrays[f"{key}.offset"] = pl.offset
        arrays[f"{key}.radius"] = pl.radius
        for name, col in _columns(pl.branches, planar_fields).items():
            arrays[f"{key}.branch.{name}"] = col
        scalars[f"{key}.mass_kg"] = pl.mass_kg
        scalars[f"{key}.inertia_kgm2"] = pl.inertia_kgm2
        scalars[f"{key}.centre_of_mass_s_m"] = pl.centre_of_mass_m[0]
        scalars[f"{key}.centre_of_mass_offset_m"] = pl.centre_of_mass_m[1]
    return {"meta": json.loads(json.dumps(meta)), "scalars": scalars, "levels": levels,
            "arrays": {k: encode_array(v) for k, v in arrays.items()}}


def resolve(spec: str):
    """The generator input of a case's spec."""
    if spec in MAPPINGS:
        from headopt.trees import parameters_from_mapping

        return parameters_from_mapping(MAPPINGS[spec], name=spec, where=f"fixture:{spec}")
    if spec == "ca_black_oak.xml":
        return str(WEBER_PENN)
    return str(PRESETS_V1 / f"{spec}.yaml")


def build_all() -> dict:
    """Records of every case and of the population, keyed by label."""
    from headopt.trees import generate_population, generate_tree

    out = {}
    for label, spec, seed, kwargs in CASES:
        out[label] = tree_record(generate_tree(resolve(spec), seed, **kwargs))
    label, spec, root, n, kwargs = POPULATION
    for i, tree in enumerate(generate_population(resolve(spec), n, root, **kwargs)):
        out[f"{label}[{i}]"] = tree_record(tree)
    return out


def main() -> int:
    """Write the fixture file."""
    doc = {"_about": ("Regression fixture of headopt.trees outputs (generated by "
                      "tests/unit/trees/data/make_regression_fixture.py from the code "
                      "itself; not a measurement, not an independent reference)."),
           "numpy_version": np.__version__,
           "environment": environment(),
           "cases": build_all()}
    text = json.dumps(doc, indent=None, separators=(",", ":"), allow_nan=False)
    FIXTURE.write_text(text + "\n", encoding="utf-8")
    print(f"wrote {FIXTURE} ({len(text) / 1e3:.0f} kB, {len(doc['cases'])} trees)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
