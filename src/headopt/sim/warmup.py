"""Compiling the simulator's kernels ahead, and saying so when a run has to.

The step loops of both models are numba functions compiled with ``cache=True``: the
first run on a machine compiles them (a minute or two on two busy cores) and writes the
machine code to numba's cache; every later process loads it from there in a second or
two. :func:`needs_compile` tells, before a run, whether a model's kernels are in the
cache yet; :func:`prepare` compiles a model on a tiny trunk (a 4 m cylinder with one
branch, every drive), saying what it does and how long it took; :func:`warm_up` does that
for every model (``headopt warm-up``).
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Iterable

from headopt.sim.names import DRIVES, FIDELITIES

__all__ = ["KERNEL_MODULES", "needs_compile", "prepare", "warm_up", "COMPILE_ESTIMATE_S"]

#: the modules holding each model's compiled functions
KERNEL_MODULES = {
    "planar": ("headopt.sim.planar.kernel", "headopt.sim.planar.step_loop"),
    "reduced": ("headopt.sim.reduced.kernel", "headopt.sim.reduced.lift"),
}

#: rough compile time of each model's kernels on two busy cores [s] (measured with
#: ``headopt warm-up`` on a 2-core machine shared with other jobs), shown beforehand
COMPILE_ESTIMATE_S = {"planar": 100.0, "reduced": 20.0}


def _entry_points(fidelity: str) -> list:
    """The numba functions of a model callable from Python (not the inlined helpers)."""
    from numba.core.registry import CPUDispatcher

    out = []
    for name in KERNEL_MODULES[fidelity]:
        module = importlib.import_module(name)
        for obj in vars(module).values():
            if (isinstance(obj, CPUDispatcher) and obj.__module__ == name
                    and obj.targetoptions.get("inline", "never") == "never"):
                out.append(obj)
    return out


def _in_cache(dispatcher) -> bool:
    """Whether the function is compiled in this process or has machine code in the cache."""
    if dispatcher.signatures:
        return True
    cache = getattr(dispatcher, "_cache", None)
    try:
        # numba's cache index (a mapping of signatures to files), empty when the source
        # changed since it was written; a private layout, so any surprise means "unknown"
        return bool(cache._cache_file._load_index())  # noqa: SLF001
    except Exception:  # noqa: BLE001 -- an unknown layout: assume it must compile
        return False


def needs_compile(fidelity: str) -> bool:
    """Whether the next run of ``fidelity`` will compile kernels (none cached yet).

    Parameters
    ----------
    fidelity : {"planar", "reduced"}
        The model.

    Returns
    -------
    bool
        True when some compiled function of the model is neither loaded in this process
        nor in numba's cache.
    """
    if fidelity not in KERNEL_MODULES:
        from headopt.errors import UnknownNameError

        raise UnknownNameError("fidelity", fidelity, FIDELITIES)
    return not all(_in_cache(d) for d in _entry_points(fidelity))


def _tiny_runs(fidelity: str) -> None:
    """Simulate a 4 m cylinder with one branch on every drive and roller contact."""
    import numpy as np

    from headopt.sim.api import simulate
    from headopt.sim.names import ROLLER_CONTACTS
    from headopt.sim.result import Settings
    from headopt.sim.trunk import BranchSpec, TrunkProfile

    trunk = TrunkProfile.straight_cylinder(4.0, 0.3,
                                           branches=[BranchSpec(1.6, 1.0, 0.03, np.pi / 2)])
    contacts = ROLLER_CONTACTS if fidelity == "planar" else ROLLER_CONTACTS[:1]
    for drive in DRIVES:
        for contact in contacts:
            simulate("kesla25rh_like", trunk, feed_speed=4.0, fidelity=fidelity, drive=drive,
                     settings=Settings(roller_contact=contact))
    if fidelity == "reduced":  # the batch route's loops over many runs, serial and parallel
        from headopt.sim.batch import simulate_many

        for threads in (1, 2):
            simulate_many("kesla25rh_like", [trunk, trunk], feed_speed=4.0, threads=threads)


def prepare(fidelity: str, say: Callable[[str], None] | None = None) -> float | None:
    """Compile ``fidelity``'s kernels if they are not cached, saying so; return the time.

    Parameters
    ----------
    fidelity : {"planar", "reduced"}
        The model.
    say : callable, optional
        Receives a line before compiling (what and roughly how long) and one after (how
        long it took).

    Returns
    -------
    float or None
        Seconds spent compiling, or None when nothing had to be compiled.
    """
    if not needs_compile(fidelity):
        return None
    tell = say or (lambda message: None)
    tell(f"compiling the {fidelity} simulator's kernels (first run only, about "
         f"{COMPILE_ESTIMATE_S[fidelity]:.0f} s on 2 cores; later runs load them from "
         "numba's cache)...")
    t0 = time.perf_counter()
    _tiny_runs(fidelity)
    seconds = time.perf_counter() - t0
    tell(f"compiled the {fidelity} simulator in {seconds:.0f} s")
    return seconds


def warm_up(fidelities: Iterable[str] = FIDELITIES,
            say: Callable[[str], None] | None = None) -> dict[str, float | None]:
    """Compile every model's kernels ahead (``headopt warm-up``).

    Returns
    -------
    dict
        Fidelity -> seconds spent compiling, None where the cache already had them.
    """
    return {fidelity: prepare(fidelity, say) for fidelity in fidelities}
