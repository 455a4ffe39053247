"""Simulations of a study kept in the UQ layer's results store, one row per run.

A simulation study's unit of work is one run (a case on one tree). Each run is keyed by
a digest of everything that determines it (the head, the trunk the simulator is fed,
drive, fidelity, feed speed, time step, wood parameters and the headopt version), and
stored as it finishes:

- a row of :class:`headopt.uq.ResultStore` (the work folder's ``store/evaluations.sqlite``,
  the same store the UQ kinds write): ``ok``, the failure reason, the KPIs, the energy
  books and ``meta`` (JSON; floats by ``repr``, so they round-trip bit for bit);
- its time series and event table as parquet beside it (``store/runs/<key>.*.parquet``),
  written before the row is committed, so a row always has its frames.

Whatever is used afterwards, in a fresh run as in a resumed one, is read back from the
store (:meth:`RunStore.load`), so a resumed study's report equals an uninterrupted one's.
The animation geometry (``SimulationResult.geometry``) is not kept: no report uses it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import headopt
from headopt.sim.result import SimulationResult
from headopt.uq.store import ResultStore

__all__ = ["RunStore", "run_key", "content_digest"]

_FORMAT = "headopt-simulation-run-1"


def _feed(h, obj: Any, seen: set[int]) -> None:
    """Hash ``obj``'s content (floats by their bytes, containers in order)."""
    if obj is None or isinstance(obj, (bool, int, str)):
        h.update(f"{type(obj).__name__}:{obj!r};".encode())
    elif isinstance(obj, (float, np.floating)):
        h.update(b"f:" + np.float64(obj).tobytes())
    elif isinstance(obj, np.integer):
        h.update(f"int:{int(obj)};".encode())
    elif isinstance(obj, np.ndarray):
        h.update(f"nd:{obj.dtype.str}:{obj.shape};".encode())
        h.update(np.ascontiguousarray(obj).tobytes())
    elif isinstance(obj, Path):
        h.update(f"path:{obj};".encode())
    elif isinstance(obj, Mapping):
        h.update(b"{")
        for k in sorted(obj, key=str):
            _feed(h, str(k), seen)
            _feed(h, obj[k], seen)
        h.update(b"}")
    elif isinstance(obj, (list, tuple)):
        h.update(b"[")
        for v in obj:
            _feed(h, v, seen)
        h.update(b"]")
    elif id(obj) in seen:
        h.update(b"<cycle>")
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        seen.add(id(obj))
        h.update(f"dc:{type(obj).__qualname__}(".encode())
        for f in dataclasses.fields(obj):
            _feed(h, f.name, seen)
            _feed(h, getattr(obj, f.name), seen)
        h.update(b")")
    elif hasattr(obj, "__dict__"):
        seen.add(id(obj))
        h.update(f"obj:{type(obj).__qualname__}".encode())
        _feed(h, vars(obj), seen)
    else:
        raise TypeError(f"cannot key a simulation on a {type(obj).__name__}")


def content_digest(*parts: Any) -> str:
    """sha256 of the content of ``parts`` (dataclasses, arrays, mappings, scalars)."""
    h = hashlib.sha256(_FORMAT.encode())
    _feed(h, list(parts), set())
    return h.hexdigest()


def run_key(head: Any, trunk: Any, settings: Mapping[str, Any]) -> str:
    """The store key of one run: its head, the trunk fed, and the run's settings.

    Parameters
    ----------
    head : headopt.head.HarvesterHead
        The head simulated.
    trunk : headopt.sim.trunk.TrunkProfile
        The trunk the simulator is fed (``headopt.sim.api.as_trunk`` of the tree).
    settings : mapping
        Everything else passed to :func:`headopt.sim.simulate` (feed speed, fidelity,
        drive, dt, wood parameters).
    """
    return content_digest(head, trunk, dict(settings), headopt.__version__)


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


class RunStore:
    """Simulation runs in the results store of a study's work folder.

    Parameters
    ----------
    path : Path
        The results store file (``store/evaluations.sqlite`` of the work folder); the
        runs' frames go into ``runs/`` beside it.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.frames = self.path.parent / "runs"
        self.frames.mkdir(parents=True, exist_ok=True)
        self.db = ResultStore(self.path)

    def close(self) -> None:
        """Close the store file."""
        self.db.close()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _frame_paths(self, key: str) -> tuple[Path, Path]:
        return (self.frames / f"{key}.timeseries.parquet",
                self.frames / f"{key}.events.parquet")

    def stored(self, keys: Sequence[str]) -> set[str]:
        """The keys whose run is stored (its row and both frames)."""
        have = set(self.db.keys()) & set(keys)
        return {k for k in have if all(p.exists() for p in self._frame_paths(k))}

    def save(self, key: str, index: int, result: SimulationResult) -> None:
        """Store one finished run (frames first, then the row, committed at once)."""
        for frame, path in zip((result.timeseries, result.events), self._frame_paths(key),
                               strict=True):
            tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
            frame.to_parquet(tmp)
            os.replace(tmp, path)
        outputs = {"ok": bool(result.ok), "failure_reason": result.failure_reason,
                   "kpis": _jsonable(result.kpis), "energy": _jsonable(result.energy),
                   "meta": _jsonable(result.meta)}
        wall = float(result.meta.get("wall_time_s", 0.0) or 0.0)
        self.db.write([(key, int(index), "ok" if result.ok else "failed",
                        None if result.ok else str(result.failure_reason), outputs, wall)])

    def load(self, keys: Sequence[str]) -> dict[str, SimulationResult]:
        """The stored runs of ``keys`` (absent keys are left out)."""
        out = {}
        for key, rec in self.db.read(list(keys)).items():
            ts_path, ev_path = self._frame_paths(key)
            if not (ts_path.exists() and ev_path.exists()):
                continue
            o = rec.outputs
            out[key] = SimulationResult(
                ok=bool(o["ok"]), failure_reason=o["failure_reason"], kpis=dict(o["kpis"]),
                timeseries=pd.read_parquet(ts_path), events=pd.read_parquet(ev_path),
                energy=dict(o["energy"]), meta=dict(o["meta"]), geometry={})
        return out

