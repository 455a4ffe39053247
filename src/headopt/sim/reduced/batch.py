"""Many runs of the reduced model in one compiled call.

A population (a Monte Carlo sample, a design's trees, a parameter study's grid) runs the
reduced model on many stems. :func:`run_reduced_many` sets each run up as the one-run
route does (:func:`headopt.sim.reduced.run.prepare_reduced`), runs their step loops
(one compiled call each, :func:`headopt.sim.reduced.kernel.step_loop`, or with
``threads > 1`` all in one call of :func:`headopt.sim.reduced.kernel.step_loops_parallel`
over numba's threads), and turns each one's
buffers into its result (:func:`headopt.sim.reduced.run.finish_reduced`). The runs share
nothing but the call: each result is the one the one-run route gives for the same
inputs, whatever the batch it ran in and the number of threads.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numba
from numba.typed import List

from headopt.sim.core.scene import Scene
from headopt.sim.reduced.kernel import step_loops_parallel
from headopt.sim.reduced.run import PreparedRun, _run_kernel, finish_reduced, prepare_reduced
from headopt.sim.result import Settings, SimulationResult, StallPolicy

__all__ = ["run_reduced_many", "run_prepared"]


def run_prepared(prepared: Sequence[PreparedRun], threads: int = 1) -> None:
    """Run the step loops of prepared runs (their buffers filled in place).

    One compiled call per run (``threads`` > 1: all in one call, shared among that many
    of numba's threads); runs set up with ``Settings(compiled_reduced=False)`` run in
    the interpreter one by one.
    """
    if threads <= 1 or len(prepared) < 2:
        # one compiled call per run: a call's dispatch costs less than the run's place
        # in a typed list (~20 against ~170 µs)
        for p in prepared:
            _run_kernel(p)
        return
    compiled = [p for p in prepared if p.settings.compiled_reduced]
    for p in prepared:
        if not p.settings.compiled_reduced:
            _run_kernel(p)
    if not compiled:
        return
    runs = List()
    for p in compiled:
        runs.append(p.args)
    before = numba.get_num_threads()
    numba.set_num_threads(min(int(threads), numba.config.NUMBA_NUM_THREADS))
    try:
        step_loops_parallel(runs)
    finally:
        numba.set_num_threads(before)


def run_reduced_many(jobs: Sequence[tuple[Scene, Settings, StallPolicy | None, dict[str, Any]]],
                     threads: int = 1) -> list[SimulationResult]:
    """The reduced model on each ``(scene, settings, stall_policy, meta)`` of ``jobs``.

    Returns each job's :class:`~headopt.sim.result.SimulationResult`, equal to
    :func:`headopt.sim.reduced.run.run_reduced` of the same job.
    """
    prepared = [prepare_reduced(scene, settings, policy) for scene, settings, policy, _ in jobs]
    run_prepared(prepared, threads)
    return [finish_reduced(p, job[3]) for p, job in zip(prepared, jobs, strict=True)]
