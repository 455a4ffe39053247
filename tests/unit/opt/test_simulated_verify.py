"""Designs judged in the simulator: paired verification, CRN, the CMA-ES design step.

- the verification decides on the stated targets: a synthetic case where the old rule
  (any target worse) blocked an optimum on a KPI pinned at the drive's limit;
- paired Student-t intervals cover a known difference at their nominal rate (binomial
  band), and pairing removes the tree-to-tree spread an unpaired interval would carry;
- common random numbers: two designs see the same trees; a design against itself gives
  zero paired differences exactly;
- the simulated step gives the same numbers with 1 and 2 workers and the same seed.
"""

import numpy as np
import pytest
from scipy import stats

from headopt.opt.simrun import SIM_KPIS, TreeSet, simulate_designs
from headopt.opt.simulated import design_violation, simulated_design
from headopt.opt.verify import KPI_SENSE, paired_comparison, verify
from headopt.uq.intervals import paired_t_interval as paired_interval

TORQUE_LIMIT = 2500.0


def _synthetic(n=16, seed=3):
    """Per-tree KPIs of two designs: energy down 2 kJ/m, torque pinned at the limit."""
    rng = np.random.default_rng(seed)
    tree_effect = rng.normal(8.0, 1.5, n)  # shared by both designs (same trees)
    ref = {"energy_per_metre_kJ_m": tree_effect + rng.normal(0, 0.2, n),
           "stall_probability": np.zeros(n),
           # both designs sit at the limit on 10 of 16 trees; on the other 6 the optimum
           # needs 96 N·m more: the mean rises by 36 N·m, significantly, as in issue 18
           "peak_roller_torque_Nm": np.r_[np.full(10, TORQUE_LIMIT), np.full(6, 2300.0)]}
    opt = {"energy_per_metre_kJ_m": ref["energy_per_metre_kJ_m"] - 2.0
           + rng.normal(0, 0.2, n),
           "stall_probability": np.zeros(n),
           "peak_roller_torque_Nm": np.r_[np.full(10, TORQUE_LIMIT), np.full(6, 2396.0)]}
    return opt, ref


def test_pinned_kpi_does_not_block_confirmation():
    opt, ref = _synthetic()
    # the old rule: every target that got significantly worse blocks; torque rose
    table, confirmed, reason = paired_comparison(
        opt, ref, targets=["energy_per_metre_kJ_m", "peak_roller_torque_Nm"])
    torque = next(r for r in table if r["kpi"] == "peak_roller_torque_Nm")
    assert torque["difference_mean"] == pytest.approx(36.0, rel=1e-12)
    assert torque["verdict"] == "worse" and torque["ci_low"] > 0
    assert not confirmed  # without knowing the limit the torque KPI decides (wrongly)
    # with the drive's limit the torque KPI is pinned and left out; energy decides
    table, confirmed, reason = paired_comparison(
        opt, ref, targets=["energy_per_metre_kJ_m", "peak_roller_torque_Nm"],
        limits={"peak_roller_torque_Nm": TORQUE_LIMIT})
    torque = next(r for r in table if r["kpi"] == "peak_roller_torque_Nm")
    energy = next(r for r in table if r["kpi"] == "energy_per_metre_kJ_m")
    assert torque["pinned"] and not torque["decisive"]
    assert energy["verdict"] == "improved" and energy["decisive"]
    assert energy["ci_low"] < -2.0 < energy["ci_high"]
    assert confirmed and "pinned" in reason and "energy_per_metre_kJ_m" in reason


def test_confirmation_needs_a_significant_target_improvement():
    opt, ref = _synthetic()
    same = {k: np.array(v) for k, v in ref.items()}
    _, confirmed, reason = paired_comparison(same, ref, targets=["energy_per_metre_kJ_m"])
    assert not confirmed and "no target" in reason
    worse = dict(opt, energy_per_metre_kJ_m=ref["energy_per_metre_kJ_m"] + 1.0)
    _, confirmed, reason = paired_comparison(worse, ref,
                                             targets=["energy_per_metre_kJ_m"])
    assert not confirmed and "worse" in reason
    with pytest.raises(ValueError, match="not among"):
        paired_comparison(opt, ref, targets=["energy_per_metre"])
    with pytest.raises(ValueError, match="same trees"):
        paired_comparison({"stall_probability": [0, 1]}, {"stall_probability": [0, 1, 1]},
                          targets=["stall_probability"])


