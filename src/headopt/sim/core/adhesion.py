"""The c_adh table read in compiled code, by the table's own rule.

:func:`adhesion_at` is :meth:`headopt.head.performance.AdhesionTable.evaluate`'s
interpolation rule (bilinear in diameter and clamp force, the diameter clamped to the
grid, c_adh of the first load below it, F_e,max of the last load held beyond it) as the
same arithmetic in the same order, so its value is the table's to the bit (tested). The
planar model's contact loop (:mod:`headopt.sim.planar.kernel`) and the reduced model's
self-energised feed limits (:mod:`headopt.sim.reduced.arms`) read the table through it;
the feed limits, which read it station after station along a stem, through
:func:`adhesion_near`, the same value with its cells searched from the last ones.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["locate", "locate_near", "adhesion_at", "adhesion_near"]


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
def locate_near(grid, x, near):
    """:func:`locate`'s cell and weight, the cell searched by a walk from cell ``near``.

    The same result for any ``near`` (clamped to the grid's cells); a walk of a step or
    two where ``x`` moves little from the last call's, as along a stem, where a binary
    search takes its seven mispredicted branches every time. A NaN goes to :func:`locate`.
    """
    n = len(grid)
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    if x != x:
        return locate(grid, x)
    lo = min(max(near, 0), n - 2)
    while grid[lo + 1] <= x:  # stops at n - 2 at the latest: x < grid[n - 1]
        lo += 1
    while grid[lo] > x:  # stops at 0 at the latest: x > grid[0]
        lo -= 1
    # grid[lo] <= x < grid[lo + 1]: the cell searchsorted(side="right") - 1 gives
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo])


@njit(cache=True, inline="always")
def _bilinear(ad_f, ad_c, i, u, j, v, f):
    """The table's value in cell (``i``, ``j``) at weights (``u``, ``v``), clamp ``f`` [N]."""
    i1 = min(i + 1, ad_c.shape[0] - 1)
    c = ((1 - u) * (1 - v) * ad_c[i, j] + u * (1 - v) * ad_c[i1, j]
         + (1 - u) * v * ad_c[i, j + 1] + u * v * ad_c[i1, j + 1])
    f_last = ad_f[len(ad_f) - 1]
    if f > f_last:
        c = c * (f_last / f)
    return c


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
    j, v = locate(ad_f, f)
    return _bilinear(ad_f, ad_c, i, u, j, v, f)


@njit(cache=True, inline="always")
def adhesion_near(ad_d, ad_f, ad_c, d, f, i_near, j_near):
    """:func:`adhesion_at`'s value, its cells searched from (``i_near``, ``j_near``).

    Returns the value and the cells it was read in (the next call's ``i_near``,
    ``j_near``): :func:`locate_near`.
    """
    if len(ad_d) == 1:
        i, u = 0, 0.0
    else:
        i, u = locate_near(ad_d, d, i_near)
    j, v = locate_near(ad_f, f, j_near)
    return _bilinear(ad_f, ad_c, i, u, j, v, f), i, j
