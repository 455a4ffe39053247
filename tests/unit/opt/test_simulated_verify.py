"""Designs judged in the simulator: paired verification, CRN, the CMA-ES design step.

- "confirmed" means the target is met with confidence: on constructed outcomes (k
  stalls of n stems) the optimum is confirmed iff the one-sided Clopper-Pearson upper
  bound is <= alpha (checked against the binomial tail it solves), and a target that
  got worse (paired interval, or exact McNemar for a 0/1 outcome) blocks it;
- a KPI pinned at the drive's limit does not decide (a synthetic case where it would);
- the verification draws the wood per stem, the same draws for both designs, from
  the robust design's sampler, reproducibly from its seed;
- paired Student-t intervals cover a known difference at their nominal rate (binomial
  band), and pairing removes the tree-to-tree spread an unpaired interval would carry;
- common random numbers: two designs see the same trees; a design against itself gives
  zero paired differences exactly;
- the simulated step gives the same numbers with 1 and 2 workers and the same seed;
  its restarts double the population from the best candidate so far, and its winner
  is accepted only if the paired comparison on fresh stems shows it better.
"""

import numpy as np
import pytest
import scipy.stats
from scipy import stats

from headopt.opt.robust import sample_scenarios
from headopt.opt.simrun import SIM_KPIS, TreeSet, simulate_designs, simulate_one
from headopt.opt.simulated import design_violation, retest_comparison, simulated_design
from headopt.opt.verify import KPI_SENSE, paired_comparison, stall_target, verify
from headopt.uq.intervals import clopper_pearson_upper
from headopt.uq.intervals import paired_t_interval as paired_interval

TORQUE_LIMIT = 2500.0


def _synthetic(n=64, seed=3):
    """Per-tree KPIs of two designs: energy down 2 kJ/m, torque pinned at the limit.

    No stem stalls with either: with 64 stems the one-sided 95 % bound of 0/64 is
    1 - 0.05^(1/64) = 0.0457 <= 0.05, the stall target is shown met.
    """
    rng = np.random.default_rng(seed)
    tree_effect = rng.normal(8.0, 1.5, n)  # shared by both designs (same trees)
    ref = {"energy_per_metre_kJ_m": tree_effect + rng.normal(0, 0.2, n),
           "stall_probability": np.zeros(n),
           # both designs sit at the limit on 40 of 64 trees; on the other 24 the optimum
           # needs 96 N·m more: the mean rises by 36 N·m, significantly
           "peak_roller_torque_Nm": np.r_[np.full(40, TORQUE_LIMIT), np.full(24, 2300.0)]}
    opt = {"energy_per_metre_kJ_m": ref["energy_per_metre_kJ_m"] - 2.0
           + rng.normal(0, 0.2, n),
           "stall_probability": np.zeros(n),
           "peak_roller_torque_Nm": np.r_[np.full(40, TORQUE_LIMIT), np.full(24, 2396.0)]}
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


@pytest.mark.parametrize(("k", "n"), [(0, 64), (1, 64), (0, 58), (0, 59), (1, 100),
                                    (2, 100), (4, 64), (12, 64), (20, 1000)])
def test_confirmed_iff_the_one_sided_upper_bound_is_below_alpha(k, n):
    alpha = 0.05
    opt = {"stall_probability": np.r_[np.ones(k), np.zeros(n - k)]}
    ref = {"stall_probability": np.ones(n)}  # the reference stalls on every stem
    _, confirmed, reason = paired_comparison(opt, ref, targets=["stall_probability"],
                                             alpha=alpha)
    upper = clopper_pearson_upper(k, n)
    # independent route: the bound u solves P(Bin(n, u) <= k) = 0.05
    assert stats.binom.cdf(k, n, upper) == pytest.approx(0.05, rel=1e-6)
    assert confirmed == (upper <= alpha)
    # 0/58 gives 0.0503, 0/59 gives 0.0495: the rule sits on the exact bound
    if (k, n) in ((0, 58), (0, 59)):
        assert confirmed == (n == 59)
    assert f"{k}/{n}" in reason and (": target shown met" in reason) == confirmed
    assert ("not shown met" in reason) != confirmed
    target = stall_target(opt["stall_probability"], alpha)
    if not confirmed and k / n < alpha:
        # the "would need" statement: that many stems with that many failures would show it
        m, j = target["would_need"]
        assert clopper_pearson_upper(j, m) <= alpha and j == int(np.ceil(k / n * m))
        assert (f"would need about {m} stems with no more than {j}" if j else
                f"would need about {m} stems with no failure)") in reason
    elif not confirmed:
        assert target["would_need"] is None and "no number of stems" in reason


