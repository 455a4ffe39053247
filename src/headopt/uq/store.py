"""Results store: one SQLite file (WAL journal), one row per evaluation.

Each row is keyed by a hash of what determines the evaluation — the model's
fingerprint, the sample's input values and its random stream — and carries its status
(``ok`` or ``failed``), the failure reason, the outputs (JSON, floats by ``repr`` so
they round-trip bit for bit), the time it took, and a checksum of all of that.

Durability: rows are committed as each task completes; in WAL mode a commit is atomic
and survives the death of the writing process (SIGKILL included), so a killed study
loses at most the tasks in flight. A store is *checked* when opened: the SQLite header,
``PRAGMA integrity_check``, the row count recorded with every commit, and, as rows are
read, each row's checksum. Any mismatch raises :class:`StoreCorruptedError` naming the
file and the problem; a damaged store is never read as valid.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import sqlite3
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from headopt import interrupts

__all__ = ["ResultStore", "StoreCorruptedError", "StoreRecord", "evaluation_keys",
           "FORMAT_VERSION"]

FORMAT_VERSION = "headopt-uq-store-1"
#: environment variable of the testing hook :meth:`ResultStore._signal_hook`
_SIGNAL_HOOK_ENV = "HEADOPT_TEST_SIGNAL_AFTER_ROWS"
_SQLITE_MAGIC = b"SQLite format 3\x00"


class StoreCorruptedError(ValueError):
    """The results store is damaged, truncated or not a headopt store."""


@dataclass(frozen=True)
class StoreRecord:
    """One stored evaluation."""

    key: str
    sample_index: int
    status: str
    reason: str | None
    outputs: dict[str, Any]
    elapsed_s: float


def _value_bytes(column: np.ndarray) -> list[bytes]:
    if column.dtype.kind in "fiub":
        raw = np.ascontiguousarray(column, dtype=np.float64).tobytes()
        return [raw[8 * i:8 * i + 8] for i in range(column.shape[0])]
    return [repr(v).encode() for v in column.tolist()]


def evaluation_keys(model_fingerprint: str, values: dict[str, np.ndarray], root_seed: int,
                    index: np.ndarray, uses_stream: bool) -> list[str]:
    """Hash each evaluation's inputs into a store key.

    Parameters
    ----------
    model_fingerprint : str
        Identifies the model and its fixed parameters.
    values : dict of str to ndarray
        Input values of the samples (n each).
    root_seed : int
        Root seed [-]; part of the key only when the model uses its stream.
    index : ndarray of int
        Sample indices [-].
    uses_stream : bool
        Whether the model draws from the sample's random stream.

    Returns
    -------
    list of str
        One sha256 hex digest per sample.
    """
    names = sorted(values)
    cols = [_value_bytes(np.asarray(values[k])) for k in names]
    head = (model_fingerprint + "|" + ",".join(names) + "|").encode()
    out = []
    for row, i in enumerate(np.asarray(index).tolist()):
        h = hashlib.sha256(head)
        for col in cols:
            h.update(col[row])
        if uses_stream:
            h.update(f"|stream:{int(root_seed)}:1:{int(i)}".encode())
        out.append(h.hexdigest())
    return out


class _SignalInFinaliser:
    """Testing hook's object: its finaliser signals this process."""

    def __init__(self, sig: int) -> None:
        self.sig = sig

    def __del__(self) -> None:
        signal.raise_signal(self.sig)


def _checksum(key: str, index: int, status: str, reason: str | None, outputs: str) -> str:
    text = f"{key}|{index}|{status}|{reason}|{outputs}"
    return hashlib.sha256(text.encode()).hexdigest()[:32]


