"""A population of stems through the reduced model at once: :func:`simulate_many`.

Each stem is fed as :func:`headopt.sim.simulate` feeds it (one pass, or log by log for a
harvested stem: :func:`headopt.sim.bucking.log_feed`), and the stems advance side by
side: every round sets up the next feed of each stem still feeding (its log, or its
only pass), runs all their step loops in one compiled call
(:func:`headopt.sim.reduced.batch.run_prepared`) and hands each stem its feed's result.
A stem's result is the one :func:`headopt.sim.simulate` gives it alone (the runs share
nothing but the call), whatever the batch, the number of threads and the number of
worker processes; only ``meta["wall_time_s"]`` differs (a feed's share of its round's
loop).

With ``workers`` > 1 the stems are split by their length into that many shares: this
process feeds one share while joblib's loky workers (kept between calls) feed the
others, so on 2 cores a population takes about 0.6 of its time once the workers have
started (a new worker imports the simulator and loads its compiled loops, ~2-3 s).
"""

from __future__ import annotations

import contextlib
import gc
import pickle
import time
from collections.abc import Mapping, Sequence
from typing import Any

from headopt.head.model import HarvesterHead, load_head
from headopt.sim.api import _parameter_set, _stem_feed, as_trunk, checked_feed, feed_setup
from headopt.sim.core.scene import prepare_tables_together
from headopt.sim.reduced.batch import run_prepared
from headopt.sim.reduced.run import (
    feed_tables_together,
    finish_reduced,
    prepare_reduced,
    run_reduced,
    table_pairs,
)
from headopt.sim.result import Settings, SimulationResult, StallPolicy, failed_result

__all__ = ["simulate_many"]

#: The errors a run's set-up, loop or tables may raise that fail the run (as in
#: :func:`headopt.sim.simulate`) rather than the batch.
_RUN_ERRORS = (ArithmeticError, ValueError)


def _each(value: Any, n: int, what: str, scalar: type | tuple) -> list:
    """``value`` once per stem: a sequence of ``n``, or one value for all."""
    if isinstance(value, scalar) or not isinstance(value, Sequence):
        return [value] * n
    if len(value) != n:
        raise ValueError(f"{what}: expected one per stem ({n}), got {len(value)}")
    return list(value)


class _Stem:
    """One stem's feed in a batch: its generator, head, options and pending request."""

    __slots__ = ("feed", "head", "options", "policy", "request", "result", "tables")

    def __init__(self, feed, head, options, policy) -> None:
        self.feed, self.head, self.options, self.policy = feed, head, options, policy
        self.request = self.result = None
        #: the cutting tables its feeds used, by (knife component, diameter, angle): its
        #: later logs' branches are its first log's, whatever the shared cache kept
        self.tables: dict[tuple[str, float, float], object] = {}

    def recall_tables(self, scene, pairs) -> bool:
        """Give ``scene`` the tables of ``pairs`` this stem's feeds have used already.

        True if it had them all (then ``scene`` holds none this stem does not keep).
        """
        branches = scene.trunk.branches
        tables, every = self.tables, True
        for i, comp in pairs:
            b = branches[i]
            tab = tables.get((comp, float(b.diameter), float(b.insertion_angle)))
            if tab is not None:
                scene.tables.setdefault((i, comp), tab)
            else:
                every = False
        return every

    def keep_tables(self, scene) -> None:
        """Remember the tables ``scene`` holds (for this stem's next feeds)."""
        branches = scene.trunk.branches
        for (i, comp), tab in scene.tables.items():
            b = branches[i]
            self.tables[(comp, float(b.diameter), float(b.insertion_angle))] = tab

    def advance(self, value=None, error: BaseException | None = None) -> bool:
        """Send the last feed's result (or raise its error) in; False once done."""
        try:
            if error is not None:
                self.request = self.feed.throw(error)
            elif self.request is None and value is None:
                self.request = next(self.feed)
            else:
                self.request = self.feed.send(value)
        except StopIteration as stop:
            self.request, self.result = None, stop.value
            return False
        return True


