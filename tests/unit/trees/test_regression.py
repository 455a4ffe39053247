"""The generator gives the same trees for the same seeds as the recorded fixture.

``data/regression_trees.json`` is a regression fixture of this code (written by
``data/make_regression_fixture.py`` before the generator was made faster, issue 6), not a
measurement. Every array is compared by the SHA-256 of its bytes: bit-identical outputs,
same random draws in the same order from the same streams. Scalars (mass, volume,
sweep, planar mass properties) and the JSON record are compared with ``==``.

Fields listed in ``ROUNDING_ONLY`` may differ in the last bits because a faster route
sums in another order; they are held to ``rtol = 1e-12`` (a float64 sum of ~10^3 terms
reordered changes by at most ~n * 2^-53 ~ 1e-13 relative), on every stored sample value
and on the array's sum. The list is empty: every output is bit-identical.

Bit-identity is asserted where the fixture was written: same numpy version, machine and
SIMD dispatch (numpy's sin, cos, arccos may differ in the last bit between, e.g., AVX2
and AVX-512 builds). Elsewhere every value is held to ``rtol = 1e-9`` instead (1-ulp
differences of transcendental functions, carried through ~10^2 dependent operations of
a stem's growth, stay below ~1e-13; 1e-9 leaves room without hiding a real change, which
moves values by far more), and counts, shapes and layouts stay exact.
"""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("make_regression_fixture",
                                               HERE / "data" / "make_regression_fixture.py")
fixture = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fixture)

_DOC = json.loads(fixture.FIXTURE.read_text(encoding="utf-8"))
RECORDED = _DOC["cases"]
SAME_ENVIRONMENT = _DOC["environment"] == fixture.environment()
ROUNDING_ONLY: frozenset[str] = frozenset()
RTOL = 1e-12
RTOL_ELSEWHERE = 1e-9


def _close(a, b, rtol: float) -> bool:
    """Nested JSON values equal, floats within ``rtol``."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k], rtol) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y, rtol) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return bool(np.isclose(a, b, rtol=rtol, atol=1e-15))
    return a == b


def _compare(label: str, got: dict, want: dict, exact: bool = True) -> list[str]:
    """Every difference between two tree records; ``exact=False``: floats to RTOL_ELSEWHERE."""
    problems = []
    rounding = ROUNDING_ONLY if exact else frozenset(want["scalars"]) | set(want["arrays"])
    rtol = RTOL if exact else RTOL_ELSEWHERE
    same_meta = got["meta"] == want["meta"] if exact else _close(got["meta"], want["meta"],
                                                                 rtol)
    if not same_meta:
        keys = sorted(k for k in set(got["meta"]) | set(want["meta"])
                      if not _close(got["meta"].get(k), want["meta"].get(k), rtol))
        problems.append(f"{label}: record fields differ: {keys}")
    if got["levels"] != want["levels"]:
        problems.append(f"{label}: level layout {got['levels']} != {want['levels']}")
    for name, value in want["scalars"].items():
        new = got["scalars"][name]
        if value is None or new is None:
            if value is not new:
                problems.append(f"{label}: {name} {new!r} != {value!r}")
        elif name in rounding:
            if not np.isclose(new, value, rtol=rtol, atol=0.0):
                problems.append(f"{label}: {name} {new!r} != {value!r} (rtol {rtol})")
        elif new != value:
            problems.append(f"{label}: {name} {new!r} != {value!r}")
    if set(got["arrays"]) != set(want["arrays"]):
        problems.append(f"{label}: arrays {sorted(set(got['arrays']) ^ set(want['arrays']))}")
    for name, w in want["arrays"].items():
        g = got["arrays"].get(name)
        if g is None:
            continue
        if g["shape"] != w["shape"] or g["dtype"] != w["dtype"]:
            problems.append(f"{label}: {name} shape/dtype {g['shape']} {g['dtype']} != "
                            f"{w['shape']} {w['dtype']}")
            continue
        if g["sha256"] == w["sha256"]:
            continue
        gs, ws = np.asarray(g["sample"], float), np.asarray(w["sample"], float)
        worst = float(np.max(np.abs(gs - ws) / np.maximum(np.abs(ws), 1e-300))) if ws.size \
            else 0.0
        if name in rounding and w["dtype"] != "int64":
            if not (np.allclose(gs, ws, rtol=rtol, atol=1e-15)
                    and np.isclose(g["sum"], w["sum"], rtol=rtol, atol=1e-15)):
                problems.append(f"{label}: {name} beyond rtol {rtol} (worst sample {worst:.3g})")
        else:
            problems.append(f"{label}: {name} not bit-identical (worst sample rel. {worst:.3g})")
    return problems


@pytest.mark.parametrize("case", fixture.CASES, ids=[c[0] for c in fixture.CASES])
def test_same_seed_gives_the_recorded_tree(case):
    from headopt.trees import generate_tree

    label, spec, seed, kwargs = case
    tree = generate_tree(fixture.resolve(spec), seed, **kwargs)
    problems = _compare(label, fixture.tree_record(tree), RECORDED[label], SAME_ENVIRONMENT)
    assert not problems, "\n".join(problems)


def test_population_gives_the_recorded_trees():
    from headopt.trees import generate_population

    label, spec, root, n, kwargs = fixture.POPULATION
    trees = generate_population(fixture.resolve(spec), n, root, **kwargs)
    problems = []
    for i, tree in enumerate(trees):
        problems += _compare(f"{label}[{i}]", fixture.tree_record(tree),
                             RECORDED[f"{label}[{i}]"], SAME_ENVIRONMENT)
    assert not problems, "\n".join(problems)


def test_the_comparison_catches_a_one_ulp_change():
    """The check is not vacuous: one bit flipped in one stem point is reported."""
    from headopt.trees import generate_tree

    label, spec, seed, kwargs = fixture.CASES[0]
    tree = generate_tree(fixture.resolve(spec), seed, **kwargs)
    tree.stem_points[5, 0] = np.nextafter(tree.stem_points[5, 0], np.inf)
    problems = _compare(label, fixture.tree_record(tree), RECORDED[label])
    assert any("stem_points not bit-identical" in p for p in problems)


def test_the_tolerant_comparison_catches_a_real_change():
    """Off the fixture's machine: a change of 1e-6 relative still fails at rtol 1e-9."""
    from headopt.trees import generate_tree

    label, spec, seed, kwargs = fixture.CASES[0]
    tree = generate_tree(fixture.resolve(spec), seed, **kwargs)
    assert not _compare(label, fixture.tree_record(tree), RECORDED[label], exact=False)
    tree.stem_radius *= 1.0 + 1e-6
    problems = _compare(label, fixture.tree_record(tree), RECORDED[label], exact=False)
    assert any("stem_radius beyond rtol" in p for p in problems)

