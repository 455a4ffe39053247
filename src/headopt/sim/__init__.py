"""Simulation of a head feeding and delimbing a trunk: planar multibody and reduced models.

``simulate(head, trunk, feed_speed=..., fidelity="planar"|"reduced", drive=...)`` returns
a :class:`SimulationResult` with KPIs, a time series and an event table.

Importing this package first checks the versions of pymunk, numba and llvmlite
(:mod:`headopt._versions`): the compiled planar loop relies on their private internals, so
an untested release is refused here, before any of its modules is imported. Then numba is
given a cache folder if neither the sources' nor the user's is writable
(:mod:`headopt.sim.numba_cache`).
"""

from headopt._versions import check_supported

for _package in ("pymunk", "numba", "llvmlite"):
    check_supported(_package)

from pathlib import Path  # noqa: E402

from headopt.sim.numba_cache import ensure_cache_dir  # noqa: E402

ensure_cache_dir(Path(__file__).resolve().parent)  # before any kernel is decorated

from headopt.head.model import load_head  # noqa: E402  (after the version check)
from headopt.sim.api import FIDELITIES, simulate  # noqa: E402
from headopt.sim.result import KPI_NAMES, Settings, SimulationResult, StallPolicy  # noqa: E402
from headopt.sim.trunk import BranchSpec, TrunkProfile  # noqa: E402

__all__ = ["FIDELITIES", "KPI_NAMES", "BranchSpec", "Settings", "SimulationResult",
           "StallPolicy", "TrunkProfile", "load_head", "simulate"]