def _round(stems: list[_Stem], threads: int) -> None:
    """Set up, run and hand back the pending feed of each stem in ``stems``."""
    ready, jobs = [], []
    for stem in stems:
        while stem.request is not None:
            try:
                scene, settings, meta = feed_setup(stem.head, *stem.request, **stem.options,
                                                   stall_policy=stem.policy)
            except Exception as exc:  # noqa: BLE001 - the stem's feed decides, as alone
                stem.advance(error=exc)
                continue
            ready.append(stem)
            jobs.append((scene, settings, meta))
            break
    prepared, results = [], [None] * len(jobs)
    # every cutting table the round needs, one law evaluation per knife and coefficients
    pairs = [table_pairs(scene) for scene, _, _ in jobs]
    known = [stem.recall_tables(scene, p)
             for (scene, _, _), stem, p in zip(jobs, ready, pairs, strict=True)]
    prepare_tables_together([(job[0], p) for job, p, had in zip(jobs, pairs, known, strict=True)
                             if not had])
    for (scene, _, _), stem, had in zip(jobs, ready, known, strict=True):
        if not had:  # a stem that had them all keeps them already
            stem.keep_tables(scene)
    # the feed tables of every scene of one head together (each as it alone gets them)
    try:
        feeds = feed_tables_together([scene for scene, _, _ in jobs])
    except _RUN_ERRORS:  # one scene's tables raise: each made alone, as simulate makes it
        feeds = [None] * len(jobs)
    for k, ((scene, settings, meta), stem) in enumerate(zip(jobs, ready, strict=True)):
        try:
            prepared.append((k, prepare_reduced(scene, settings, stem.policy, feeds[k])))
        except _RUN_ERRORS as exc:
            results[k] = _failure(exc, meta)
    t0 = time.perf_counter()
    try:
        run_prepared([p for _, p in prepared], threads)
    except _RUN_ERRORS:  # one stem's loop raised: each one alone, as simulate runs it
        for k, _ in prepared:
            scene, settings, meta = jobs[k]
            try:
                results[k] = run_reduced(scene, settings, ready[k].policy, meta)
            except _RUN_ERRORS as exc:
                results[k] = _failure(exc, meta)
        prepared = []
    share = (time.perf_counter() - t0) / max(len(prepared), 1)
    for k, p in prepared:
        try:
            results[k] = finish_reduced(p, jobs[k][2])
        except _RUN_ERRORS as exc:
            results[k] = _failure(exc, jobs[k][2])
    for stem, res in zip(ready, results, strict=True):
        stem.advance(checked_feed(res, share))


#: The youngest generation's collection threshold during a batch (Python's default is 700
#: allocations): a batch allocates many short-lived arrays and records, none in cycles.
_YOUNG_THRESHOLD = 20_000


@contextlib.contextmanager
def _collector_aside():
    """The cyclic garbage collector kept off the objects made before a batch, while it runs.

    A full collection scans every tracked object of the process (some 200,000 in a study,
    most of them the libraries'), 0.1-0.4 s each on 2 cores, and one fell in about one
    batch of 48 bucked stems in three. The objects that exist at the batch's start are
    frozen (:func:`gc.freeze`), so a collection in the batch scans only the batch's own,
    and the youngest generation is collected less often (:data:`_YOUNG_THRESHOLD`); both
    are put back at the end. Nothing is left uncollected for longer than the batch, and
    no number depends on it. A process that froze objects itself, or runs without the
    collector, is left as it is.
    """
    if not gc.isenabled() or gc.get_freeze_count():
        yield
        return
    threshold = gc.get_threshold()
    gc.freeze()
    gc.set_threshold(max(threshold[0], _YOUNG_THRESHOLD), *threshold[1:])
    try:
        yield
    finally:
        gc.set_threshold(*threshold)
        gc.unfreeze()


def _failure(exc: BaseException, meta: dict[str, Any]) -> SimulationResult:
    return failed_result(f"numerical failure: {type(exc).__name__}: {exc}", meta)


