"""Populations through the reduced model at once (``headopt.sim.simulate_many``) beside
today's route, one ``simulate`` per stem.

Two figures, each beside the one-stem route on the same inputs in the same process:

* **48 bucked stems**: the as-harvested oaks of ``studies/reference_delimbing.yaml``
  (seed 20261213, sweep class 2-4, first-level branches, the oak preset's harvest rule),
  reduced model, reference head, 4 m/s, default settings, fed log by log; the trees are
  grown before the clock starts (their ``Tree`` objects are passed, so the stem's
  conversion to a trunk is timed). Each repeat forgets the cutting tables first (new
  stems: their tables are built inside the timed call, as for a new population), and a
  second figure keeps them (the same stems again). Target < 0.5 s. Beside them the same
  batch shared between this process and one loky worker (``simulate_many(workers=2)``,
  the worker started and warmed before the clock starts, its tables forgotten too),
  timed by the wall clock: what a population costs on the 2 cores.
* **10,000 reduced simulations with a new as-harvested oak and sampled inputs per
  sample** (target < 120 s on 2 cores): ``uq.run_monte_carlo`` of the reduced simulator
  model on 2 loky workers over the design card's inputs (sigma_perp, sigma_par and the
  k's drawn jointly from the reference fallback distributions) and a tree seed, the oak
  grown per sample with first-level branches and its harvest rule (bucked); a sample of
  ``n`` projected to 10,000 with ``--quick``, a real 10,000-sample study without it; the
  point model (one simulation per sample, projected from 192) beside the batch (a chunk
  of samples at once); both give the same outputs on 64 samples (checked).

Times are ``time.process_time`` of this process for the one-process stems and the wall
clock for the 2-worker stems and the parallel study; the 1-minute load average is
recorded beside each figure (the machine's 2 cores are shared).

Run: ``python bench/bench_batch.py`` (``--quick``: fewer repeats and samples).
"""

from __future__ import annotations

import statistics
import time

from _report import header, line, load_average, parser, record_below


def _stems(n: int):
    from headopt.trees import generate_population

    return generate_population("oak", n, 20261213, levels=2, sweep_class="2-4", harvest=True)


def _forget_tables(hold: float = 0.0) -> int:
    """Forget the cutting tables (in this process, or in a worker it is sent to).

    Returns the process id; ``hold`` [s] keeps the worker busy so that a second such task
    goes to the other worker.
    """
    import os

    from headopt.sim.core import scene

    scene._TABLE_CACHE.clear()
    time.sleep(hold)
    return os.getpid()


def _forget_workers_tables() -> None:
    """Forget the cutting tables in both loky workers of ``simulate_many(workers=2)``."""
    from joblib import Parallel, delayed

    for _ in range(5):
        pids = Parallel(n_jobs=2, backend="loky")(delayed(_forget_tables)(0.3)
                                                  for _ in range(2))
        if len(set(pids)) == 2:
            return
    raise RuntimeError("bench_batch: could not reach both workers to forget their tables")


def bench_stems(quick: bool) -> list[dict]:
    """48 bucked stems: one ``simulate`` each, one ``simulate_many``, and one on 2 workers."""
    from headopt.sim import simulate, simulate_many

    stems = _stems(48)
    head = "kesla25rh_like"
    simulate_many(head, stems[:2], feed_speed=4.0)  # warm-up: compilation, caches
    simulate(head, stems[0], feed_speed=4.0, fidelity="reduced")
    for _ in range(2):  # the worker started, its loops loaded and run once
        simulate_many(head, stems, feed_speed=4.0, workers=2)
    got: dict[str, list[float]] = {k: [] for k in ("one_fresh", "many_fresh", "one_kept",
                                                    "many_kept", "two_fresh", "two_kept")}
    loads = []

    def two_workers():
        return simulate_many(head, stems, feed_speed=4.0, workers=2)

    for r in range(2 if quick else 5):
        routes = [("one", lambda: [simulate(head, s, feed_speed=4.0, fidelity="reduced")
                                   for s in stems]),
                  ("many", lambda: simulate_many(head, stems, feed_speed=4.0)),
                  ("two", two_workers)]
        for name, call in routes if r % 2 == 0 else routes[::-1]:
            _forget_tables()
            _forget_workers_tables()
            clock = time.perf_counter if name == "two" else time.process_time
            for kept in ("fresh", "kept"):
                t0 = clock()
                call()
                got[f"{name}_{kept}"].append(clock() - t0)
        loads.append(load_average())
    med = {k: statistics.median(v) for k, v in got.items()}
    for k, v in got.items():
        print(f"  48 bucked stems, {k:10s}: median {v and med[k]:.3f} s "
              f"[{min(v):.3f} - {max(v):.3f}] = {1e3 * med[k] / 48:.1f} ms per stem")
    load = statistics.median(loads)
    return [record_below("48 bucked stems of the reduced model, new stems (batch, one process,"
                         " CPU time)", med["many_fresh"], "s", 0.5,
                         f"one simulate per stem {med['one_fresh']:.3f} s",
                         per_stem_ms=1e3 * med["many_fresh"] / 48, load_average=load),
            record_below("48 bucked stems of the reduced model, tables kept (batch, one "
                         "process, CPU time)", med["many_kept"], "s", 0.5,
                         f"one simulate per stem {med['one_kept']:.3f} s",
                         per_stem_ms=1e3 * med["many_kept"] / 48, load_average=load),
            record_below("48 bucked stems of the reduced model, new stems (batch on 2 "
                         "workers, wall clock)", med["two_fresh"], "s", 0.5,
                         f"one process {med['many_fresh']:.3f} s CPU",
                         per_stem_ms=1e3 * med["two_fresh"] / 48, load_average=load)]


