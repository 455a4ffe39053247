"""What both simulator models share.

Scene set-up, cutting table, grip law, hydraulics, drive control, detectors, events and
step records.

Importing this package first checks the versions of pymunk, numba and llvmlite
(:mod:`headopt._versions`): the compiled step loops (this package's numba helpers and the
planar loop's Chipmunk intrinsics) rely on their private internals, so an untested release
is refused here, before any compiled module is imported. Then numba is given a cache
folder if neither the sources' nor the user's is writable (:mod:`headopt.sim.numba_cache`:
an installed wheel in a read-only site-packages with no home folder), before any kernel is
decorated.
"""

from headopt._versions import check_supported

for _package in ("pymunk", "numba", "llvmlite"):
    check_supported(_package)

from pathlib import Path  # noqa: E402

from headopt.sim.numba_cache import ensure_cache_dir  # noqa: E402

ensure_cache_dir(Path(__file__).resolve().parent.parent)
