"""The feed command and the stall monitor, shared by both fidelity levels.

Compiled (numba) and inlined into the step loops of the planar model
(:mod:`headopt.sim.planar.kernel`) and of the reduced model
(:mod:`headopt.sim.reduced.kernel`), so both follow one definition:

* the operator's speed command slews towards its target at a fixed rate;
* the stall clock runs while the command asks for (nearly) full forward speed and a
  branch is engaged; a stall is declared when it has run for ``stall_time`` and the
  trunk advanced less than ``stall_distance`` over that window.
"""

from __future__ import annotations

from numba import njit

__all__ = ["FULL_COMMAND_FRACTION", "slew", "stall_clock", "stalled"]

#: The stall clock runs only while the command is at least this fraction of the feed speed.
FULL_COMMAND_FRACTION = 0.99


@njit(cache=True, inline="always")
def slew(v_cmd, target, step):
    """The command after one step of at most ``step`` [m/s] towards ``target``."""
    if v_cmd < target:
        return min(target, v_cmd + step)
    return max(target, v_cmd - step)


@njit(cache=True, inline="always")
def stall_clock(timer, forward, v_cmd, v_full, engaged, t_sample):
    """The stall clock after a sample [s]: runs while feeding forward at ``v_full``."""
    if forward and v_cmd >= v_full and engaged:
        return timer + t_sample
    return 0.0


@njit(cache=True, inline="always")
def stalled(timer, stall_time, progress, stall_distance):
    """Whether the clock has run ``stall_time`` with less than ``stall_distance`` of feed."""
    return timer >= stall_time and progress < stall_distance