def bench_uq(quick: bool) -> list[dict]:
    """10,000 reduced simulations with a new as-harvested oak and sampled inputs."""
    from headopt import uq
    from headopt.uq import models
    from headopt.uq.calibrated import reference_inputs

    space = uq.InputSpace([*reference_inputs().inputs, uq.StreamSeed("tree_seed")])

    def model(batch: bool):
        return models.simulator_model("kesla25rh_like", fidelity="reduced",
                                      defaults={"feed_speed": 4.0, "species": "oak"},
                                      tree_options={"levels": 2, "harvest": True},
                                      batch=batch)

    def timed(batch: bool, n: int):
        load0 = load_average()
        t0 = time.perf_counter()
        res = uq.run_monte_carlo(model(batch), space, n, 5, workers=2, progress=False)
        wall = time.perf_counter() - t0
        label = "batch" if batch else "one simulation per sample"
        projected = wall / n * 10_000
        print(f"  {n} samples ({label}) on 2 workers: {wall:.2f} s, "
              f"{1e3 * wall / n:.1f} ms per sample wall; 10,000 "
              f"{'take' if n == 10_000 else 'would take'} {projected:.0f} s "
              f"(failed {res.n_failed}; load {load0:.2f} -> {load_average():.2f})")
        return res, projected, load0

    runs = {}
    for batch in (False, True):
        uq.run_monte_carlo(model(batch), space, 16, 99, workers=2, progress=False)  # warm-up
        runs[batch] = timed(batch, 64)
    frames = {batch: run[0].frame for batch, run in runs.items()}
    cols = [c for c in frames[True].columns if c not in ("elapsed_s", "worker", "pid")]
    same = frames[True][cols].equals(frames[False][cols])
    print(f"  outputs of the two routes on 64 samples identical: {same}")
    if quick:
        n_one = n_many = 64
        (_, p_one, _), (res, p_many, load0) = runs[False], runs[True]
    else:  # a real 10,000-sample study (its first, timed chunk in this process, as in any
        # study), beside today's route projected from 192 samples
        n_one, n_many = 192, 10_000
        _, p_one, _ = timed(False, n_one)
        res, p_many, load0 = timed(True, n_many)
    return [record_below("10,000 reduced simulations, new as-harvested oak and sampled inputs "
                         "per sample, 2 cores (batch"
                         + (", projected from 64)" if quick else ", a real 10,000-sample run)"),
                         p_many, "s", 120, f"one simulation per sample {p_one:.0f} s "
                         f"(projected from {n_one})",
                         samples=n_many, failed=res.n_failed, same_outputs=same,
                         load_average=load0)]


def run(quick: bool = False) -> list[dict]:
    """This version's figures (``headopt bench``)."""
    return bench_stems(quick) + bench_uq(quick)


def main(argv: list[str] | None = None) -> int:
    args = parser(__doc__).parse_args(argv)
    print(header("bench_batch", args.quick))
    print(f"load average at the start {load_average():.2f}")
    for rec in run(args.quick):
        print(line(rec))
    print(f"load average at the end {load_average():.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
