"""The episode detectors shared by both fidelity levels (headopt.sim.core.detectors).

* closed-form cases of each detector (sample durations exact in binary, so every time
  is exact);
* property-based: each detector equals, to the last bit, the running state machine it
  replaces (a clock ticking with the samples, as the planar model's detectors and the
  reduced kernel's slip log were written), and its intervals are ordered, disjoint and
  inside the record.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from headopt.sim.core import detectors as D

T_SAMPLE = 0.25  # exact in binary: the closed-form times below are exact


def _times(n: int, dt: float = T_SAMPLE) -> np.ndarray:
    return np.arange(1, n + 1) * dt  # the time of each sample (after its step)


def _flags(text: str) -> np.ndarray:
    return np.array([c == "x" for c in text])


def _as_lists(ep: D.Episodes):
    return (ep.start.tolist(), ep.end.tolist(), ep.peak.tolist(), ep.closed_at.tolist())


# ---------------------------------------------------------------- closed-form cases

def test_runs_of_a_flag():
    first, stop = D.runs(_flags("..xxx.x..xx"))
    assert first.tolist() == [2, 6, 9] and stop.tolist() == [5, 7, 11]
    assert [a.tolist() for a in D.runs(np.zeros(0, dtype=bool))] == [[], []]
    assert [a.tolist() for a in D.runs(_flags("xxx"))] == [[0], [3]]


def test_flagged_runs_end_at_the_first_sample_without_the_flag():
    t = _times(10)
    ep = D.flagged(t, _flags(".xx...xxxx"), t_end=9.0)
    # first run: samples 1-2 (t 0.5, 0.75), over at sample 3 (t 1.0); second open
    assert _as_lists(ep) == ([0.5, 1.75], [1.0, 9.0], [0.0, 0.0], [3, -1])
    assert len(ep) == 2


def test_held_counts_only_runs_that_last_the_hold_time():
    t = _times(12)
    mag = np.arange(12.0)
    # hold 0.5 s = 2 samples: the run of 1 sample never locks, the run of 3 does, from
    # 0.5 s before the sample that reached it; the last run is open at the end
    ep = D.held(t, _flags(".x..xxx..xxx"), T_SAMPLE, 0.5, t_end=7.0, magnitude=mag)
    assert ep.start.tolist() == [1.5 - 0.5, 2.75 - 0.5]
    assert ep.end.tolist() == [2.0, 7.0]
    assert ep.peak.tolist() == [6.0, 11.0]  # the largest over the whole run
    assert ep.closed_at.tolist() == [7, -1]
    assert len(D.held(t, _flags(".x..xxx..xxx"), T_SAMPLE, 1.0, 7.0)) == 0


def test_released_joins_runs_closer_than_the_release_time():
    t = _times(16)
    slip = np.array([0, 2, -3, 0, 1, 0, 0, 0, 0, 0, 5, 0, 0, 0, 0, 0], dtype=float)
    # release 0.75 s = 3 quiet samples: the gap of 1 sample is bridged, the episode of
    # samples 1-4 closes at sample 7 and ends 0.75 s earlier (where the quiet began)
    ep = D.released(t, slip != 0, T_SAMPLE, 0.75, t_end=4.0, magnitude=slip)
    assert _as_lists(ep) == ([0.5, 2.75], [2.0 - 0.75, 3.5 - 0.75], [3.0, 5.0], [7, 13])
    # the record ends before the quiet time is over: open
    ep = D.released(t[:12], slip[:12] != 0, T_SAMPLE, 0.75, t_end=3.0, magnitude=slip[:12])
    assert ep.end.tolist() == [1.25, 3.0] and ep.closed_at.tolist() == [7, -1]


def test_modes_of_an_integrator():
    dt = 0.125
    mode = np.array([0, 1, 1, 2, 1, 2, 0, 0, 1, 1])
    speed = np.array([0, 0.5, 0.25, 0, 0.75, 0, 0, 0, 0.125, 1.0])
    ep = D.modes(mode, dt, t_end=10 * dt, magnitude=speed)
    # steps 1-3 (left at the end of step 3), 4-5 touching it, 8-9 still on at the end
    assert ep.start.tolist() == [1 * dt, 4 * dt, 8 * dt]
    assert ep.end.tolist() == [4 * dt, 6 * dt, 10 * dt]
    assert ep.peak.tolist() == [0.5, 0.75, 1.0]
    assert ep.closed_at.tolist() == [3, 5, -1]
    # a mode entered and left within one step is an episode of one step
    one = D.modes(np.array([0, 2, 0]), dt, 3 * dt)
    assert _as_lists(one) == ([dt], [2 * dt], [0.0], [1])


# ------------------------------------------------- the running state machines replaced

def _clock_released(t, flag, mag, t_sample, release, t_end):
    out, on, quiet, start, peak = [], False, 0.0, math.nan, 0.0
    for q in range(len(t)):
        if flag[q]:
            if not on:
                start, peak = float(t[q]), 0.0
            on, quiet = True, 0.0
            peak = max(peak, abs(float(mag[q])))
        elif on:
            quiet += t_sample
            if quiet >= release:
                out.append((start, float(t[q]) - quiet, peak, q))
                on = False
    if on:
        out.append((start, t_end, peak, -1))
    return out


def _clock_held(t, flag, mag, t_sample, hold, t_end):
    out, locked, clock, start, peak = [], False, 0.0, math.nan, 0.0
    for q in range(len(t)):
        if flag[q]:
            clock += t_sample
            peak = max(peak, float(mag[q]))
            if not locked and clock >= hold:
                locked, start = True, float(t[q]) - clock
        elif locked or clock:
            if locked:
                out.append((start, float(t[q]), peak, q))
            locked, clock, peak = False, 0.0, 0.0
    if locked:
        out.append((start, t_end, peak, -1))
    return out


def _clock_flagged(t, flag, t_end):
    out, on, start = [], False, math.nan
    for q in range(len(t)):
        if flag[q] and not on:
            start = float(t[q])
        if not flag[q] and on:
            out.append((start, float(t[q]), 0.0, q))
        on = bool(flag[q])
    if on:
        out.append((start, t_end, 0.0, -1))
    return out


def _clock_modes(mode, speed, dt, t_end):
    out, on, start, peak = [], False, math.nan, 0.0
    for k in range(len(mode)):
        if mode[k] and not on:
            on, start, peak = True, k * dt, 0.0
        if mode[k] == 2:
            out.append((start, k * dt + dt, peak, k))
            on = False
        elif mode[k] == 1 and speed[k] > peak:
            peak = float(speed[k])
    if on:
        out.append((start, t_end, peak, -1))
    return out


def _rows(ep: D.Episodes):
    return list(zip(*_as_lists(ep), strict=True))


def _check_intervals(rows, t_lo, t_end):
    """Ordered, disjoint, inside [t_lo, t_end]; an end counted back from a later sample
    (less a clock's sum) or forward by a step may miss its exact value by rounding."""
    tol = 1e-12
    for (_, e0, _, _), (s1, _, _, _) in zip(rows, rows[1:], strict=False):
        assert e0 <= s1 + tol
    for s, e, p, _ in rows:
        assert t_lo <= s <= e + tol and e <= t_end + tol and p >= 0.0


_FLAGS = st.lists(st.booleans(), min_size=0, max_size=120)
_STEP = st.sampled_from([1e-3, 0.01, 0.02, 0.1, 0.25, 1.0 / 3.0])


@settings(max_examples=300, deadline=None)
@given(flags=_FLAGS, t_sample=_STEP, n_release=st.floats(0.0, 12.0), seed=st.integers(0, 99))
def test_released_equals_the_running_clock(flags, t_sample, n_release, seed):
    flag = np.array(flags, dtype=bool)
    t = np.arange(1, len(flag) + 1) * t_sample
    mag = np.random.default_rng(seed).normal(size=len(flag))
    release = n_release * t_sample
    t_end = (len(flag) + 1) * t_sample
    got = _rows(D.released(t, flag, t_sample, release, t_end, mag))
    assert got == _clock_released(t, flag, mag, t_sample, release, t_end)
    _check_intervals(got, 0.0, t_end)


@settings(max_examples=300, deadline=None)
@given(flags=_FLAGS, t_sample=_STEP, n_hold=st.floats(0.0, 12.0), seed=st.integers(0, 99))
def test_held_equals_the_running_clock(flags, t_sample, n_hold, seed):
    flag = np.array(flags, dtype=bool)
    t = np.arange(1, len(flag) + 1) * t_sample
    mag = np.abs(np.random.default_rng(seed).normal(size=len(flag))) * 1e3 + 1.0
    hold = n_hold * t_sample
    t_end = (len(flag) + 1) * t_sample
    got = _rows(D.held(t, flag, t_sample, hold, t_end, mag))
    assert got == _clock_held(t, flag, mag, t_sample, hold, t_end)
    _check_intervals(got, -t_sample, t_end)  # a run from the first sample starts at 0
    for s, e, _, _ in got:
        assert e - s >= hold - 1e-9 * max(hold, 1.0)


@settings(max_examples=300, deadline=None)
@given(flags=_FLAGS, t_sample=_STEP)
def test_flagged_equals_the_running_clock(flags, t_sample):
    flag = np.array(flags, dtype=bool)
    t = np.arange(1, len(flag) + 1) * t_sample
    t_end = (len(flag) + 1) * t_sample
    got = _rows(D.flagged(t, flag, t_end))
    assert got == _clock_flagged(t, flag, t_end)
    _check_intervals(got, 0.0, t_end)
    # every flagged sample lies in exactly one episode
    inside = np.zeros(len(flag), dtype=bool)
    for s, e, _, _ in got:
        inside |= (t >= s) & (t < e)
    assert np.array_equal(inside, flag)


# an integrator's mode record: steps out of it, steps in it, then the step that left it
# (touching the next episode when the gap is 0), and maybe an episode still on at the end
_EPISODE = st.tuples(st.integers(0, 6), st.integers(0, 8))


@settings(max_examples=300, deadline=None)
@given(episodes=st.lists(_EPISODE, max_size=12), tail=st.tuples(st.integers(0, 5),
                                                                 st.integers(0, 6)),
       dt=_STEP, seed=st.integers(0, 99))
def test_modes_equals_the_running_clock(episodes, tail, dt, seed):
    mode = [c for gap, on in episodes for c in [0] * gap + [1] * on + [2]]
    mode += [0] * tail[0] + [1] * tail[1]
    code = np.array(mode, dtype=np.int8)
    speed = np.where(code == 1, np.abs(np.random.default_rng(seed).normal(size=len(code))),
                     0.0)
    t_end = len(code) * dt
    got = _rows(D.modes(code, dt, t_end, speed))
    assert got == _clock_modes(code, speed, dt, t_end)
    _check_intervals(got, 0.0, t_end)
    assert sum(1 for r in got if r[3] >= 0) == int(np.count_nonzero(code == 2))


@pytest.mark.parametrize("detector", ["flagged", "held", "released"])
def test_no_flag_no_episode(detector):
    t = _times(20)
    flag = np.zeros(20, dtype=bool)
    args = {"flagged": (t, flag, 5.0), "held": (t, flag, T_SAMPLE, 0.0, 5.0),
            "released": (t, flag, T_SAMPLE, 0.5, 5.0)}[detector]
    assert len(getattr(D, detector)(*args)) == 0
