"""numba's private ``_nrt`` option, guarded: step loops compiled without reference counts.

A compiled loop that binds arrays counts references in and out of every helper it
inlines: ~30 atomic increments and decrements a step of the reduced model's loop, 380 of
its 440 ns on a step with no cut. numba's CPU target takes ``_nrt=False`` to compile a
function without its runtime's reference counting, for a function that allocates
nothing (its arrays come from the caller). The option is private (not in numba's
documented ``njit`` options), so it is used only where the installed numba's CPU target
declares it; elsewhere the loops compile as usual, slower and with the same numbers.
"""

from __future__ import annotations

from typing import Any

__all__ = ["NRT_OPTION", "without_refcounts"]

try:  # the CPU target's options (numba 0.60-0.68 declare ``_nrt``)
    from numba.core.cpu import CPUTargetOptions

    NRT_OPTION: bool = hasattr(CPUTargetOptions, "_nrt")
except ImportError:  # pragma: no cover - a numba without that module
    NRT_OPTION = False


def without_refcounts(**options: Any) -> dict[str, Any]:
    """``njit`` options with reference counting off where numba takes that option.

    Only for a function that allocates no array, list or string (the caller makes them).
    """
    return {**options, "_nrt": False} if NRT_OPTION else dict(options)