class ResultStore:
    """An embedded store of evaluations (SQLite, WAL).

    Parameters
    ----------
    path : str or path-like
        The store file; created if absent. An existing file is checked on opening.

    Raises
    ------
    StoreCorruptedError
        If an existing file is not a valid, intact headopt store.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        existed = self.path.exists()
        if existed:
            self._check_header()
        try:
            self._conn = sqlite3.connect(str(self.path), timeout=30.0)
            self._conn.execute("PRAGMA journal_mode=WAL")
            self._conn.execute("PRAGMA synchronous=NORMAL")
            if existed:
                self._check_integrity()
            else:
                self._create()
        except sqlite3.DatabaseError as exc:
            self._close_quietly()
            raise StoreCorruptedError(f"results store {self.path}: cannot be read as an SQLite "
                                      f"database ({exc}); it is damaged or truncated") from exc

    # -- opening and checking -------------------------------------------------
    def _close_quietly(self) -> None:
        conn = getattr(self, "_conn", None)
        if conn is not None:
            try:
                conn.close()
            except sqlite3.Error:
                pass
            self._conn = None

    def _check_header(self) -> None:
        size = self.path.stat().st_size
        if size == 0:
            raise StoreCorruptedError(f"results store {self.path}: the file is empty "
                                      "(truncated); delete it to start a new store")
        with open(self.path, "rb") as fh:
            head = fh.read(100)
        if head[:16] != _SQLITE_MAGIC:
            raise StoreCorruptedError(f"results store {self.path}: not an SQLite file "
                                      "(bad header); it is damaged or not a headopt store")
        page_size = int.from_bytes(head[16:18], "big")
        page_size = 65536 if page_size == 1 else page_size
        pages = int.from_bytes(head[28:32], "big")
        if len(head) == 100 and page_size and pages and size < pages * page_size:
            wal = Path(str(self.path) + "-wal")
            if not wal.exists() or wal.stat().st_size == 0:
                raise StoreCorruptedError(
                    f"results store {self.path}: truncated ({size} bytes, header says "
                    f"{pages} pages of {page_size} bytes = {pages * page_size} bytes)")

    def _create(self) -> None:
        with self._conn:
            self._conn.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
            self._conn.execute(
                "CREATE TABLE evaluations (key TEXT PRIMARY KEY, sample_index INTEGER NOT NULL,"
                " status TEXT NOT NULL, reason TEXT, outputs TEXT NOT NULL,"
                " elapsed_s REAL NOT NULL, written_at REAL NOT NULL, checksum TEXT NOT NULL)")
            self._conn.executemany("INSERT INTO meta VALUES (?, ?)",
                                   [("format", FORMAT_VERSION), ("row_count", "0"),
                                    ("created_at", repr(time.time()))])

    def _check_integrity(self) -> None:
        problems = []
        rows = self._conn.execute("PRAGMA integrity_check").fetchall()
        if [r[0] for r in rows] != ["ok"]:
            problems.append("integrity_check: " + "; ".join(str(r[0]) for r in rows[:5]))
        tables = {r[0] for r in self._conn.execute(
            "SELECT name FROM sqlite_master WHERE type='table'")}
        if not {"meta", "evaluations"} <= tables:
            problems.append(f"missing tables (found {sorted(tables)}); not a headopt store")
        else:
            meta = dict(self._conn.execute("SELECT key, value FROM meta").fetchall())
            if meta.get("format") != FORMAT_VERSION:
                problems.append(f"format {meta.get('format')!r}, expected {FORMAT_VERSION!r}")
            count = self._conn.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
            recorded = meta.get("row_count")
            if recorded is None or int(recorded) != count:
                problems.append(f"{count} rows but {recorded} recorded by the last commit "
                                "(rows lost or added outside the store)")
        if problems:
            self._close_quietly()
            raise StoreCorruptedError(f"results store {self.path} is damaged: "
                                      + " | ".join(problems))

    # -- public API -------------------------------------------------------------
    def close(self) -> None:
        """Checkpoint the journal and close the file."""
        if self._conn is not None:
            try:
                self._conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            finally:
                self._conn.close()
                self._conn = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __len__(self) -> int:
        return int(self._conn.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0])

    def get_meta(self, key: str, default: str | None = None) -> str | None:
        """A metadata value (strings)."""
        row = self._conn.execute("SELECT value FROM meta WHERE key=?", (key,)).fetchone()
        return default if row is None else row[0]

    def set_meta(self, key: str, value: str) -> None:
        """Set a metadata value (not the reserved ``format`` and ``row_count``)."""
        if key in ("format", "row_count"):
            raise ValueError(f"meta key {key!r} is reserved")
        with self._conn:
            self._conn.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, str(value)))

    def write(self, records: Iterable[tuple[str, int, str, str | None, dict[str, Any], float]]
              ) -> int:
        """Write evaluations atomically (one transaction); existing keys are kept.

        Parameters
        ----------
        records : iterable of tuple
            ``(key, sample_index, status, reason, outputs, elapsed_s)``.

        Returns
        -------
        int
            Number of new rows.
        """
        now = time.time()
        rows = []
        for key, index, status, reason, outputs, elapsed in records:
            if status not in ("ok", "failed"):
                raise ValueError(f"status must be 'ok' or 'failed', got {status!r}")
            text = json.dumps(outputs, allow_nan=True, sort_keys=True)
            rows.append((key, int(index), status, reason, text, float(elapsed), now,
                         _checksum(key, int(index), status, reason, text)))
        if not rows:
            return 0
        with self._conn:
            before = self._conn.total_changes
            self._conn.executemany(
                "INSERT OR IGNORE INTO evaluations VALUES (?, ?, ?, ?, ?, ?, ?, ?)", rows)
            added = self._conn.total_changes - before
            self._conn.execute(
                "UPDATE meta SET value = CAST(CAST(value AS INTEGER) + ? AS TEXT) "
                "WHERE key='row_count'", (added,))
        if added and _SIGNAL_HOOK_ENV in os.environ:
            self._signal_hook(added)
        interrupts.raise_swallowed()  # a stop signal that something swallowed: stop here, stored
        return added

    def _signal_hook(self, added: int) -> None:
        """Testing hook: signal this process when the store's rows reach N.

        ``HEADOPT_TEST_SIGNAL_AFTER_ROWS="N:SIGINT"`` (or ``SIGTERM``, ``SIGKILL``)
        interrupts a study at a known point, right after the commit that brings the
        store to N rows or more, as a user or a scheduler would; the tests of resuming
        use it. A store that already held N rows is not signalled again.
        ``"N:SIGINT:swallowed"`` sends the signal from a finaliser, as the garbage
        collector would run one when the signal comes: the exception it raises there is
        swallowed (unraisable), and the stop must still get through.
        """
        rows, _, rest = os.environ[_SIGNAL_HOOK_ENV].partition(":")
        name, _, mode = rest.partition(":")
        after = len(self)
        if not after - added < int(rows) <= after:
            return
        sig = getattr(signal, name or "SIGINT")
        if mode == "swallowed":
            _SignalInFinaliser(sig)  # dropped at once: its finaliser runs here
        else:
            os.kill(os.getpid(), sig)

    def keys(self) -> set[str]:
        """All stored keys."""
        return {r[0] for r in self._conn.execute("SELECT key FROM evaluations")}

    def read(self, keys: Sequence[str] | None = None) -> dict[str, StoreRecord]:
        """Read (and verify) stored evaluations.

        Parameters
        ----------
        keys : sequence of str, optional
            Keys wanted (default: all); absent keys are skipped.

        Returns
        -------
        dict of str to StoreRecord
            Verified records by key.

        Raises
        ------
        StoreCorruptedError
            If any row's checksum or JSON does not verify.
        """
        sql = ("SELECT key, sample_index, status, reason, outputs, elapsed_s, checksum "
               "FROM evaluations")
        try:
            if keys is None:
                rows = self._conn.execute(sql).fetchall()
            else:
                self._conn.execute("CREATE TEMP TABLE IF NOT EXISTS wanted (key TEXT PRIMARY KEY)")
                with self._conn:
                    self._conn.execute("DELETE FROM wanted")
                    self._conn.executemany("INSERT OR IGNORE INTO wanted VALUES (?)",
                                           ((k,) for k in keys))
                rows = self._conn.execute(sql + " WHERE key IN (SELECT key FROM wanted)"
                                          ).fetchall()
        except sqlite3.DatabaseError as exc:
            raise StoreCorruptedError(f"results store {self.path}: reading failed ({exc})"
                                      ) from exc
        out: dict[str, StoreRecord] = {}
        bad: list[str] = []
        for key, index, status, reason, text, elapsed, check in rows:
            if _checksum(key, index, status, reason, text) != check:
                bad.append(f"row {key[:12]}… (sample {index})")
                continue
            try:
                outputs = json.loads(text)
            except json.JSONDecodeError:
                bad.append(f"row {key[:12]}… (sample {index}): outputs are not JSON")
                continue
            out[key] = StoreRecord(key, int(index), status, reason, outputs, float(elapsed))
        if bad:
            shown = ", ".join(bad[:5]) + (" ..." if len(bad) > 5 else "")
            raise StoreCorruptedError(f"results store {self.path}: {len(bad)} row(s) fail their "
                                      f"checksum: {shown}")
        return out
