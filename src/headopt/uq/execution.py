"""Evaluation of a model over a sample set: joblib (loky or dask), store, progress.

Two model kinds:

- :class:`VectorModel`: ``function(inputs: dict[str, ndarray]) -> dict[str, ndarray]``,
  vectorised over samples (analytic c_adh and cutting-load models); evaluated in chunks
  of ``chunk_size`` samples.
- :class:`PointModel`: ``function(inputs: dict[str, value][, rng]) -> dict[str, float]``,
  one sample at a time (the simulators); if it declares ``uses_stream`` it receives a
  generator on the sample's own stream.

Chunks are blocks of the global sample index (``[c·chunk, (c+1)·chunk)``), never
derived from the worker count. Each chunk is committed to the store as it finishes. A
vector model given no chunk size has its chunks sized by time (:func:`adaptive_chunk`:
a first small chunk is timed, the others take about two seconds each), so an interrupt
loses only the chunks in flight; a study whose rest takes more than half a second is cut
into :data:`MIN_CHUNKS` chunks at least (a pool shares it), the timed chunk at most one
such share. Both rules read the samples' time and count, never the workers. Every
sample's result depends only on its inputs and its stream, never on the samples sharing
its chunk (a vector model computes each sample on its own: a requirement, tested for
headopt's models): results are bit-identical for any chunk size, any number of workers
and any backend.

A sample *fails* if its evaluation raises, returns a non-finite output, or lacks an
output; it is recorded with its reason (``status="failed"``) and counted, and the study
goes on. A vectorised chunk that raises is re-run sample by sample to find the culprits.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import importlib.metadata
import inspect
import multiprocessing
import os
import platform
import signal
import time
import traceback
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from joblib import Parallel, delayed, parallel_config

from headopt.errors import UnknownNameError
from headopt.params import closest_name
from headopt.progress import as_reporter
from headopt.uq.analysis import morris_indices, sobol_indices
from headopt.uq.inputs import InputSpace, UncertainInput, fingerprint, sample_seed_sequence
from headopt.uq.results import StudyResults
from headopt.uq.samplers import SampleSet, morris_sample, saltelli_sample, sample
from headopt.uq.store import ResultStore, evaluation_keys

__all__ = [
    "ignore_interrupts_in_worker",
    "EvaluationFailure",
    "ExecutionOptions",
    "FAILURE_KEY",
    "failure_reason",
    "VectorModel",
    "PointModel",
    "StudyResults",
    "evaluate",
    "run_monte_carlo",
    "run_sobol",
    "run_morris",
    "as_space",
]

DEFAULT_VECTOR_CHUNK = 8192
#: samples of the first, timed chunk of a vector model without a given chunk size
PROBE_CHUNK = 64
#: time one chunk of a vector model should take [s]: a chunk is stored when it finishes,
#: so an interrupt loses at most the chunks in flight (workers x this)
TARGET_CHUNK_S = 2.0
#: a vector model's chunks after its timed one: at least this many when the rest of the
#: study takes longer than :data:`SHARED_STUDY_S` (so a pool of workers shares a short
#: study instead of one worker taking it whole), and the timed chunk at most its share
MIN_CHUNKS = 8
#: time [s] of the rest of a study (by the timed chunk) beyond which it is cut into
#: :data:`MIN_CHUNKS` chunks at least
SHARED_STUDY_S = 0.5
#: a vectorised model may return, under this key, one failure reason per sample
#: (``None`` or ``""`` where the sample is fine): those samples are recorded as failed
#: with that reason, whatever their other outputs.
FAILURE_KEY = "failure_reason"


class EvaluationFailure(Exception):
    """Raised by a model to report a failed evaluation with a reason (not fatal)."""


def _callable_name(function: Callable) -> str:
    mod = getattr(function, "__module__", "") or ""
    qual = getattr(function, "__qualname__", type(function).__name__)
    return f"{mod}.{qual}" if mod else qual


@dataclass(frozen=True, eq=False)
class _ModelBase:
    function: Callable
    outputs: tuple[str, ...]
    name: str = ""
    parameters: Mapping[str, Any] = field(default_factory=dict)
    version: str = "1"
    required: tuple[str, ...] = ()
    validate: Callable[[set[str]], None] | None = None
    undefined: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        outs = (self.outputs,) if isinstance(self.outputs, str) else tuple(self.outputs)
        if not outs or len(set(outs)) != len(outs):
            raise ValueError(f"model outputs must be distinct names, got {self.outputs!r}")
        object.__setattr__(self, "outputs", outs)
        if not self.name:
            object.__setattr__(self, "name", _callable_name(self.function))
        object.__setattr__(self, "required", tuple(self.required))
        undefined = tuple(self.undefined)
        stray = [k for k in undefined if k not in outs]
        if stray:
            raise UnknownNameError("output that may be undefined", stray[0], outs)
        object.__setattr__(self, "undefined", undefined)

    def describe(self) -> dict[str, Any]:
        """JSON-able description (name, kind, outputs, fixed parameters, version).

        With ``undefined``, the outputs that may be NaN in a successful sample.
        """
        out = {"name": self.name, "kind": self.kind, "outputs": list(self.outputs),
               "parameters": dict(self.parameters), "version": self.version,
               "uses_stream": self.uses_stream}
        if self.undefined:
            out["undefined"] = list(self.undefined)
        return out

    def fingerprint(self) -> str:
        """sha256 of the description: part of every store key."""
        return fingerprint(self.describe())


@dataclass(frozen=True, eq=False)
class VectorModel(_ModelBase):
    """A model vectorised over samples.

    Parameters
    ----------
    function : callable
        ``function(inputs) -> outputs``, dicts of arrays of equal length n; it may add
        ``outputs[FAILURE_KEY]``, a reason per sample (``None`` where fine), to fail
        samples without raising.
    outputs : sequence of str
        Output names (each returned as an array of n floats).
    name : str
        Name recorded in outputs and store keys (default: the function's path).
    parameters : mapping
        Fixed parameters the function closes over (recorded and hashed, so a change
        invalidates stored results).
    version : str
        Bump when the function changes meaning.
    required : tuple of str
        Input names the function needs (checked before anything runs).
    validate : callable, optional
        ``validate(input_names)`` raises ``ValueError`` if the model cannot run on these
        inputs (checked before anything runs, so a setup error is not 10⁵ failures).
    undefined : tuple of str
        Outputs that may be NaN in a successful sample: undefined there (a simulated
        stem's per-metre KPIs where the head fed none of it). Such a sample counts in the
        other outputs' statistics and is left out of that output's, which say how many
        it was defined for; NaN in any other output fails the sample.
    """

    kind: str = field(default="vector", init=False)
    uses_stream: bool = field(default=False, init=False)


@dataclass(frozen=True, eq=False)
class PointModel(_ModelBase):
    """A model evaluated one sample at a time (simulators).

    Parameters
    ----------
    function : callable
        ``function(inputs)`` or, with ``uses_stream``, ``function(inputs, rng)``;
        ``inputs`` maps names to scalars; returns a mapping of output name to float.
        Raise :class:`EvaluationFailure` (or anything) to fail the sample with a reason.
    outputs : sequence of str
        Output names.
    name, parameters, version, required, validate, undefined
        As for :class:`VectorModel`.
    uses_stream : bool
        Pass ``numpy.random.Generator`` on the sample's own stream as second argument.
    """

    uses_stream: bool = False
    kind: str = field(default="point", init=False)


#: a UQ model: vectorised over samples, or evaluated one sample at a time
UQModel = VectorModel | PointModel


def failure_reason(exc: BaseException) -> str:
    """The failure reason recorded for a sample whose evaluation raised ``exc``."""
    if isinstance(exc, EvaluationFailure):
        return str(exc)
    frame = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
    where = f" (at {os.path.basename(frame[0].filename)}:{frame[0].lineno})" if frame else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _check_outputs(outputs: Mapping[str, Any], names: Sequence[str], n: int,
                   undefined: Sequence[str] = ()) -> tuple[np.ndarray, list[str | None]]:
    """Outputs as an n × k float matrix plus a failure reason per sample (or None).

    NaN in an output of ``undefined`` is kept as undefined, not a failure.
    """
    out = np.full((n, len(names)), np.nan)
    reasons: list[str | None] = [None] * n
    if not isinstance(outputs, Mapping):
        return out, [f"model returned {type(outputs).__name__}, expected a mapping"] * n
    declared = outputs.get(FAILURE_KEY)
    if declared is not None:
        declared = list(np.asarray(declared, dtype=object).reshape(-1))
        if len(declared) != n:
            return out, [f"{FAILURE_KEY!r} has {len(declared)} entries, expected {n}"] * n
        outputs = {k: v for k, v in outputs.items() if k != FAILURE_KEY}
    missing = [k for k in names if k not in outputs]
    if missing:
        return out, [f"model did not return output(s) {missing}"] * n
    for j, k in enumerate(names):
        try:
            col = np.asarray(outputs[k], dtype=float)
        except (TypeError, ValueError) as exc:
            return out, [f"output {k!r} is not numeric ({exc})"] * n
        if col.ndim == 0 and n == 1:
            col = col.reshape(1)
        if col.shape != (n,):
            return out, [f"output {k!r} has shape {col.shape}, expected ({n},)"] * n
        out[:, j] = col
    bad = ~np.isfinite(out)
    for j, k in enumerate(names):
        if k in undefined:
            bad[:, j] &= ~np.isnan(out[:, j])
    for i in np.flatnonzero(bad.any(axis=1)).tolist():
        which = [f"{names[j]}={float(out[i, j])!r}" for j in np.flatnonzero(bad[i]).tolist()]
        reasons[i] = "non-finite output: " + ", ".join(which)
    if declared is not None:
        for i, why in enumerate(declared):
            if why:
                reasons[i] = str(why)
                out[i] = np.nan
    return out, reasons


def _scalar(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    return v


def _vector_block(model: UQModel, values: dict[str, np.ndarray], rows: np.ndarray,
                  outputs: np.ndarray, reasons: list, elapsed: np.ndarray) -> None:
    """Evaluate rows of a chunk; if the call raises, bisect to isolate the culprits."""
    t0 = time.perf_counter()
    part = {k: v[rows] for k, v in values.items()}
    try:
        o, r = _check_outputs(model.function(part), model.outputs, len(rows),
                              model.undefined)
    except Exception as exc:  # noqa: BLE001 - a failed sample is recorded, not fatal
        if len(rows) == 1:
            reasons[int(rows[0])] = failure_reason(exc)
            elapsed[rows] = time.perf_counter() - t0
            return
        half = len(rows) // 2
        _vector_block(model, values, rows[:half], outputs, reasons, elapsed)
        _vector_block(model, values, rows[half:], outputs, reasons, elapsed)
        return
    outputs[rows] = o
    elapsed[rows] = (time.perf_counter() - t0) / len(rows)
    for j, i in enumerate(rows.tolist()):
        reasons[i] = r[j]


def ignore_interrupts_in_worker() -> None:
    """In a worker process, leave Ctrl-C to the study's own process.

    A terminal's Ctrl-C reaches the whole process group. The study's process turns it
    into a stop that keeps what is stored (and ends its workers); a loky worker hit
    between two tasks (in its memory check after the first) would print a traceback of
    its own. Called at the start of each task; does nothing in the main process.
    """
    if multiprocessing.current_process().name == "MainProcess":
        return
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # a worker thread (dask, threads): the signal is its process's
        pass


def _run_task(model: UQModel, values: dict[str, np.ndarray], index: np.ndarray,
              root_seed: int) -> tuple:
    """Evaluate one chunk; returns (index, outputs, reasons, elapsed, pid)."""
    ignore_interrupts_in_worker()
    n = len(index)
    names = model.outputs
    if model.kind == "vector":
        outputs = np.full((n, len(names)), np.nan)
        reasons = [None] * n
        elapsed = np.zeros(n)
        _vector_block(model, values, np.arange(n), outputs, reasons, elapsed)
        return index, outputs, reasons, elapsed, os.getpid()
    outputs = np.full((n, len(names)), np.nan)
    reasons = [None] * n
    elapsed = np.zeros(n)
    for i in range(n):
        t1 = time.perf_counter()
        one = {k: _scalar(v[i]) for k, v in values.items()}
        try:
            if model.uses_stream:
                rng = np.random.default_rng(sample_seed_sequence(root_seed, int(index[i])))
                res = model.function(one, rng)
            else:
                res = model.function(one)
            if isinstance(res, Mapping):
                res = {k: np.asarray(res[k], dtype=float).reshape(-1) for k in names
                       if k in res}
            o, r = _check_outputs(res, names, 1, model.undefined)
            outputs[i], reasons[i] = o[0], r[0]
        except Exception as exc:  # noqa: BLE001 - a failed sample is recorded, not fatal
            reasons[i] = failure_reason(exc)
        elapsed[i] = time.perf_counter() - t1
    return index, outputs, reasons, elapsed, os.getpid()


def as_space(inputs: InputSpace | Iterable[UncertainInput]) -> InputSpace:
    """An :class:`InputSpace` from a space or a list of inputs."""
    return inputs if isinstance(inputs, InputSpace) else InputSpace(inputs)


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("headopt", "numpy", "scipy", "pandas", "SALib", "joblib", "distributed"):
        try:
            out[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            out[pkg] = "absent"
    return out


def _check_model(model: Any, samples: SampleSet | None = None) -> None:
    if not isinstance(model, (VectorModel, PointModel)):
        raise TypeError("model must be a headopt.uq.VectorModel or PointModel (wrap a plain "
                        f"function in one), got {type(model).__name__}")
    if samples is not None:
        missing = [k for k in model.required if k not in samples.values]
        if missing:
            hints = []
            for k in missing:
                best = closest_name(k, samples.values)
                hints.append(f"{k!r}" + (f" (an input is called {best!r})" if best else ""))
            raise ValueError(f"model {model.name!r} needs input(s) {', '.join(hints)}; give "
                             "them as uncertain inputs (or Fixed) or as the model's defaults; "
                             f"inputs given: {sorted(samples.values)}")
        if model.validate is not None:
            model.validate(set(samples.values))
    if model.kind == "point":
        params = list(inspect.signature(model.function).parameters)
        need = 2 if model.uses_stream else 1
        if len(params) < need:
            raise ValueError(f"model {model.name!r}: uses_stream={model.uses_stream} needs a "
                             f"function of {need} argument(s), got {params}")


def _advance(step: Any, counts: tuple[int, int]) -> None:
    """Count a finished task's samples on the progress step: how many ok, how many failed."""
    n_task, n_failed = counts
    if n_task > n_failed:
        step.advance(n_task - n_failed, outcome="ok")
    if n_failed:
        step.advance(n_failed, outcome="failed")


#: joblib's warning when a result generator is closed early (an interrupt): the study
#: says itself what it stored, in one line
UNUSED_TASKS_WARNING = (r"\d+ tasks (have been successfully executed +but not used|which were "
                        r"still being processed by the workers have been cancelled)")


@contextlib.contextmanager
def quiet_early_close():
    """Silence joblib's warning about the tasks an interrupted generator left unused."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=UNUSED_TASKS_WARNING, category=UserWarning)
        yield


def _iterate_tasks(tasks: list[tuple], workers: int, backend: str, scheduler: Any):
    """Yield task results as they complete (serial, loky, or dask through joblib)."""
    with quiet_early_close():
        yield from _iterate_joblib(tasks, workers, backend, scheduler)


def _iterate_joblib(tasks: list[tuple], workers: int, backend: str, scheduler: Any):
    calls = (delayed(_run_task)(*t) for t in tasks)
    if scheduler is not None:
        # dask.distributed costs ~0.7 s to import and serves only runs given a scheduler
        from distributed import Client

        own = not isinstance(scheduler, Client)
        client = Client(scheduler, set_as_default=False) if own else scheduler
        try:
            with parallel_config(backend="dask", client=client):
                n_jobs = workers if workers > 1 else -1
                yield from Parallel(n_jobs=n_jobs, return_as="generator_unordered")(calls)
        finally:
            if own:
                client.close()
        return
    if workers == 1 or len(tasks) <= 1:
        for t in tasks:
            yield _run_task(*t)
        return
    with parallel_config(backend=backend):
        yield from Parallel(n_jobs=workers, return_as="generator_unordered")(calls)


def adaptive_chunk(seconds: float, samples: int) -> int:
    """Chunk size [-] of a vector model that took ``seconds`` for ``samples`` samples.

    The power of two nearest below ``TARGET_CHUNK_S`` worth of samples, between
    :data:`PROBE_CHUNK` and :data:`DEFAULT_VECTOR_CHUNK`. A small chunk's per-sample time
    is the larger (vectorisation pays with size), so the chunks come out at most as long
    as the target.
    """
    per_sample = max(seconds, 1e-9) / max(samples, 1)
    fit = int(TARGET_CHUNK_S / per_sample)
    size = 1 << max(fit, 1).bit_length() - 1
    return int(min(max(size, PROBE_CHUNK), DEFAULT_VECTOR_CHUNK))


@dataclass(frozen=True)
class ExecutionOptions:
    """Where and how a UQ entry point evaluates its samples: the one execution record.

    :func:`evaluate`, :func:`run_monte_carlo`, :func:`run_sobol` and :func:`run_morris`
    take one (``execution=``) or its fields as keywords (``workers=2``).

    Attributes
    ----------
    store : path, optional
        SQLite results store; samples already in it are read, not recomputed; new
        evaluations are written as each task completes.
    workers : int
        Worker processes [-] (1: in this process).
    backend : str
        joblib backend on one machine (``loky`` default).
    scheduler : str or distributed.Client, optional
        A dask.distributed scheduler address (or client): use joblib's dask backend.
    chunk_size : int, optional
        Samples per task [-]. Default: 1 for point models; for vector models a first
        chunk of :data:`PROBE_CHUNK` samples (at most 1/:data:`MIN_CHUNKS` of the study)
        is timed and the others sized to take about :data:`TARGET_CHUNK_S` each
        (:func:`adaptive_chunk`, at most :data:`DEFAULT_VECTOR_CHUNK`), so an interrupt
        loses seconds, not the run; a rest longer than :data:`SHARED_STUDY_S` is cut
        into :data:`MIN_CHUNKS` chunks at least, so that the workers share it.
    progress : bool or headopt.progress.Reporter, optional
        Show the evaluations' progress (a live bar with elapsed time and ETA on a
        terminal, a summary line otherwise; :mod:`headopt.progress`) on stderr (True),
        through a given reporter, or not (False). None: the entry point's default (off
        for :func:`evaluate`, on for the ``run_*`` studies).
    """

    store: str | os.PathLike | None = None
    workers: int = 1
    backend: str = "loky"
    scheduler: Any = None
    chunk_size: int | None = None
    progress: Any = None

    @classmethod
    def of(cls, execution: ExecutionOptions | None, options: Mapping[str, Any]
           ) -> ExecutionOptions:
        """``execution`` with the keyword ``options`` applied (unknown names refused)."""
        base = execution if execution is not None else cls()
        if not isinstance(base, cls):
            raise TypeError(f"execution must be an ExecutionOptions, got {type(base).__name__}")
        fields = [f.name for f in dataclasses.fields(cls)]
        unknown = [k for k in options if k not in fields]
        if unknown:
            raise UnknownNameError("execution option", unknown, fields)
        return dataclasses.replace(base, **options)


def _with_progress(execution: ExecutionOptions | None, options: Mapping[str, Any]
                   ) -> ExecutionOptions:
    """The ``run_*`` studies show progress unless told not to."""
    ex = ExecutionOptions.of(execution, options)
    return ex if ex.progress is not None else dataclasses.replace(ex, progress=True)


def evaluate(model: UQModel, samples: SampleSet, *, execution: ExecutionOptions | None = None,
             **options: Any) -> StudyResults:
    """Evaluate ``model`` on every sample, in parallel, resuming from a store.

    Parameters
    ----------
    model : VectorModel or PointModel
        The model.
    samples : SampleSet
        The design (from :func:`headopt.uq.sample` and friends).
    execution : ExecutionOptions, optional
        Store, workers, backend, scheduler, chunk size and progress; ``**options``
        replace its fields (``workers=2``).

    Returns
    -------
    StudyResults
        One row per sample and the study metadata.
    """
    ex = ExecutionOptions.of(execution, options)
    store, workers, backend, scheduler = ex.store, ex.workers, ex.backend, ex.scheduler
    chunk_size, reporter = ex.chunk_size, as_reporter(ex.progress)
    _check_model(model, samples)
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    adaptive = chunk_size is None and model.kind == "vector"
    if chunk_size is None:
        chunk_size = DEFAULT_VECTOR_CHUNK if model.kind == "vector" else 1
    if not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    t_start = time.perf_counter()
    n, names = samples.n, model.outputs
    index = np.arange(n)
    outputs = np.full((n, len(names)), np.nan)
    reasons: list[str | None] = [None] * n
    elapsed = np.zeros(n)
    reused = np.zeros(n, dtype=bool)
    done = np.zeros(n, dtype=bool)
    keys: list[str] | None = None
    db: ResultStore | None = None
    pids: set[int] = set()
    counters = {"written": 0, "tasks": 0}
    t_store = [0.0]

    def absorb(task_result: tuple) -> tuple[int, int]:
        """Take one finished task's rows; store them at once (one commit).

        Returns how many samples the task held and how many of them failed.
        """
        idx, out, why, el, pid = task_result
        outputs[idx] = out
        elapsed[idx] = el
        pids.add(pid)
        for j, i in enumerate(idx.tolist()):
            reasons[i] = why[j]
        if db is not None:
            t_w = time.perf_counter()
            counters["written"] += db.write(
                (keys[i], i, "ok" if why[j] is None else "failed", why[j],
                 dict(zip(names, out[j].tolist(), strict=True)), float(el[j]))
                for j, i in enumerate(idx.tolist()))
            t_store[0] += time.perf_counter() - t_w
        counters["tasks"] += 1
        return len(idx), sum(w is not None for w in why)

    try:
        if store is not None:
            db = ResultStore(store)
            keys = evaluation_keys(model.fingerprint(), samples.values, samples.root_seed,
                                   index, model.uses_stream)
            # samples with equal inputs share a key (a categorical or stem-pool input maps
            # many design points to one value): the stored record serves each of them
            position: dict[str, list[int]] = {}
            for i, k in enumerate(keys):
                position.setdefault(k, []).append(i)
            for rec in db.read(keys).values():
                for i in position[rec.key]:
                    outputs[i] = [float(rec.outputs.get(k, np.nan)) for k in names]
                    reasons[i] = rec.reason if rec.status == "failed" else None
                    elapsed[i] = rec.elapsed_s
                    reused[i] = done[i] = True
        pending = index[~done]
        t_eval = time.perf_counter()
        with reporter.task(f"evaluations of {model.name}", len(pending)) as step:
            advance = functools.partial(_advance, step)
            n_probe = min(PROBE_CHUNK, -(-len(pending) // MIN_CHUNKS))
            if adaptive and len(pending) > n_probe:
                # time a first small chunk here, then size the others to about
                # TARGET_CHUNK_S each: an interrupt loses at most the chunks in flight
                probe, pending = pending[:n_probe], pending[n_probe:]
                t_p = time.perf_counter()
                advance(absorb(_run_task(model, samples.subset(probe), probe,
                                         samples.root_seed)))
                t_p = time.perf_counter() - t_p
                chunk_size = adaptive_chunk(t_p, len(probe))
                if t_p / len(probe) * len(pending) > SHARED_STUDY_S:
                    # a study worth a pool is cut into MIN_CHUNKS at least
                    chunk_size = min(chunk_size, -(-len(pending) // MIN_CHUNKS))
            chunk_id = pending // chunk_size
            blocks = np.split(pending, np.flatnonzero(np.diff(chunk_id)) + 1) \
                if len(pending) else []
            tasks = [(model, samples.subset(b), b, samples.root_seed) for b in blocks]
            for task_result in _iterate_tasks(tasks, int(workers), backend, scheduler):
                advance(absorb(task_result))
        t_end = time.perf_counter()
    finally:
        if db is not None:
            db.close()
    n_written = counters["written"]
    status = np.where([r is None for r in reasons], "ok", "failed")
    columns: dict[str, Any] = {"sample_index": index}
    for k, v in samples.values.items():
        columns[k] = v
    for j, k in enumerate(names):
        columns[k] = outputs[:, j]
    columns["status"] = status
    columns["reason"] = pd.array(reasons, dtype=object)
    columns["elapsed_s"] = elapsed
    columns["reused"] = reused
    frame = pd.DataFrame(columns)
    n_failed = int((status == "failed").sum())
    metadata = {
        "root_seed": samples.root_seed,
        "sampling": samples.describe(),
        "model": model.describe() | {"fingerprint": model.fingerprint()},
        "counts": {"total": n, "ok": n - n_failed, "failed": n_failed,
                   "evaluated": int(n - reused.sum()), "reused": int(reused.sum()),
                   "written": int(n_written)},
        "execution": {"workers": int(workers), "backend": "dask" if scheduler is not None
                      else backend, "scheduler": None if scheduler is None else str(scheduler),
                      "chunk_size": int(chunk_size), "adaptive_chunks": adaptive,
                      "tasks": counters["tasks"],
                      "processes": len(pids), "store": None if store is None else str(store)},
        "timings_s": {"total": t_end - t_start, "evaluation": t_end - t_eval,
                      "model_time_sum": float(elapsed[~reused].sum()),
                      "store_writes": t_store[0]},
        "versions": _versions(),
    }
    return StudyResults(frame, metadata, samples)


def run_monte_carlo(model: UQModel, inputs: InputSpace | Iterable[UncertainInput], n: int,
                    seed: int, *, sampler: str = "mc", execution: ExecutionOptions | None = None,
                    **options: Any) -> StudyResults:
    """Monte Carlo (or LHS, or scrambled Sobol QMC) study of a model.

    Parameters
    ----------
    model : VectorModel or PointModel
        The model.
    inputs : InputSpace or list of UncertainInput
        The uncertain inputs.
    n : int
        Number of samples [-] (power of two for ``sampler="sobol"``).
    seed : int
        Root seed [-].
    sampler : {"mc", "lhs", "sobol"}
        Design.
    execution, **options
        As for :func:`evaluate`.

    Returns
    -------
    StudyResults
        Rows per sample and metadata.
    """
    samples = sample(as_space(inputs), n, seed, method=sampler)
    return evaluate(model, samples, execution=_with_progress(execution, options))


@dataclass
class SensitivityStudy:
    """A sensitivity study: the evaluations and the indices of each output."""

    results: StudyResults
    indices: dict[str, Any]
    #: outputs with the same value in every sample (no indices exist), by that value
    constant: dict[str, float] = field(default_factory=dict)
    #: outputs undefined in some samples of the design (no indices: the estimators need
    #: every row), by the number of those samples
    undefined: dict[str, int] = field(default_factory=dict)


def run_sobol(model: UQModel, inputs: InputSpace | Iterable[UncertainInput], n_base: int,
              seed: int, *, outputs: Sequence[str] | None = None,
              calc_second_order: bool = True, groups: Mapping[str, Sequence[str]] | None = None,
              num_resamples: int = 1000, conf_level: float = 0.95,
              execution: ExecutionOptions | None = None,
              **options: Any) -> SensitivityStudy:
    """Sobol indices (first, total, second order) with bootstrap intervals.

    Parameters
    ----------
    model : VectorModel or PointModel
        The model.
    inputs : InputSpace or list of UncertainInput
        The inputs; joint groups stay one group.
    n_base : int
        Saltelli base size N [-], a power of two.
    seed : int
        Root seed [-] (design scrambling and bootstrap).
    outputs : sequence of str, optional
        Outputs to analyse (default all).
    calc_second_order : bool
        Also second-order indices.
    groups : mapping of group name to input names, optional
        Grouped inputs (see :meth:`InputSpace.regroup`).
    num_resamples : int
        Bootstrap resamples [-].
    conf_level : float
        Confidence level of the intervals [-].
    execution, **options
        As for :func:`evaluate`.

    Returns
    -------
    SensitivityStudy
        ``indices[output]`` is a :class:`headopt.uq.analysis.SobolIndices`.
    """
    space = as_space(inputs)
    if groups:
        space = space.regroup(groups)
    samples = saltelli_sample(space, n_base, seed, calc_second_order=calc_second_order)
    res = evaluate(model, samples, execution=_with_progress(execution, options))
    wanted = list(outputs) if outputs else list(model.outputs)
    indices, constant, undefined = {}, {}, {}
    for k in wanted:
        y = res.frame[k].to_numpy(dtype=float)
        if k in res.undefined and res.n_undefined(k):
            undefined[k] = res.n_undefined(k)
        elif y.size and np.all(y == y[0]):  # the same in every sample: no variance to share
            constant[k] = float(y[0])
        else:
            indices[k] = sobol_indices(res, k, num_resamples=num_resamples,
                                       conf_level=conf_level)
    return SensitivityStudy(res, indices, constant, undefined)


def run_morris(model: UQModel, inputs: InputSpace | Iterable[UncertainInput], trajectories: int,
               seed: int, *, outputs: Sequence[str] | None = None, num_levels: int = 4,
               tail: float = 0.01, groups: Mapping[str, Sequence[str]] | None = None,
               num_resamples: int = 1000, conf_level: float = 0.95,
               execution: ExecutionOptions | None = None,
               **options: Any) -> SensitivityStudy:
    """Morris screening: μ, μ* (with bootstrap interval) and σ of elementary effects.

    Parameters
    ----------
    model : VectorModel or PointModel
        The model.
    inputs : InputSpace or list of UncertainInput
        The inputs.
    trajectories : int
        Number of trajectories r [-].
    seed : int
        Root seed [-].
    outputs : sequence of str, optional
        Outputs to analyse (default all).
    num_levels : int
        Grid levels [-].
    tail : float
        Probability cut at each end of every input [-].
    groups : mapping, optional
        Grouped inputs.
    num_resamples, conf_level
        Bootstrap of μ*.
    execution, **options
        As for :func:`evaluate`.

    Returns
    -------
    SensitivityStudy
        ``indices[output]`` is a :class:`headopt.uq.analysis.MorrisIndices`.
    """
    space = as_space(inputs)
    if groups:
        space = space.regroup(groups)
    samples = morris_sample(space, trajectories, seed, num_levels=num_levels, tail=tail)
    res = evaluate(model, samples, execution=_with_progress(execution, options))
    wanted = list(outputs) if outputs else list(model.outputs)
    undefined = {k: res.n_undefined(k) for k in wanted
                 if k in res.undefined and res.n_undefined(k)}
    indices = {k: morris_indices(res, k, num_resamples=num_resamples, conf_level=conf_level)
               for k in wanted if k not in undefined}
    return SensitivityStudy(res, indices, undefined=undefined)
