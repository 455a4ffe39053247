"""Stop signals that a finaliser swallowed, raised again where stopping is safe.

Python turns SIGINT into a :class:`KeyboardInterrupt` raised wherever the main thread
happens to be when its handler runs. If that is a finaliser (a ``__del__`` or a weakref
callback run by the garbage collector, as joblib's and loky's objects have), Python
reports the exception as unraisable ("Exception ignored") and goes on: the Ctrl-C is
lost and a study that was asked to stop runs to its end. Within :func:`remembered`, a
stop exception that reaches :data:`sys.unraisablehook` is noted instead, and
:func:`raise_swallowed`, which the results store calls after each commit
(``ResultStore.write``), raises it again; so does the end of the block. A stop costs
at most the units of work in flight, wherever the signal landed.

The handlers are installed for a block only (the previous ones come back), in the main
thread only (where Python runs signal handlers).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator

__all__ = ["remembered", "raise_swallowed", "swallowed"]

#: the stop exception a finaliser swallowed in the open :func:`remembered` block
#: (``None``: none)
_pending: type[BaseException] | None = None


def _raiser(exc_type: type[BaseException]):
    def handle(signum, frame):
        raise exc_type()

    return handle


@contextlib.contextmanager
def remembered(signals: dict[int, type[BaseException]]) -> Iterator[None]:
    """Within the block, each signal of ``signals`` raises its exception, never lost.

    Parameters
    ----------
    signals : dict of int to exception type
        Signal number to the exception its handler raises (a subclass of
        :class:`KeyboardInterrupt`, so that ``except Exception`` lets it through).

    A stop exception swallowed by a finaliser is raised again by the next
    :func:`raise_swallowed` or on leaving the block. A signal ignored on entry stays
    ignored. On leaving, the previous signal handlers and unraisable hook are restored.
    """
    global _pending
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    stops = tuple(signals.values())
    previous_hook = sys.unraisablehook

    def note_swallowed_stop(unraisable):
        global _pending
        if isinstance(unraisable.exc_value, stops):
            _pending = type(unraisable.exc_value)
        else:
            previous_hook(unraisable)

    # a signal ignored on entry stays ignored (a background job of a script: the shell
    # set SIGINT so, as POSIX has it)
    previous = {num: signal.signal(num, _raiser(exc)) for num, exc in signals.items()
                if signal.getsignal(num) is not signal.SIG_IGN}
    sys.unraisablehook = note_swallowed_stop
    outer, _pending = _pending, None
    try:
        yield
        raise_swallowed()  # swallowed after the last commit: the work did not finish
    finally:
        _pending = outer
        sys.unraisablehook = previous_hook
        for num, handler in previous.items():
            signal.signal(num, handler)


def swallowed() -> type[BaseException] | None:
    """The stop exception a finaliser swallowed in the open block, or ``None``."""
    return _pending


def raise_swallowed() -> None:
    """Raise (once) the stop exception a finaliser swallowed in the open block, if any.

    Called where stopping keeps every finished unit: right after a results-store commit.
    """
    global _pending
    exc, _pending = _pending, None
    if exc is not None:
        raise exc()