def test_a_worse_target_blocks_confirmation():
    opt, ref = _synthetic()
    _, confirmed, reason = paired_comparison(opt, ref, targets=["energy_per_metre_kJ_m"])
    assert confirmed and "energy_per_metre_kJ_m" in reason
    # the same design: the target is met and nothing is worse, nothing better either
    same = {k: np.array(v) for k, v in ref.items()}
    _, confirmed, reason = paired_comparison(same, ref, targets=["energy_per_metre_kJ_m"])
    assert confirmed and "no target significantly better" in reason
    worse = dict(opt, energy_per_metre_kJ_m=ref["energy_per_metre_kJ_m"] + 1.0)
    _, confirmed, reason = paired_comparison(worse, ref,
                                             targets=["energy_per_metre_kJ_m"])
    assert not confirmed and "worse on energy_per_metre_kJ_m" in reason
    # a 0/1 target worse by the exact McNemar test blocks even with the share shown met:
    # 10 of 1000 stems stall with the optimum only, none with the reference only;
    # 10/1000 has an upper bound of 0.017 <= 0.05, McNemar p = 2 / 2^10
    n = 1000
    stall_ref, stall_opt = np.zeros(n), np.r_[np.ones(10), np.zeros(n - 10)]
    table, confirmed, reason = paired_comparison(
        {"stall_probability": stall_opt}, {"stall_probability": stall_ref},
        targets=["stall_probability"])
    row = table[0]
    assert row["test"] == "exact McNemar" and row["only_optimised"] == 10
    assert row["p_value"] == pytest.approx(2 * 0.5**10, rel=1e-12)
    assert row["verdict"] == "worse" and ": target shown met" in reason and not confirmed
    # the other way round the same split is an improvement, stated with its interval
    table, confirmed, _ = paired_comparison(
        {"stall_probability": stall_ref}, {"stall_probability": stall_opt},
        targets=["stall_probability"])
    assert table[0]["verdict"] == "improved" and confirmed
    assert table[0]["ci_high"] < 0 < -table[0]["ci_low"]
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
    # the cached trunks are the trees' own: a run on one is the run on the tree
    assert trees.trunks() is TreeSet("oak", 4, 11).trunks()
    ref = head_problem.reference_design()
    for i in (0, 3):
        on_tree = simulate_one(head_problem, ref, trees.trees()[i])
        assert on_tree.timeseries.equals(simulate_one(head_problem, ref,
                                                      trees.trunks()[i]).timeseries)
        for j, name in enumerate(SIM_KPIS):
            if name not in ("stall_probability", "delimbing_time_per_metre_s_m"):
                np.testing.assert_equal(k[0, i, j], float(on_tree.kpis[name]))


def test_verify_pairs_designs_on_held_out_trees(head_problem):
    ref = head_problem.reference_design()
    v = verify(head_problem, ref, ref, n_trees=3, seed=5, fidelity="reduced",
               targets=["energy_per_metre_kJ_m"])
    for row in v.table:
        assert row["n"] == 3
        assert row["difference_mean"] == 0.0
        if row["test"] == "exact McNemar":  # 0/1: no discordant stem of 3, a width still
            bound = 1 - 0.0125 ** (1 / 3)  # each kind's exact upper bound, k = 0
            assert (row["ci_low"], row["ci_high"]) == pytest.approx((-bound, bound))
        else:
            assert row["ci_low"] == row["ci_high"] == 0.0
    # 3 stems cannot show a share <= 0.05: even 0/3 has an upper bound of 0.63
    assert not v.confirmed and v.trees["harvest"] is True
    assert v.stall_target["n"] == 3 and v.stall_target["upper"] > 0.6
    assert set(v.table[0]) >= {"pinned", "decisive", "target"}
    assert [r["kpi"] for r in v.table] == list(KPI_SENSE)
    with pytest.raises(ValueError, match="not KPIs"):
        verify(head_problem, ref, n_trees=2, targets=["torque"])


def test_verify_draws_the_wood_per_stem_the_same_for_both_designs(head_problem,
                                                                 traction_optimum):
    ref = head_problem.reference_design()
    kw = {"n_trees": 3, "seed": 5, "fidelity": "reduced",
          "targets": ["energy_per_metre_kJ_m"]}
    v = verify(head_problem, traction_optimum.design, ref, **kw)
    assert v.wood_source["seed"] == 6 and v.summary()["wood_source"] == v.wood_source
    # the values the runs took (read back from the evaluated samples): stem by stem the
    # same in both designs, one draw per stem, the robust design's draws of that seed
    assert v.wood["optimised"] == v.wood["reference"]
    sc = sample_scenarios(head_problem, 3, 6)
    np.testing.assert_array_equal(v.wood["optimised"]["stress_perpendicular"],
                                  sc.stress_perpendicular)
    np.testing.assert_array_equal(v.wood["optimised"]["cutting_coefficient_edge"],
                                  sc.k_edge)
    assert len(set(v.wood["optimised"]["stress_parallel"])) == 3
    # reproducible from the seeds; another wood seed changes the draws and the runs
    again = verify(head_problem, traction_optimum.design, ref, **kw)
    assert again.wood == v.wood and again.runs == v.runs
    other = verify(head_problem, traction_optimum.design, ref, wood_seed=99, **kw)
    assert other.wood["optimised"] != v.wood["optimised"]
    energy = [r["energy_per_metre_kJ_m"] for r in other.runs["reference"]]
    assert energy != [r["energy_per_metre_kJ_m"] for r in v.runs["reference"]]
    # the nominal wood: no draws recorded, every stem at the problem's values
    nominal = verify(head_problem, traction_optimum.design, ref, wood=None, **kw)
    assert nominal.wood == {} and nominal.wood_source["kind"] == "nominal"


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


