"""The planar multibody model: a pymunk (Chipmunk) space stepped by a numba-compiled loop.

``run`` drives a run, ``space`` builds the bodies and joints, ``kernel`` is the compiled
step loop, ``chipmunk`` its calls into Chipmunk's C API, ``books`` its step records and
energy books, ``measures`` the output columns and detector flags read from those records.
Importing this package runs the simulator's version guard (:mod:`headopt.sim.core`).
"""

import headopt.sim.core  # noqa: F401  (the version guard, before pymunk and numba load)
