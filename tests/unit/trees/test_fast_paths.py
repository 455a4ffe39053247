"""The generator's fast routes against independent slow routes, bit for bit.

Each fast route (issue 6) promises the same floating-point operations in the same order
as the plain code it replaced, so the comparisons below use ``==`` / ``array_equal``
(no tolerance): a reordered sum would show up as a 1-ulp difference and fail.
"""

import pickle
from dataclasses import fields

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from headopt.params import UnknownNameError
from headopt.trees import (
    TreeBranch,
    TreeParameterError,
    generate_tree,
    load_species,
    parameters_from_mapping,
    rules,
)
from headopt.trees import flexuosity as flex
from headopt.trees.generator import _cross, _unit
from headopt.trees.tree import _branches

FINITE = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)


# --------------------------------------------------------------- slow reference routes
def slow_sweep_of_lateral(z, w, *, min_bend_m=1.0, smoothing_m=0.5):
    """The one-direction sweep as first written: numpy.convolve and Python loops."""
    h = z[1] - z[0]
    win = max(int(round(smoothing_m / h)), 1)
    if win > 1 and w.size > win:
        pad = np.pad(w, (win // 2, win - 1 - win // 2), mode="edge")
        ws = np.convolve(pad, np.ones(win) / win, mode="valid")
    else:
        ws = w
    d2 = np.diff(ws, 2)
    scale = np.max(np.abs(d2)) if d2.size else 0.0
    splits = [0]
    if scale > 0:
        sig = np.where(np.abs(d2) > 1e-6 * scale, np.sign(d2), 0.0)
        nz = np.nonzero(sig)[0]
        if nz.size > 1:
            change = nz[1:][sig[nz[1:]] != sig[nz[:-1]]]
            prev = nz[:-1][sig[nz[1:]] != sig[nz[:-1]]]
            for a, b in zip(prev, change, strict=True):
                k = int((a + b) // 2) + 1
                if z[k] - z[splits[-1]] >= min_bend_m and z[-1] - z[k] >= min_bend_m:
                    splits.append(k)
    splits.append(z.size - 1)
    best, bends = 0.0, []
    for a, b in zip(splits[:-1], splits[1:], strict=True):
        length = z[b] - z[a]
        if length <= 0:
            continue
        seg_z = z[a:b + 1]
        chord = w[a] + (w[b] - w[a]) * (seg_z - z[a]) / length
        best = max(best, 100.0 * float(np.max(np.abs(w[a:b + 1] - chord))) / length)
        bends.append((float(z[a]), float(z[b])))
    return best, bends


def offsets(n, seed, *, rough):
    """A lateral offset [m] of n points: a few bows, plus kinks when ``rough``."""
    rng = np.random.default_rng(seed)
    z = np.linspace(0.0, 0.05 * (n - 1), n)
    w = sum(rng.normal(0, 0.02) * np.sin(np.pi * m * z / z[-1] + rng.uniform(0, 6))
            for m in range(1, 5))
    if rough:
        w = w + np.repeat(rng.normal(0, 0.002, n // 3 + 1), 3)[:n]
    return z, w


# ----------------------------------------------------------------------------- sweep
@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("rough", [False, True])
@pytest.mark.parametrize("smoothing", [0.0, 0.2, 0.5, 1.2])
def test_sweep_of_lateral_equals_the_slow_route(seed, rough, smoothing):
    # smoothing 1.2 m = 24 samples: the numpy.convolve branch (windows >= 16)
    z, w = offsets(140 + 37 * seed, seed, rough=rough)
    fast = flex.sweep_of_lateral(z, w, smoothing_m=smoothing)
    slow = slow_sweep_of_lateral(z, w, smoothing_m=smoothing)
    assert fast[0] == slow[0]
    assert fast[1] == slow[1]


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.integers(3, 80), elements=FINITE),
       st.floats(0.0, 0.6), st.floats(0.0, 1.5))
def test_sweep_of_lateral_equals_the_slow_route_on_any_offsets(w, smoothing, min_bend):
    z = np.linspace(0.0, 0.05 * (w.size - 1), w.size)
    fast = flex.sweep_of_lateral(z, w, smoothing_m=smoothing, min_bend_m=min_bend)
    slow = slow_sweep_of_lateral(z, w, smoothing_m=smoothing, min_bend_m=min_bend)
    assert fast[0] == slow[0] and fast[1] == slow[1]


@pytest.mark.parametrize("seed", [0, 1, 2, 17])
def test_all_directions_at_once_equal_one_direction_at_a_time(seed):
    tree = generate_tree("oak", seed, levels=1)
    z, w = flex._lateral_coordinates(tree.stem_points, 0.05)
    phi = np.pi * np.arange(18) / 18
    proj = w @ np.vstack([np.cos(phi), np.sin(phi)])
    slow = max(slow_sweep_of_lateral(z, proj[:, j])[0] for j in range(18))
    assert flex.sweep_cm_per_m(tree.stem_points) == slow


@pytest.mark.parametrize("win", range(2, 16))
def test_moving_average_equals_numpy_convolve_bit_for_bit(win):
    rng = np.random.default_rng(win)
    w = rng.normal(size=(5, 90)) * rng.uniform(1e-3, 10.0, (5, 1))
    fast = flex._smoothed(w, win)
    for row in range(5):
        pad = np.pad(w[row], (win // 2, win - 1 - win // 2), mode="edge")
        assert np.array_equal(fast[row], np.convolve(pad, np.ones(win) / win, mode="valid"))


def test_sweep_inputs_are_checked():
    z = np.linspace(0.0, 2.0, 41)
    with pytest.raises(ValueError, match="NaN or inf"):
        flex.sweep_of_lateral(z, np.where(z > 1.0, np.nan, 0.0))
    with pytest.raises(ValueError, match="same length"):
        flex.sweep_of_lateral(z, z[:-1])
    with pytest.raises(ValueError, match="must increase"):
        flex.sweep_of_lateral(z[::-1], z)
    with pytest.raises(ValueError, match="directions"):
        flex.sweep_cm_per_m(np.c_[0.1 * np.sin(z), 0 * z, z], directions=0)


# ----------------------------------------------------------------- vectors and records
@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 20), st.just(3)), elements=FINITE),
       arrays(np.float64, st.tuples(st.just(20), st.just(3)), elements=FINITE))
def test_cross_and_unit_equal_numpy_bit_for_bit(a, b):
    b = b[:a.shape[0]]
    assert np.array_equal(_cross(a, b), np.cross(a, b))
    n = np.linalg.norm(a, axis=-1, keepdims=True)
    assert np.array_equal(_unit(a), a / np.where(n > 0, n, 1.0))


def test_branch_records_equal_dataclass_construction():
    rec = [(3, 0, 1, 2.5, 0.3, 1.1, 0.08, 3.2, 0.09, 0.08, False, 2.4),
           (4, 3, 2, 0.5, -2.0, 0.7, 0.02, 0.9, 0.031, 0.02, True, 3.0)]
    fast = _branches(*zip(*rec, strict=True))
    slow = [TreeBranch(*r) for r in rec]
    assert fast == slow
    assert [hash(b) for b in fast] == [hash(b) for b in slow]
    assert pickle.loads(pickle.dumps(fast)) == slow
    assert [f.name for f in fields(TreeBranch)] == list(fast[0].__dict__)


@settings(max_examples=80, deadline=None)
@given(st.floats(0.0, 7.0), st.integers(1, 12),
       st.lists(st.sampled_from([0.0, 0.3, 1.0, 0.75]), min_size=12, max_size=12),
       st.floats(-0.5, 0.49))
def test_branch_counts_rule_equals_the_vectorised_rule(per_segment, n, weights, error):
    w = np.array(weights[:n])
    counts, err = rules.branch_counts_per_segment(per_segment, n, w, error)
    # the vectorised form used for many parents at once (generator._children)
    vec = np.zeros(n, dtype=int)
    e = np.array([error])
    for k in range(n):
        wanted = np.array([per_segment]) * w[k] + e
        c = np.where(w[k] > 0, np.floor(wanted + 0.5), 0).astype(int)
        vec[k] = max(c[0], 0)
        e = np.where(w[k] > 0, wanted - vec[k], e)
    assert np.array_equal(counts, vec) and err == float(e[0])


# ------------------------------------------------------------------------- parameters
def test_preset_draw_equals_full_validation():
    oak = load_species("oak")
    for seed in range(5):
        params, _ = oak.draw(np.random.default_rng(seed))
        full = parameters_from_mapping(params.values, name=oak.name, where=oak.source)
        assert params.values == full.values
        assert list(params.values) == list(full.values)
        assert params.defaults_used == oak.base.defaults_used
        assert params.source == oak.source


def test_with_values_reports_what_full_validation_reports():
    base = load_species("oak").base
    bad = {"1Branches": 2.5, "Shpe": 3, "Ratio": -1.0, "0CurveRes": "ten", "Flare": 0.4}
    with pytest.raises(TreeParameterError) as fast:
        base.with_values(**bad)
    merged = dict(base.values)
    merged.update(bad)
    with pytest.raises(TreeParameterError) as slow:
        parameters_from_mapping(merged, name=base.name, where=base.source)
    assert fast.value.problems == slow.value.problems
    assert len(fast.value.problems) == 4
    assert "did you mean 'Shape'" in str(fast.value)
    assert "Smooth" in base.defaults_used  # a name the preset leaves to its default
    good = base.with_values(Flare=0.4, Smooth=0.3, **{"1Branches": 12})
    full = parameters_from_mapping({**base.values, "Flare": 0.4, "Smooth": 0.3,
                                    "1Branches": 12}, name=base.name, where=base.source)
    assert good.values == full.values
    assert good.defaults_used == tuple(k for k in base.defaults_used if k != "Smooth")


def test_species_names_are_checked_without_listing_the_folder_each_time():
    assert load_species("oak") is load_species("oak")  # one parse per file version
    with pytest.raises(UnknownNameError, match="did you mean 'oak'"):
        load_species("oka")
    with pytest.raises(UnknownNameError):
        load_species("../species/oak")
    with pytest.raises(UnknownNameError):
        load_species("")


def test_branch_fields_keep_their_python_types():
    """Records built from numpy columns hold plain int/float/bool, as the dataclass says."""
    tree = generate_tree("chestnut", 5, levels=2)  # has a fork and branches
    kinds = {"int": int, "float": float, "bool": bool}
    for b in tree.branches[:20]:
        for f in fields(TreeBranch):
            assert type(getattr(b, f.name)) is kinds[f.type], f.name
    assert any(b.is_fork for b in tree.branches)


@pytest.mark.parametrize("harvested", [False, True])
def test_a_pickled_tree_is_the_same_tree(harvested):
    """A tree pickles its branches as one column per field (a population sent to a
    study's workers) and comes back equal in every field, its stem for the simulator
    the same to the bit; a pickle of a record per branch (before) still loads."""
    from headopt.sim.api import as_trunk

    tree = generate_tree("oak", 11, levels=2)
    if harvested:
        tree = tree.as_harvested()
    assert len(tree.branches) > 20
    back = pickle.loads(pickle.dumps(tree, protocol=pickle.HIGHEST_PROTOCOL))
    assert back.branches == tree.branches
    assert all(type(a.is_fork) is bool and type(a.index) is int for a in back.branches)
    for f in fields(tree):
        a, b = getattr(back, f.name), getattr(tree, f.name)
        if isinstance(b, np.ndarray):
            np.testing.assert_array_equal(a, b)
        elif f.name not in ("grown", "info"):  # (arrays inside: compared below)
            assert a == b, f.name
    np.testing.assert_array_equal(back.info["_branch_dirs"], tree.info["_branch_dirs"])
    p, q = as_trunk(back), as_trunk(tree)
    for name in ("s", "offset", "radius"):
        np.testing.assert_array_equal(getattr(p, name), getattr(q, name))
    assert (p.mass, p.inertia, p.branches) == (q.mass, q.inertia, q.branches)
    # the state a pickle of a record per branch holds
    old = object.__new__(type(tree))
    old.__setstate__(dict(tree.__dict__))
    assert old.branches == tree.branches
