"""What both simulator models share.

Scene set-up, cutting table, grip law, hydraulics, drive control, detectors, events and
step records.

Importing this package first checks the versions of pymunk, numba and llvmlite
(:mod:`headopt._versions`): the compiled step loops (this package's numba helpers and the
planar loop's Chipmunk intrinsics) rely on their private internals, so an untested release
is refused here, before any compiled module is imported.
"""

from headopt._versions import check_supported

for _package in ("pymunk", "numba", "llvmlite"):
    check_supported(_package)
