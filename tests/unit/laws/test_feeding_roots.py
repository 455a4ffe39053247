"""The batch clamp solver's vectorised root finder (feeding._increasing_roots) on closed forms.

Tolerances: the finder stops at |g| <= tolerance·scale; for g = x³ - c with c ~ 1 that is
a root error of about tolerance / (3x²), so 1e-12 relative is asserted with tolerance 1e-14.
"""

import numpy as np
import pytest

from headopt.laws.feeding.roots import _increasing_roots

C = np.array([0.2, 1.0, 3.0, 7.5, 0.9])
ROOTS = np.cbrt(C)


def _cubic(with_slope):
    def residual(x, active):
        g = x[active] ** 3 - C[active]
        return g, (3 * x[active] ** 2 if with_slope else None)
    return residual


def _solve(residual, active, first=None, **kw):
    n = C.size
    lo, hi = np.zeros(n), np.full(n, 2.0)
    first = np.full(n, 1.0) if first is None else first
    opts = {"tolerance": 1e-14, "max_iterations": 100} | kw
    return _increasing_roots(residual, lo, hi, -C, 8.0 - C, first, active, np.ones(n),
                             np.full(n, 2.0), opts["tolerance"], opts["max_iterations"])


@pytest.mark.parametrize("with_slope", [True, False], ids=["newton", "illinois"])
def test_cube_roots(with_slope):
    calls = []
    cubic = _cubic(with_slope)

    def counted(x, active):
        calls.append(active.size)
        return cubic(x, active)

    x = _solve(counted, np.arange(C.size))
    np.testing.assert_allclose(x, ROOTS, rtol=1e-12)
    # superlinear steps, not bisection (which needs ~50 halvings of [0, 2] for 1e-14)
    assert len(calls) <= 15


def test_inactive_designs_keep_their_first_point():
    first = np.array([5.0, 1.0, 1.0, -3.0, 1.0])
    x = _solve(_cubic(True), np.array([1, 2, 4]), first=first)
    assert x[0] == 5.0 and x[3] == -3.0
    np.testing.assert_allclose(x[[1, 2, 4]], ROOTS[[1, 2, 4]], rtol=1e-12)


def test_a_useless_slope_falls_back_to_bisection():
    # a slope of zero (or negative) never gives a Newton step: pure bisection, which
    # stops when the bracket is 4 eps x 2 wide, so the root is within that of the truth
    def residual(x, active):
        return x[active] ** 3 - C[active], np.where(active % 2 == 0, 0.0, -1.0)

    x = _solve(residual, np.arange(C.size), tolerance=0.0)
    assert np.all(np.abs(x - ROOTS) <= 8 * np.finfo(float).eps * 2.0 + 1e-15)


def test_iteration_cap_returns_the_next_point_of_a_bisection():
    # with no usable step, k evaluations from the midpoint 1 of [0, 2] leave the bracket
    # at width 2 / 2**k and return its midpoint (the next, not evaluated, point)
    def residual(x, active):
        return x[active] ** 3 - C[active], np.zeros(active.size)

    for k in (1, 2, 5):
        x = _solve(residual, np.arange(C.size), max_iterations=k)
        assert np.all(np.abs(x - ROOTS) <= 2.0 / 2**k)


def test_roller_tip_radius_is_half_the_drum_plus_the_spike():
    from headopt.laws.feeding import RollerGeometry

    roller = RollerGeometry(diameter=0.35, width=0.2, rows=24, spikes_per_row_odd=4,
                            spikes_per_row_even=5, phase=0.0, spike_diameter=0.02,
                            spike_height=0.014,
                            front_cut_angle=0.785, back_cut_angle=0.785)
    assert roller.tip_radius == 0.35 / 2 + 0.014
