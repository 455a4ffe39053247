"""The guarded use of numba's private ``_nrt`` option (headopt.sim.nrt)."""

from __future__ import annotations

import numba
import numpy as np
from numba import njit

from headopt.sim import nrt
from headopt.sim.nrt import without_refcounts


def test_the_option_is_used_where_numba_declares_it_and_left_out_elsewhere(monkeypatch):
    # the tested numba range (requirements/low.txt 0.60 to the lock's) declares it
    assert nrt.NRT_OPTION, numba.__version__
    assert without_refcounts(cache=True) == {"cache": True, "_nrt": False}
    monkeypatch.setattr(nrt, "NRT_OPTION", False)
    assert without_refcounts(cache=True) == {"cache": True}


def _total(a):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i]
    return s


def test_a_loop_compiled_without_reference_counts_gives_the_same_numbers():
    a = np.linspace(0.0, 1.0, 1001)
    plain = njit(_total)
    bare = njit(**without_refcounts())(_total)
    assert bare(a) == plain(a) == _total(a)