def _fresh(n=40, seed=5, shift=0.0):
    """Per-stem KPIs of a start and a candidate on the same fresh stems (synthetic)."""
    rng = np.random.default_rng(seed)
    start = np.abs(rng.normal(6.0, 1.0, (n, len(SIM_KPIS))))
    cols = {k: j for j, k in enumerate(SIM_KPIS)}
    start[:, cols["stall_probability"]] = 0.0
    cand = start + rng.normal(0.0, 0.05, start.shape)
    cand[:, cols["energy_per_metre_kJ_m"]] += shift
    cand[:, cols["stall_probability"]] = 0.0
    return cand, start


@pytest.mark.parametrize("shift, accepted", [(-0.5, True), (0.0, False), (0.5, False)])
def test_the_winner_is_accepted_only_if_better_on_fresh_stems(shift, accepted):
    weights = {"energy_per_metre_kJ_m": 1.0, "stall_probability": 1.0}
    cand, start = _fresh(shift=shift)
    r = retest_comparison(cand, start, weights, 0.05)
    assert r["accepted"] is accepted
    # the per-stem objective difference: energy over the start's fresh mean
    j = SIM_KPIS.index("energy_per_metre_kJ_m")
    d = (cand[:, j] - start[:, j]) / start[:, j].mean()
    m, lo, hi = paired_interval(d)
    assert (r["difference_mean"], r["ci_low"], r["ci_high"]) == pytest.approx((m, lo, hi))
    assert r["accepted"] == (hi < 0 and r["candidate_objective"] < r["start_objective"])
    # the start against itself is never accepted
    assert not retest_comparison(start, start, weights, 0.05, same=True)["accepted"]
    # stalling above the limit on fresh stems is not better, whatever the energy
    cand[:8, SIM_KPIS.index("stall_probability")] = 1.0
    assert not retest_comparison(cand, start, weights, 0.05)["accepted"]


def test_restarts_and_the_fresh_stem_retest(head_problem, traction_optimum):
    trees, fresh = TreeSet("oak", 3, 21), TreeSet("oak", 3, 22)
    r = simulated_design(head_problem, traction_optimum.design, trees, generations=1,
                         popsize=4, sigma0=0.05, seed=9, restarts=1, retest=fresh)
    assert r.settings["popsizes"] == [4, 8]
    assert [h["run"] for h in r.history] == [0, 1]
    assert r.history[1]["candidates"] == 8
    assert r.retest["trees"] == fresh.describe()
    # the candidate and the start ran on the fresh stems: the re-test's numbers are theirs
    k, _ = simulate_designs(head_problem, [r.start, r.candidate], fresh)
    again = retest_comparison(k[1], k[0], r.settings["weights"], 0.05,
                              same=r.candidate == r.start)
    assert again["accepted"] == r.retest["accepted"]
    assert again["candidate_objective"] == pytest.approx(r.retest["candidate_objective"])
    assert r.design == (r.candidate if r.retest["accepted"] else r.start)
    assert r.accepted == (r.design != r.start)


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
    # the smallest alpha the design is shown to meet: its one-sided 95 % upper bound
    # (independent route: scipy's beta quantile), inside the two-sided interval
    k = d["stalls"]
    assert d["nearest_feasible_alpha"] == pytest.approx(
        scipy.stats.beta.isf(0.05, k + 1, 1024 - k), rel=1e-9)
    assert d["probability"] < d["nearest_feasible_alpha"] < clopper_pearson(k, 1024)[1]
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


@pytest.mark.parametrize("trees,designs,workers,want", [
    (32, 10, 2, 32), (32, 1, 2, 16), (33, 1, 2, 17), (32, 2, 2, 32), (3, 4, 1, 3),
    (64, 1, 1, 64), (32, 3, 8, 11), (1, 1, 4, 1)])
def test_a_task_holds_one_designs_runs_unless_designs_are_fewer_than_workers(
        trees, designs, workers, want):
    """Each design's tables are built in one task: with at least as many designs as
    workers a chunk is a design's whole set of stems, so no task straddles two designs;
    with fewer, each design's stems are split evenly among the workers."""
    from headopt.opt.simrun import design_chunk

    chunk = design_chunk(trees, designs, workers)
    assert chunk == want
    if designs >= workers:
        assert chunk == trees
