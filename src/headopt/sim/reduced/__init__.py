"""The reduced model: feed and cutting on one axis, stepped by a numba-compiled loop.

``run`` drives a run, ``kernel`` is the compiled step loop. Importing this package runs the
simulator's version guard (:mod:`headopt.sim.core`).
"""

import headopt.sim.core  # noqa: F401  (the version guard, before numba loads)