def simulate_many(head: HarvesterHead | str | Sequence, trunks: Sequence, *,
                  feed_speed: float | Sequence[float], drive: str = "torque_limited",
                  dt: float | None = None,
                  params: Mapping[str, float] | str | Sequence = "paper_reference",
                  settings: Settings | None = None, stall_policy: StallPolicy | None = None,
                  threads: int = 1, workers: int = 1) -> list[SimulationResult]:
    """The reduced model on many stems at once; each stem's result as ``simulate`` gives it.

    Parameters
    ----------
    head : HarvesterHead, str or sequence of them
        One head for all stems, or one per stem (e.g. each with its own clamp pressure).
    trunks : sequence
        The stems (each a ``TrunkProfile``, ``PlanarTrunk`` or ``Tree``), fed butt first.
    feed_speed : float or sequence of float
        Commanded feed speed [m/s], one for all or one per stem.
    drive, dt, settings, stall_policy
        As for :func:`headopt.sim.simulate` (the same for every stem).
    params : mapping, str or sequence of them
        Wood and cutting parameters, one set for all or one per stem.
    threads : int
        Numba threads sharing each round's step loops (1: one after the other).
    workers : int
        Processes feeding the stems (1: this one alone). The stems are shared out by
        length; the results do not depend on it.

    Returns
    -------
    list of SimulationResult
        In the order of ``trunks``.
    """
    n = len(trunks)
    heads = [load_head(h) if isinstance(h, str) else h
             for h in _each(head, n, "head", (str, HarvesterHead))]
    speeds = _each(feed_speed, n, "feed_speed", (int, float))
    sets = [_parameter_set(p) if isinstance(p, str) else p
            for p in _each(params, n, "params", (str, Mapping))]
    settings = (settings or Settings(dt=dt)).for_model("reduced")
    if int(workers) != workers or workers < 1:
        raise ValueError(f"simulate_many: workers must be an integer >= 1, got {workers!r}")
    shares = _shares([_length(t) for t in trunks], int(workers))
    if len(shares) < 2:
        return _share(heads, trunks, speeds, sets, drive, settings, stall_policy, threads)
    parts = [([heads[i] for i in sh], [trunks[i] for i in sh], [speeds[i] for i in sh],
              [sets[i] for i in sh], drive, settings, stall_policy, threads) for sh in shares]
    from joblib import Parallel, delayed  # the workers start on the first such call

    # joblib's loky workers (the pool its other calls share, idle workers kept 300 s) take
    # the other shares at once while this process feeds its own. Their stems are pickled
    # here first: joblib's dispatch thread then sends bytes, and does not pickle them
    # against this process's share for the interpreter
    blobs = [pickle.dumps(part, protocol=pickle.HIGHEST_PROTOCOL) for part in parts[1:]]
    others = Parallel(n_jobs=len(parts), backend="loky", return_as="generator")(
        delayed(_pickled_share)(blob) for blob in blobs)
    try:
        results = [_share(*parts[0]), *others]
    finally:
        others.close()
    out: list[Any] = [None] * n
    for share, got in zip(shares, results, strict=True):
        for i, res in zip(share, got, strict=True):
            out[i] = res
    return out


def _length(trunk) -> float:
    """A stem's length [m] (its share of a batch's work), 1 if it has none."""
    s = getattr(trunk, "stem_s", None)
    if s is None:
        s = getattr(trunk, "s", None)
    return float(s[-1] - s[0]) if s is not None and len(s) else 1.0


def _shares(lengths: Sequence[float], workers: int) -> list[list[int]]:
    """The stems' indices in ``workers`` shares of about equal length (each in order).

    Longest first, each to the share with the least so far (ties to the first share,
    which this process feeds); empty shares are dropped.
    """
    totals = [0.0] * workers
    shares: list[list[int]] = [[] for _ in range(workers)]
    for i in sorted(range(len(lengths)), key=lambda k: -lengths[k]):
        w = min(range(workers), key=totals.__getitem__)
        shares[w].append(i)
        totals[w] += lengths[i]
    return [sorted(sh) for sh in shares if sh]


def _pickled_share(blob: bytes) -> list[SimulationResult]:
    """:func:`_share` of its pickled arguments (a worker's share of a batch)."""
    return _share(*pickle.loads(blob))


def _share(heads, trunks, speeds, sets, drive, settings, stall_policy,
           threads) -> list[SimulationResult]:
    """One process's share of :func:`simulate_many` (its arguments one per stem)."""
    with _collector_aside():
        return _simulated(heads, trunks, speeds, sets, drive, settings, stall_policy, threads)


def _simulated(heads, trunks, speeds, sets, drive, settings, stall_policy,
               threads) -> list[SimulationResult]:
    """:func:`simulate_many`'s batch, its arguments resolved (one per stem)."""
    stems = []
    for h, trunk, speed, par in zip(heads, trunks, speeds, sets, strict=True):
        trunk_p = as_trunk(trunk).held()
        options = {"feed_speed": speed, "fidelity": "reduced", "drive": drive,
                   "params": par, "settings": settings}
        policy = StallPolicy.of_head(h) if stall_policy is None else stall_policy
        stem = _Stem(_stem_feed(h, trunk_p, settings), h, options, policy)
        stem.advance()
        stems.append(stem)
    while True:
        pending = [s for s in stems if s.request is not None]
        if not pending:
            break
        _round(pending, threads)
    return [s.result for s in stems]