def test_paired_intervals_cover_a_known_difference():
    # 400 replications of 20 trees: tree-to-tree sd 1.5, design noise sd 0.3, true
    # difference -0.7. A 95 % interval covers in 95 % of them; Bin(400, .95) puts the
    # count in [368, 392] with probability > 0.998.
    rng = np.random.default_rng(20261213)
    covered = 0
    widths_paired, widths_unpaired = [], []
    for _ in range(400):
        tree = rng.normal(8.0, 1.5, 20)
        a = tree + rng.normal(0, 0.3, 20)
        b = tree - 0.7 + rng.normal(0, 0.3, 20)
        m, lo, hi = paired_interval(b - a, 0.95)
        covered += lo <= -0.7 <= hi
        widths_paired.append(hi - lo)
        se = np.sqrt(np.var(a, ddof=1) / 20 + np.var(b, ddof=1) / 20)
        widths_unpaired.append(2 * stats.t.ppf(0.975, 38) * se)
    assert 368 <= covered <= 392
    # pairing removes the shared tree effect: intervals ~5x narrower (1.5/0.3/sqrt2)
    assert np.median(widths_unpaired) > 3.0 * np.median(widths_paired)


@pytest.fixture(scope="module")
def crn_runs(head_problem, traction_optimum):
    trees = TreeSet("oak", 4, 11)
    designs = [head_problem.reference_design(), traction_optimum.design,
               head_problem.reference_design()]
    return trees, simulate_designs(head_problem, designs, trees, fidelity="reduced")


def test_common_random_numbers(crn_runs, head_problem):
    trees, (k, reasons) = crn_runs
    assert k.shape == (3, 4, len(SIM_KPIS)) and not any(reasons)
    # the same design twice on the population: bit-identical per tree, zero differences
    np.testing.assert_array_equal(k[0], k[2])
    # the population is as harvested and the same objects serve every design
    assert trees.trees() is TreeSet("oak", 4, 11).trees()
    assert all(t.stem_end is not None for t in trees.trees())
    # a different population (seed) changes the numbers: the trees do enter
    other, _ = simulate_designs(head_problem, [head_problem.reference_design()],
                                TreeSet("oak", 4, 12), fidelity="reduced")
    assert not np.array_equal(other[0], k[0])


def test_verify_pairs_designs_on_held_out_trees(head_problem):
    ref = head_problem.reference_design()
    v = verify(head_problem, ref, ref, n_trees=3, seed=5, fidelity="reduced",
               targets=["energy_per_metre_kJ_m"])
    for row in v.table:
        assert row["n"] == 3
        assert row["difference_mean"] == 0.0 and row["ci_low"] == row["ci_high"] == 0.0
    assert not v.confirmed and v.trees["harvest"] is True
    assert set(v.table[0]) >= {"pinned", "decisive", "target"}
    assert [r["kpi"] for r in v.table] == list(KPI_SENSE)
    with pytest.raises(ValueError, match="not KPIs"):
        verify(head_problem, ref, n_trees=2, targets=["torque"])


def test_design_violation_matches_the_constraints(head_problem, traction_optimum):
    assert design_violation(head_problem, traction_optimum.design) == 0.0
    # the reference head exceeds the motor torque limit in the closed form
    assert design_violation(head_problem, head_problem.reference_design()) > 0


