"""Backend-neutral helpers: numpy and CasADi give the same numbers."""

import casadi as ca
import numpy as np
import pytest

from headopt.laws import backend as B


def _eval(fn, *xs):
    syms = [ca.SX.sym(f"x{i}") for i in range(len(xs))]
    f = ca.Function("f", syms, [fn(*syms)])
    return float(f(*xs))


@pytest.mark.parametrize(
    ("fn", "args"),
    [
        (B.sqrt, (2.0,)),
        (B.sin, (0.3,)),
        (B.cos, (0.3,)),
        (B.tan, (0.3,)),
        (B.arcsin, (0.3,)),
        (B.arccos, (0.3,)),
        (B.arctan, (0.3,)),
        (B.exp, (0.3,)),
        (B.log, (0.3,)),
        (B.fabs, (-0.3,)),
        (B.arctan2, (0.3, -0.5)),
        (B.fmin, (0.3, 0.5)),
        (B.fmax, (0.3, 0.5)),
        (lambda x: B.clip(x, 0.0, 1.0), (1.3,)),
        (lambda x: B.where(x > 0, x, -x), (-0.4,)),
        (B.safe_sqrt, (-1e-18,)),
        (B.safe_arcsin, (1.0 + 1e-15,)),
        (B.safe_arccos, (-1.0 - 1e-15,)),
        (lambda a, b: B.smooth_max(a, b, 0.1), (0.3, 0.35)),
        (lambda a, b: B.smooth_min(a, b, 0.1), (0.3, 0.35)),
    ],
)
def test_numpy_and_casadi_agree(fn, args):
    # same IEEE operations on both sides: agreement to round-off (1e-12 relative)
    num = float(fn(*[np.float64(a) for a in args]))
    sym = _eval(fn, *args)
    assert np.isfinite(num)
    assert sym == pytest.approx(num, rel=1e-12, abs=1e-300)


def test_smooth_max_bounds():
    a = np.linspace(-1, 1, 101)
    w = 0.05
    m = B.smooth_max(a, 0.0, w)
    assert np.all(m >= np.maximum(a, 0.0))
    assert np.all(m - np.maximum(a, 0.0) <= w / 2 + 1e-15)


def test_is_symbolic_and_sum():
    x = ca.SX.sym("x", 3)
    assert B.is_symbolic(1.0, x)
    assert not B.is_symbolic(1.0, np.ones(3))
    assert B.sum_all(np.ones((2, 3))) == 6.0
    f = ca.Function("f", [x], [B.sum_all(x)])
    assert float(f([1, 2, 3])) == 6.0


@pytest.mark.parametrize(
    ("check", "value", "ok"),
    [
        (B.require_positive, 1.0, True),
        (B.require_positive, 0.0, False),
        (B.require_positive, np.nan, False),
        (B.require_nonnegative, 0.0, True),
        (B.require_nonnegative, -1e-9, False),
    ],
)
def test_validation_names_argument(check, value, ok):
    if ok:
        check("spike_diameter", value)
    else:
        with pytest.raises(ValueError, match="spike_diameter"):
            check("spike_diameter", value)
    check("spike_diameter", ca.SX.sym("d"))  # symbolic values are not checked


def test_require_in_range():
    B.require_in_range("angle", 0.5, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"angle must lie in \[0.0, 1.0\]"):
        B.require_in_range("angle", 1.5, 0.0, 1.0)
