"""Named records for the compiled kernels' state (one convention for both fidelity levels).

Each numba kernel (:mod:`headopt.sim.planar.kernel`, :mod:`headopt.sim.reduced.kernel`)
takes its scalars as NumPy structured arrays of one element, found by field name:

* ``config``: what the run is set up with (read only in the kernel);
* ``state``: what the kernel changes and hands back (counters, clocks, final state);

and its items (knives, rollers, branches, cuts, event-log rows) as structured arrays of
one record per item. Variable-length arrays travel in named tuples. In the kernel a
record is read as ``cfg = config[0]`` then ``cfg.dt``; numba compiles a field to a load at
its offset (no cost against positional arguments). The same source run by the
interpreter (the tests' second route) gets :func:`interpreted` views, whose records
allow the same attribute access.

This module imports only NumPy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["record_type", "new_record", "new_items", "interpreted"]


def record_type(floats: tuple[str, ...] = (), ints: tuple[str, ...] = (),
                flags: tuple[str, ...] = ()) -> np.dtype:
    """An aligned record type: float64 fields, then int64 fields, then boolean fields."""
    return np.dtype([(n, np.float64) for n in floats] + [(n, np.int64) for n in ints]
                    + [(n, np.bool_) for n in flags], align=True)


def new_record(dtype: np.dtype, **values) -> np.ndarray:
    """A zeroed one-element array of ``dtype`` with the given fields set.

    An unknown field name raises ``ValueError`` naming it and the valid ones.
    """
    unknown = values.keys() - set(dtype.names)
    if unknown:
        raise ValueError(f"no field {sorted(unknown)[0]!r} in this record; fields: "
                         f"{dtype.names}")
    rec = np.zeros(1, dtype=dtype)
    if values:  # one assignment of the whole record (a field at a time costs ~1 us each)
        rec[0] = tuple(values.get(name, 0) for name in dtype.names)
    return rec


def new_items(dtype: np.dtype, n: int, *, zeroed: bool = True) -> np.ndarray:
    """An array of ``n`` records of ``dtype``, zeroed unless ``zeroed=False``.

    A buffer the kernel fills before it reads it is better left unzeroed: a large zeroed
    array comes as fresh pages that fault in as the kernel first writes them (measured:
    2-3 ms a planar run), where an unzeroed one can reuse freed memory.
    """
    return np.zeros(n, dtype=dtype) if zeroed else np.empty(n, dtype=dtype)


def interpreted(arr: np.ndarray) -> np.ndarray:
    """A view of a structured array whose records allow attribute access in Python."""
    return arr.view(np.recarray)