def test_simulated_step_reproduces_across_worker_counts(head_problem, traction_optimum):
    trees = TreeSet("oak", 3, 21)
    runs = [simulated_design(head_problem, traction_optimum.design, trees, generations=2,
                             popsize=4, sigma0=0.05, seed=9, workers=w) for w in (1, 2)]
    a, b = runs
    assert a.history == b.history
    assert a.design == b.design and a.kpis == b.kpis
    assert a.evaluations == b.evaluations > 0
    assert a.objective <= a.start_objective
    assert a.settings["popsize"] == 4 and a.seed == b.seed
    # another seed draws other candidates
    c = simulated_design(head_problem, traction_optimum.design, trees, generations=1,
                         popsize=4, sigma0=0.05, seed=10)
    assert c.history[0]["best_objective"] != a.history[0]["best_objective"]
    for d in (a.design, c.design):
        assert design_violation(head_problem, d) == 0.0


def test_branchless_stems_are_fed_their_length(head_problem):
    # the simulator ends a run when the knives pass the last branch; a stem without
    # branches is fed its length less BRANCHLESS_END instead of stopping after 0.1 m
    from headopt.opt.simrun import BRANCHLESS_END, simulate_one
    from headopt.sim.api import as_trunk

    trees = TreeSet("oak", 16, 20261213 + 7919).trees()
    bare = [t for t in trees if not len(as_trunk(t).branches)]
    branched = [t for t in trees if len(as_trunk(t).branches)]
    assert bare and branched
    for tree in (bare[0], branched[0]):
        res = simulate_one(head_problem, head_problem.reference_design(), tree)
        fed = res.kpis["delimbing_time_s"] * res.kpis["mean_speed_m_s"]
        length = as_trunk(tree).length
        assert 0.5 * length < fed < length - BRANCHLESS_END + 0.05, (fed, length)


def test_chance_diagnosis_names_the_limit_and_a_feasible_target(head_problem,
                                                                traction_optimum):
    from headopt.opt.robust import sample_scenarios, scenario_outputs
    from headopt.study.kinds.optimisation import chance_diagnosis
    from headopt.uq.intervals import clopper_pearson

    d = chance_diagnosis(head_problem, traction_optimum.design, 0.05, n=1024, seed=3)
    assert d["probability"] > 0.05  # the hardwood population: infeasible at 5 %
    assert d["grip_limited_share"] + d["motor_limited_share"] == pytest.approx(1.0)
    assert d["nearest_feasible_alpha"] == pytest.approx(clopper_pearson(d["stalls"],
                                                                        1024)[1])
    # independent check of the design-branch target on the same sample: branches up to
    # d* stall at most alpha of the time, and one step more would exceed it
    sc = sample_scenarios(head_problem, 1024, 3)
    g = scenario_outputs(head_problem, traction_optimum.design, sc)["g"]
    cap = d["nearest_feasible_design_branch_mm"] / 1e3
    keep = sc.branch_diameter <= cap + 1e-15
    assert np.mean(g[keep] > 0) <= 0.05
    assert np.mean(sc.branch_diameter > cap) == pytest.approx(d["branch_share_above_it"])
    assert "Nearest feasible targets" in d["physics"]
    lo, hi = clopper_pearson(0, 64)
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** (1 / 64), rel=1e-9)


def test_time_per_metre_is_the_runs_time_over_the_length_it_fed(head_problem, crn_runs):
    """The per-tree KPI that a stall does not bias (a stalled run's feed stops early: its
    delimbing time is short, its time per metre fed long). Checked against the fed length
    of the run's own time series (its last trunk position), an independent route."""
    from headopt.opt.simrun import simulate_one

    trees, (k, _) = crn_runs
    col = SIM_KPIS.index("delimbing_time_per_metre_s_m")
    t_col = SIM_KPIS.index("delimbing_time_s")
    ref = head_problem.reference_design()
    for i, tree in enumerate(trees.trees()):
        res = simulate_one(head_problem, ref, tree)
        pos = res.timeseries["trunk_position_m"].to_numpy()
        fed = pos[-1] - min(pos[0], 0.0)
        assert k[0, i, t_col] == res.kpis["delimbing_time_s"]
        # sampled at 100 Hz: the last sample lies within one sample of the end
        assert k[0, i, col] * fed == pytest.approx(res.kpis["delimbing_time_s"], rel=0.02)
        # no run feeds faster than the commanded 4 m/s on average
        assert k[0, i, col] >= 0.25 - 1e-9
