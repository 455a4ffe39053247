"""The c_adh table read in compiled code, by the table's own rule.

:func:`adhesion_at` is :meth:`headopt.head.performance.AdhesionTable.evaluate`'s
interpolation rule (bilinear in diameter and clamp force, the diameter clamped to the
grid, c_adh of the first load below it, F_e,max of the last load held beyond it) as the
same arithmetic in the same order, so its value is the table's to the bit (tested). The
planar model's contact loop (:mod:`headopt.sim.planar.kernel`) and the reduced model's
self-energised feed limits (:mod:`headopt.sim.reduced.arms`) read the table through it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["locate", "adhesion_at"]


@njit(cache=True, inline="always")
def locate(grid, x):
    """The cell ``i`` of an increasing ``grid`` holding ``x`` and ``x``'s weight in it.

    ``x`` is clamped to the grid: below it ``(0, 0.0)``, beyond it ``(n - 2, 1.0)``.
    """
    n = len(grid)
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    lo = np.searchsorted(grid, x, side="right") - 1
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo])


@njit(cache=True, inline="always")
def adhesion_at(ad_d, ad_f, ad_c, d, f):
    """c_adh of a table (``diameters``, ``clamp_forces``, ``values``) at ``d`` [m], ``f`` [N].

    The rule of :meth:`headopt.head.performance.AdhesionTable.evaluate`, bit for bit (a
    one-row table has no diameter weight).
    """
    if len(ad_d) == 1:
        i, u = 0, 0.0
    else:
        i, u = locate(ad_d, d)
    i1 = min(i + 1, len(ad_d) - 1)
    j, v = locate(ad_f, f)
    c = ((1 - u) * (1 - v) * ad_c[i, j] + u * (1 - v) * ad_c[i1, j]
         + (1 - u) * v * ad_c[i, j + 1] + u * v * ad_c[i1, j + 1])
    f_last = ad_f[len(ad_f) - 1]
    if f > f_last:
        c = c * (f_last / f)
    return c
