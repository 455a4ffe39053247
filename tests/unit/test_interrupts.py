"""Stop signals remembered until they get through (headopt.interrupts).

The failure it prevents, shown with a real finaliser: a SIGINT whose handler runs while
the garbage collector runs a ``__del__`` raises there, Python reports the exception as
"ignored" and goes on. Inside :func:`remembered` the next :func:`raise_swallowed` (the results
store's commit) or the end of the block raises it again.
"""

import contextlib
import gc
import signal
import sys

import pytest

from headopt import interrupts
from headopt.uq.store import ResultStore


class _SignalInFinaliser:
    """An object whose finaliser receives SIGINT (its handler runs inside ``__del__``)."""

    def __del__(self):
        signal.raise_signal(signal.SIGINT)


class _Stop(KeyboardInterrupt):
    pass


@contextlib.contextmanager
def _unraisable():
    """What Python reports as "Exception ignored" within the block (collected, not
    printed). Set in the test's body: pytest puts its own hook around each test call."""
    seen, before = [], sys.unraisablehook
    sys.unraisablehook = seen.append
    try:
        yield seen
    finally:
        sys.unraisablehook = before


def _swallow_in_finaliser():
    obj = _SignalInFinaliser()
    del obj
    gc.collect()


def test_python_loses_a_sigint_raised_in_a_finaliser():
    # the default handler: the KeyboardInterrupt is reported as ignored, nothing raises
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with _unraisable() as unraisable:
        _swallow_in_finaliser()
    assert [type(u.exc_value) for u in unraisable] == [KeyboardInterrupt]
    interrupts.raise_swallowed()  # outside a remembered block: nothing to raise


def test_the_next_check_raises_a_signal_swallowed_in_a_finaliser():
    with (_unraisable() as unraisable, pytest.raises(_Stop),
          interrupts.remembered({signal.SIGINT: _Stop})):
        _swallow_in_finaliser()
        assert unraisable == []  # noted, not reported
        assert interrupts.swallowed() is _Stop
        interrupts.raise_swallowed()
        pytest.fail("raise_swallowed() did not raise the swallowed signal")  # pragma: no cover
    assert interrupts.swallowed() is None


def test_leaving_the_block_raises_a_swallowed_signal_and_restores_the_handler():
    before = signal.getsignal(signal.SIGINT)
    with (_unraisable(), pytest.raises(_Stop),
          interrupts.remembered({signal.SIGINT: _Stop})):
        assert signal.getsignal(signal.SIGINT) is not before
        _swallow_in_finaliser()
    assert signal.getsignal(signal.SIGINT) is before
    assert interrupts.swallowed() is None
    interrupts.raise_swallowed()


def test_a_signal_that_gets_through_is_not_raised_again():
    # caught by the code it was raised in (as pytest.raises does here): not a lost stop
    with interrupts.remembered({signal.SIGINT: _Stop}):
        with pytest.raises(_Stop):
            signal.raise_signal(signal.SIGINT)
        assert interrupts.swallowed() is None
        interrupts.raise_swallowed()


def test_other_unraisable_exceptions_still_reach_the_previous_hook():
    class Faulty:
        def __del__(self):
            raise RuntimeError("a finaliser's own error")

    with _unraisable() as unraisable, interrupts.remembered({signal.SIGINT: _Stop}):
        obj = Faulty()
        del obj
        gc.collect()
    assert [type(u.exc_value) for u in unraisable] == [RuntimeError]


def test_a_results_store_commit_raises_a_swallowed_signal_after_keeping_its_row(
        tmp_path):
    path = tmp_path / "evaluations.sqlite"
    with _unraisable(), ResultStore(path) as db:
        with pytest.raises(_Stop), interrupts.remembered({signal.SIGINT: _Stop}):
            db.write([("a", 0, "ok", None, {"y": 1.0}, 0.1)])
            _swallow_in_finaliser()
            db.write([("b", 1, "ok", None, {"y": 2.0}, 0.1)])
            pytest.fail("the commit did not raise the swallowed signal")  # pragma: no cover
        assert db.keys() == {"a", "b"}


def test_a_signal_ignored_on_entry_stays_ignored():
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupts.remembered({signal.SIGINT: _Stop}):
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            signal.raise_signal(signal.SIGINT)  # ignored: nothing raises
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)
