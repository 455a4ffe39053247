"""An interrupted study: what was stored, where, and how to resume.

A study stops on SIGINT (Ctrl-C) or SIGTERM. Every unit of work a kind finished (a
simulation, an evaluation chunk of a UQ study, a simulated design candidate on a tree)
is already committed to the results store of the work folder as it finished, so an
interrupt costs only the units in flight. :func:`run_study` turns the interrupt into a
:class:`StudyInterrupted` that says how many units are stored and where;
``headopt run`` prints it as one line and exits with :data:`EXIT_INTERRUPTED`.

SIGTERM is handled like SIGINT while a study runs (:func:`terminate_as_interrupt`: the
handler is installed for the run only and the previous one restored afterwards), and
ends with the same exit code: 130 means "interrupted, resumable" whichever signal asked
for it (the message names the signal).
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from pathlib import Path

from headopt.interrupts import remembered
from headopt.uq.store import ResultStore, StoreCorruptedError

__all__ = ["StudyInterrupted", "StudyTerminated", "EXIT_INTERRUPTED",
           "terminate_as_interrupt", "stored_units"]

#: exit code of ``headopt run`` after SIGINT or SIGTERM (128 + SIGINT)
EXIT_INTERRUPTED = 130


class StudyTerminated(KeyboardInterrupt):
    """SIGTERM received while a study runs (handled like Ctrl-C)."""


class StudyInterrupted(KeyboardInterrupt):
    """A study stopped by SIGINT or SIGTERM; its finished work is stored.

    A subclass of :class:`KeyboardInterrupt`, so code that lets Ctrl-C through still
    does; ``str(exc)`` is one line for the user.

    Attributes
    ----------
    stored : int
        Units of work in the results store (finished, kept for the next run).
    work_folder : Path
        The work folder holding them.
    signal_name : str
        ``"SIGINT"`` or ``"SIGTERM"``.
    """

    def __init__(self, stored: int, work_folder: Path, signal_name: str = "SIGINT"):
        self.stored = int(stored)
        self.work_folder = Path(work_folder)
        self.signal_name = signal_name
        what = "interrupted" if signal_name == "SIGINT" else f"stopped by {signal_name}"
        unit = "unit" if self.stored == 1 else "units"
        super().__init__(f"{what}: {self.stored} finished {unit} of work stored in "
                         f"{self.work_folder}; run the same command again to resume")


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`StudyTerminated` (as Ctrl-C would).

    Both stop signals are remembered until they get through
    (:func:`headopt.interrupts.remembered`): one swallowed on its way (by a finaliser
    the garbage collector ran when it came) is raised again at the next results-store
    commit, or on leaving the block. Only in the main thread (elsewhere signals cannot be
    handled); the previous handlers are restored on leaving.
    """
    with remembered({signal.SIGINT: KeyboardInterrupt, signal.SIGTERM: StudyTerminated}):
        yield


def stored_units(store_dir: Path) -> int:
    """Finished units of work in the results store of ``store_dir`` (0 if none)."""
    path = Path(store_dir) / "evaluations.sqlite"
    if not path.exists():
        return 0
    try:
        with ResultStore(path) as db:
            return len(db)
    except (StoreCorruptedError, OSError):
        return 0
