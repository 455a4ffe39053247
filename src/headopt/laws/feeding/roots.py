"""A vectorised root finder for increasing residuals: the batch route's clamp solve.

Each of many independent problems has a residual increasing on its bracket; Newton
steps from the bracket's better end, kept inside the bracket (a step that leaves it
is replaced by regula falsi, a cycle by the midpoint), converge all problems at once.
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []


def _increasing_roots(residual, lo, hi, g_lo, g_hi, first, active, residual_scale,
                      width_scale, tolerance, max_iterations):
    """Roots of many increasing residuals at once, each in its bracket ``[lo, hi]``.

    ``residual(x, active) -> (g, slope)`` gives ``g_i(x_i)`` for the indices ``active``
    and either its derivative or ``None``. With a derivative each step is Newton's from
    the last point; without, it is the Illinois regula falsi step from the bracket ends
    (the end whose sign was kept twice in a row has its residual halved). A step outside
    the open bracket, or a Newton step on a slope that is not positive, is replaced by
    bisection. Newton steps can still cycle inside the bracket (two points on either
    side of the root, each step landing on the other, found on a real design): a Newton
    step is therefore also replaced by bisection whenever the last evaluation neither
    halved ``|g|`` nor halved the bracket width against the evaluation before it, so
    the bracket keeps shrinking and every design converges. Design ``i`` stops once
    ``|g_i| <= tolerance·residual_scale_i`` or its bracket is narrower than
    ``4·eps·width_scale_i``. A design still iterating after ``max_iterations``
    evaluations is returned at its next (not evaluated) point.

    Parameters
    ----------
    residual : callable
        As above; numpy arrays of the shape of ``active``.
    lo, hi : numpy.ndarray
        Bracket ends of every design (``g(lo) < 0 < g(hi)`` where active).
    g_lo, g_hi : numpy.ndarray
        Residuals at the bracket ends (read by the regula falsi steps only).
    first : numpy.ndarray
        First point of each active design; returned as is for the others.
    active : numpy.ndarray
        Indices of the designs to solve.
    residual_scale, width_scale : numpy.ndarray
        Per-design scales of the residual and of the bracket width.
    tolerance : float
        Relative tolerance on the residual [-].
    max_iterations : int
        Cap on the residual evaluations per design.

    Returns
    -------
    numpy.ndarray
        ``first`` with the roots of the active designs.
    """
    x = np.array(first, dtype=float)
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    g_lo, g_hi = np.array(g_lo, dtype=float), np.array(g_hi, dtype=float)
    side = np.zeros(x.shape)  # +1 when hi moved last, -1 when lo moved last
    last_g = np.full(x.shape, np.inf)  # |g| and bracket width at the previous evaluation
    last_width = np.full(x.shape, np.inf)
    for _ in range(max_iterations):
        if active.size == 0:
            break
        a = active
        g, slope = residual(x, a)
        pos = g > 0
        # the end of g's sign moves to x; the other end's g is halved if it stayed twice
        g_hi[a], g_lo[a] = (np.where(pos, g, np.where(side[a] == -1, 0.5 * g_hi[a], g_hi[a])),
                            np.where(pos, np.where(side[a] == 1, 0.5 * g_lo[a], g_lo[a]), g))
        hi[a] = np.where(pos, x[a], hi[a])
        lo[a] = np.where(pos, lo[a], x[a])
        side[a] = np.where(pos, 1.0, -1.0)
        stop = (np.abs(g) <= tolerance * residual_scale[a]) | \
            ((hi[a] - lo[a]) <= 4 * np.finfo(float).eps * width_scale[a])
        lo_a, hi_a = lo[a], hi[a]
        if slope is None:
            step = _falsi_point(lo_a, hi_a, g_lo[a], g_hi[a])
            usable = True
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                step = x[a] - g / slope
            width = hi_a - lo_a
            progress = (np.abs(g) <= 0.5 * last_g[a]) | (width <= 0.5 * last_width[a])
            last_g[a], last_width[a] = np.abs(g), width
            usable = (slope > 0) & progress
        x[a] = np.where(stop, x[a], _inside_or_bisect(step, usable, lo_a, hi_a))
        active = a[~stop]
    return x


def _inside_or_bisect(step, usable, lo, hi):
    """``step`` where usable and strictly inside ``(lo, hi)``, else the bracket's midpoint."""
    return np.where(usable & (step > lo) & (step < hi), step, 0.5 * (lo + hi))


def _falsi_point(lo, hi, g_lo, g_hi):
    """The regula falsi point of brackets ``[lo, hi]`` with end residuals ``g_lo, g_hi``."""
    return hi - g_hi * (hi - lo) / (g_hi - g_lo)
