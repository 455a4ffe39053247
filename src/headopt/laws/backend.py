"""Backend-neutral mathematical helpers for the force laws.

Every force law in :mod:`headopt.laws` is written once and must evaluate both on
numpy arrays (vectorised, for Monte Carlo and the simulator) and on CasADi symbols
(``SX``/``MX``, for gradient-based optimisation with exact derivatives). The laws
therefore use plain arithmetic (``+ - * / **``) and the helpers of this module,
never ``math.*``, ``float()``, in-place updates or a Python ``if`` on a value.

Dispatch is by type: if any argument is a CasADi ``SX``, ``MX`` or ``DM``, the CasADi
function is used; otherwise numpy.

Guarded helpers (:func:`safe_sqrt`, :func:`safe_arcsin`, :func:`safe_arccos`)
clip their argument into the domain so that a value a hair outside it (round-off)
never produces NaN. They do not hide real errors: input validation belongs to the
law's public wrapper (see :func:`require_positive`).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

__all__ = [
    "is_symbolic",
    "sqrt",
    "sin",
    "cos",
    "tan",
    "arcsin",
    "arccos",
    "arctan",
    "arctan2",
    "exp",
    "log",
    "fabs",
    "floor",
    "as_constant",
    "fmin",
    "fmax",
    "clip",
    "where",
    "safe_sqrt",
    "safe_arcsin",
    "safe_arccos",
    "smooth_max",
    "smooth_min",
    "sum_all",
    "require_positive",
    "require_nonnegative",
    "require_in_range",
    "PI",
]

PI = np.pi

_SYMBOLIC_TYPES = (ca.SX, ca.MX, ca.DM)


_NUMERIC_TYPES = frozenset((float, int, np.float64, np.ndarray, bool, np.bool_))
_SYMBOLIC_TYPE_SET = frozenset(_SYMBOLIC_TYPES)


def is_symbolic(*values: Any) -> bool:
    """Return True if any value is a CasADi SX, MX or DM object.

    Exact-type checks go first: they are a few times cheaper than ``isinstance`` against
    CasADi's classes, which dominates the cost of a scalar law call.
    """
    for v in values:
        t = type(v)
        if t in _NUMERIC_TYPES:
            continue
        if t in _SYMBOLIC_TYPE_SET or isinstance(v, _SYMBOLIC_TYPES):
            return True
    return False


def _unary(np_fn, ca_fn):
    def fn(x):
        if is_symbolic(x):
            return ca_fn(x)
        return np_fn(x)

    fn.__name__ = np_fn.__name__
    fn.__doc__ = f"Backend-neutral ``{np_fn.__name__}`` (numpy or CasADi)."
    return fn


sqrt = _unary(np.sqrt, ca.sqrt)
sin = _unary(np.sin, ca.sin)
cos = _unary(np.cos, ca.cos)
tan = _unary(np.tan, ca.tan)
arcsin = _unary(np.arcsin, ca.asin)
arccos = _unary(np.arccos, ca.acos)
arctan = _unary(np.arctan, ca.atan)
exp = _unary(np.exp, ca.exp)
log = _unary(np.log, ca.log)
fabs = _unary(np.abs, ca.fabs)
floor = _unary(np.floor, ca.floor)


def as_constant(values, *like):
    """Return a numeric constant array in the backend of ``like``.

    A ``casadi.DM`` column if any of ``like`` is symbolic, else a float numpy array.
    """
    if is_symbolic(*like):
        return ca.DM(np.asarray(values, dtype=float).reshape(-1, 1))
    return np.asarray(values, dtype=float)


def arctan2(y, x):
    """Backend-neutral two-argument arctangent."""
    if is_symbolic(y, x):
        return ca.atan2(y, x)
    return np.arctan2(y, x)


def fmin(a, b):
    """Element-wise minimum (``np.minimum`` or ``casadi.fmin``)."""
    if is_symbolic(a, b):
        return ca.fmin(a, b)
    return np.minimum(a, b)


def fmax(a, b):
    """Element-wise maximum (``np.maximum`` or ``casadi.fmax``)."""
    if is_symbolic(a, b):
        return ca.fmax(a, b)
    return np.maximum(a, b)


def clip(x, lower, upper):
    """Clip ``x`` into ``[lower, upper]`` on either backend."""
    return fmin(fmax(x, lower), upper)


def where(condition, if_true, if_false):
    """Select element-wise: ``np.where`` or ``casadi.if_else``.

    On CasADi both branches are evaluated (as with numpy); keep both branches finite
    over the whole domain (use the ``safe_*`` helpers inside them).
    """
    if is_symbolic(condition, if_true, if_false):
        return ca.if_else(condition, if_true, if_false)
    return np.where(condition, if_true, if_false)


def safe_sqrt(x):
    """Square root of ``max(x, 0)``: finite for round-off negatives."""
    return sqrt(fmax(x, 0.0))


def safe_arcsin(x):
    """Arcsine of ``x`` clipped into ``[-1, 1]``."""
    return arcsin(clip(x, -1.0, 1.0))


def safe_arccos(x):
    """Arccosine of ``x`` clipped into ``[-1, 1]``."""
    return arccos(clip(x, -1.0, 1.0))


def smooth_max(a, b, width):
    """Smooth maximum ``(a + b + sqrt((a - b)**2 + width**2)) / 2``.

    Differentiable everywhere; exceeds ``max(a, b)`` by at most ``width / 2``.
    Use in optimisation models where a kink would upset a Newton method.
    """
    return 0.5 * (a + b + sqrt((a - b) ** 2 + width**2))


def smooth_min(a, b, width):
    """Smooth minimum ``(a + b - sqrt((a - b)**2 + width**2)) / 2``."""
    return 0.5 * (a + b - sqrt((a - b) ** 2 + width**2))


def sum_all(x):
    """Sum of all elements of an array or a CasADi matrix (returns a scalar)."""
    if is_symbolic(x):
        return ca.sum1(ca.sum2(x))
    return np.sum(x)


# ---------------------------------------------------------------------------
# validation helpers, used by public wrappers on numeric inputs only
# ---------------------------------------------------------------------------


def _numeric(value):
    return None if is_symbolic(value) else np.asarray(value, dtype=float)


def require_positive(name: str, value) -> None:
    """Raise ``ValueError`` naming ``name`` unless every element of value is > 0.

    Symbolic (CasADi) values are not checked: their domain is kept by the
    optimiser's variable bounds.
    """
    arr = _numeric(value)
    if arr is None:
        return
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0, got {value!r}")


def require_nonnegative(name: str, value) -> None:
    """Raise ``ValueError`` naming ``name`` unless every element of value is >= 0."""
    arr = _numeric(value)
    if arr is None:
        return
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0, got {value!r}")


def require_in_range(name: str, value, lower: float, upper: float) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``lower <= value <= upper``."""
    arr = _numeric(value)
    if arr is None:
        return
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if np.any(arr < lower) or np.any(arr > upper):
        raise ValueError(f"{name} must lie in [{lower}, {upper}], got {value!r}")
