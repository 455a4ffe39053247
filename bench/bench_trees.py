"""Speed of the tree generator against the three targets of issue 3.

Run: ``python bench/bench_trees.py`` (``--quick`` for fewer repetitions).
"""

from __future__ import annotations

import sys
import time

from headopt.trees import generate_population, generate_tree, load_species


def _per_call(fn, repeats: int) -> float:
    fn(0)  # warm-up (imports, caches)
    t0 = time.perf_counter()
    for i in range(repeats):
        fn(i + 1)
    return (time.perf_counter() - t0) / repeats


def run(quick: bool = False) -> list[dict]:
    oak = load_species("oak")
    reps = 10 if quick else 50
    fast = _per_call(lambda s: generate_tree(oak, s, levels=2), reps)
    full = _per_call(lambda s: generate_tree(oak, s, levels=3), 3 if quick else 10)
    n = 100 if quick else 1000
    t0 = time.perf_counter()
    generate_population(oak, n, 7, levels=2)
    pop = (time.perf_counter() - t0) * (1000 / n)
    return [
        {"name": "oak trunk + first-level branches, per tree", "value": 1000 * fast,
         "unit": "ms", "target": 20.0, "meets_target": fast < 0.020,
         "peer": "Arbaro (Java) builds a full tree in about a second"},
        {"name": "oak, full 3 levels, per tree", "value": full, "unit": "s", "target": 0.5,
         "meets_target": full < 0.5, "peer": None},
        {"name": "1000 trunks with first-level branches (extrapolated from "
                 f"{n})" if quick else "1000 trunks with first-level branches",
         "value": pop, "unit": "s", "target": 20.0, "meets_target": pop < 20.0,
         "peer": None},
    ]


if __name__ == "__main__":
    for rec in run(quick="--quick" in sys.argv):
        flag = "OK " if rec["meets_target"] else "MISS"
        print(f"[{flag}] {rec['name']}: {rec['value']:.3g} {rec['unit']} "
              f"(target < {rec['target']} {rec['unit']})")
