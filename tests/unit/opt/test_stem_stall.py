"""The closed-form stall per stem: its laws, and the design ranking it shares with the sim."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy import stats

from headopt.head import performance
from headopt.head.design import apply_design
from headopt.head.model import load_head
from headopt.laws.delimbing import CuttingCoefficients, cut_energy, cutting_force
from headopt.params import load_parameter_set

_HEAD = load_head("kesla25rh_like")
KNIFE = _HEAD.knife_geometry(_HEAD.knives[0].component)
COEFF = CuttingCoefficients(3.0e7, 2.5e7, 1.0e4)


def _dense_excess(a_par, a_perp, available, n=20001):
    p = np.linspace(0.0, a_par, n)
    g = np.maximum(np.asarray(cutting_force(p, a_par, a_perp, KNIFE, COEFF)) - available, 0)
    return float(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(p)))


@pytest.mark.parametrize("a_par, a_perp", [(0.03, 0.025), (0.06, 0.05), (0.11, 0.09)])
def test_the_excess_work_is_the_cuts_energy_beyond_the_push(a_par, a_perp):
    # no push: the cut's whole energy, the closed form of headopt.laws.delimbing.energy
    # (tolerance: the 65-node trapezoid on the ellipse angle, 1e-3 of the energy)
    energy = float(cut_energy(a_par, a_perp, KNIFE, COEFF))
    w0 = float(performance.cut_excess_work(a_par, a_perp, KNIFE, COEFF, 0.0))
    assert w0 == pytest.approx(energy, rel=1e-3)
    peak = float(performance.peak_cutting_force(a_par, a_perp, KNIFE, COEFF)[0])
    for frac in (0.3, 0.7, 0.95):
        w = float(performance.cut_excess_work(a_par, a_perp, KNIFE, COEFF, frac * peak))
        # against a 20,001-node trapezoid, within 1e-3 of the cut's energy (the kinks
        # where F crosses the push fall between nodes)
        assert w == pytest.approx(_dense_excess(a_par, a_perp, frac * peak),
                                  abs=1e-3 * energy)
        assert 0.0 < w < w0
    # a push above the peak leaves nothing; a negative one adds -F_a * length
    assert float(performance.cut_excess_work(a_par, a_perp, KNIFE, COEFF, 1.01 * peak)) == 0
    assert float(performance.cut_excess_work(a_par, a_perp, KNIFE, COEFF, -1e3)) \
        == pytest.approx(w0 + 1e3 * a_par, rel=1e-12)


def test_excess_work_numpy_and_casadi_are_one_source():
    f_a = ca.SX.sym("f_a")
    k_x = ca.SX.sym("k_x")
    sym = performance.cut_excess_work(0.06, 0.05, KNIFE,
                                      CuttingCoefficients(k_x, 2.5e7, 1.0e4), f_a)
    fn = ca.Function("w", [f_a, k_x], [sym])
    pushes = np.array([0.0, 5e3, 2e4, 4e4])
    num = performance.cut_excess_work(np.full(4, 0.06), np.full(4, 0.05), KNIFE, COEFF,
                                      pushes)
    for p, w in zip(pushes, num, strict=True):
        assert float(fn(p, 3.0e7)) == pytest.approx(float(w), rel=1e-12, abs=1e-9)


def test_momentum_terms():
    # a ramp at 16 m/s^2 reaches 4 m/s in 0.5 m: 1/2 m V^2 from there on
    e = performance.ramp_kinetic_energy(np.full(3, 200.0), np.array([0.0, 0.125, 2.0]),
                                        4.0, 16.0)
    np.testing.assert_allclose(e, [0.0, 0.5 * 200 * 4.0, 0.5 * 200 * 16.0], rtol=1e-12)
    # the rollers' inertia counts only where the motors limit the push
    m = performance.carried_mass(np.array([100.0, 100.0]), 1.2, 0.2, 2,
                                 np.array([20e3, 5e3]), 2500.0)
    np.testing.assert_allclose(m, [100.0 + 2 * 1.2 / 0.04, 100.0], rtol=1e-12)
    n = performance.attacks_needed([0.0, 5.0, 25.0, 26.0, 3.0], [10.0, 10.0, 5.0, 5.0, 1.0],
                                   [10.0, 10.0, 10.0, 10.0, 0.0])
    np.testing.assert_array_equal(n, [0, 0, 2, 3, np.inf])
    assert performance.momentum_stall_excess(3e3, 1e3, 1e3) == pytest.approx(2.0)


def _bench():
    """bench/rank_agreement.py (its designs and population: one definition)."""
    path = Path(__file__).resolve().parents[3] / "bench" / "rank_agreement.py"
    spec = importlib.util.spec_from_file_location("rank_agreement", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


#: stems of the ranking test (bench/rank_agreement.py measures 24: 0.956 and 0.968)
RANK_STEMS = 20
#: designs of the ranking test
RANK_DESIGNS = 16


@pytest.mark.slow
def test_closed_form_per_stem_ranks_designs_as_the_reduced_model_does():
    from headopt.opt.stem_stall import stem_stall
    from headopt.sim import simulate
    from headopt.sim.api import as_trunk

    bench = _bench()
    params = load_parameter_set("paper_reference")
    base = load_head("kesla25rh_like")
    designs = bench.designs(RANK_DESIGNS)
    trees = [as_trunk(t).held() for t in bench.stems(RANK_STEMS)]
    cf, sim = [], []
    agree = total = 0
    for d in designs:
        head = apply_design(base, d)
        s = stem_stall(head, trees, params=params)
        runs = [simulate(head, t, feed_speed=4.0, fidelity="reduced", dt=1e-3,
                         params=params).kpis for t in trees]
        k = np.array([[r[o] for o in bench.OUTCOMES] for r in runs])
        c = np.column_stack([s.first_attack_stall, s.cannot_process])
        agree += int(np.sum(c == k))
        total += c.size
        cf.append(c.mean(axis=0))
        sim.append(k.mean(axis=0))
    cf, sim = np.array(cf), np.array(sim)
    rho = [stats.spearmanr(cf[:, j], sim[:, j]).statistic for j in range(2)]
    # the designs' shares must spread (a ranking of ties would say nothing)
    assert np.ptp(sim[:, 0]) >= 0.2 and np.ptp(sim[:, 1]) >= 0.2
    assert rho[0] >= 0.8, (rho, cf.tolist(), sim.tolist())
    assert rho[1] >= 0.8, (rho, cf.tolist(), sim.tolist())
    # stem by stem they say the same on 519 of the 640 (design, stem, outcome) cases
    # (0.811, since both count a stem the rollers cannot move, 8 of the 320 runs, as a
    # first-attack stall; 509 before; 530, 0.83, before the reduced model's knives
    # lifted off the stem): the
    # closed form leaves out the grip's spring and slip, the speed a stem regains between
    # branches and a knife pushed open by a branch it cannot hold (see
    # headopt.opt.stem_stall), so it counts stalls where the reduced model's knives let
    # the branch pass
    assert agree / total >= 0.80, agree / total
