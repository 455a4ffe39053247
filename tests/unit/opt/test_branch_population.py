"""One tree population for every layer: the design problem, the robust scenarios and the
sobol/morris studies draw branches from the species preset (headopt.trees), nothing else.

Tolerances: the laws are compared as objects (the same numbers, exactly); the sampled
scenarios are checked against the preset's cdf by a Kolmogorov-Smirnov test at
alpha = 0.01 (seeded, 4096 draws), and a law with its median 10 % off is rejected by the
same test.
"""

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from headopt.opt.head_model import HeadDesignModel, branch_diameter_law, branch_quadrature
from headopt.opt.problem import DesignProblemError, load_design_problem, problem_from_dict
from headopt.opt.robust import sample_scenarios, scenario_space
from headopt.study import validate_study
from headopt.study.kinds.sensitivity import build_inputs
from headopt.trees import branch_population
from headopt.trees.distributions import TruncatedLognormal
from headopt.uq.branches import PopulationLaw

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def problem():
    return load_design_problem("harvester_head")


@pytest.fixture(scope="module")
def oak():
    return branch_population("oak")


def test_design_problem_population_is_the_oak_preset(problem, oak):
    assert problem.extra["branch_population"]["species"] == "oak"
    par = problem.parameters
    assert branch_diameter_law(par) == oak.diameter
    assert (par["branch_angle_low"], par["branch_angle_high"]) == \
        (oak.insertion_angle.low, oak.insertion_angle.high)
    q = problem.extra["branch_population"]["design_quantile"]
    assert par["design_branch_diameter"] == float(oak.diameter.ppf(q))
    assert par["design_branch_angle"] == oak.insertion_angle.low
    # the quadrature nodes are quantiles of that law: inside its support, weights sum to 1
    d, a, w = branch_quadrature(par)
    assert np.isclose(w.sum(), 1.0, rtol=1e-14)
    assert np.all((d > oak.diameter.low) & (d < oak.diameter.high))
    assert np.all((a > oak.insertion_angle.low) & (a < oak.insertion_angle.high))
    # and they integrate the law's mean to the Gauss-Legendre accuracy (1 %, 3 nodes)
    assert np.sum(w * d) == pytest.approx(oak.diameter.mean, rel=1e-2)
    assert HeadDesignModel.branches(par)[0].size == w.size + 1  # + the design branch


def test_design_file_cannot_give_its_own_branch_distribution():
    path = ROOT / "src" / "headopt" / "data" / "design" / "harvester_head.yaml"
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    bad = copy.deepcopy(doc)
    bad["parameters"]["branch_diameter_median"] = {"value": "20 mm", "unit": "m",
                                                   "citation": "assumption"}
    with pytest.raises(DesignProblemError, match="come from the species preset"):
        problem_from_dict(bad, where="bad.yaml")
    unknown = copy.deepcopy(doc)
    unknown["branch_population"] = {"species": "oakk", "design_quantile": 0.99}
    with pytest.raises(DesignProblemError, match="branch_population.species"):
        problem_from_dict(unknown, where="bad.yaml")


def test_robust_scenarios_draw_branches_from_the_preset(problem, oak):
    space = scenario_space(problem)
    law = space["branch_diameter"]
    assert isinstance(law, PopulationLaw) and law.law == oak.diameter
    assert space["insertion_angle"].law == oak.insertion_angle
    sc = sample_scenarios(problem, 4096, 20261213)
    assert stats.kstest(sc.branch_diameter, oak.diameter.cdf).pvalue > 0.01
    assert stats.kstest(sc.branch_angle, oak.insertion_angle.cdf).pvalue > 0.01
    off = TruncatedLognormal(1.1 * oak.diameter.median, oak.diameter.sigma,
                             oak.diameter.low, oak.diameter.high)
    assert stats.kstest(sc.branch_diameter, off.cdf).pvalue < 0.01
    # the same space, sampler and seed as a sensitivity study's Monte Carlo: reproducible
    again = sample_scenarios(problem, 4096, 20261213)
    np.testing.assert_array_equal(sc.branch_diameter, again.branch_diameter)
    np.testing.assert_array_equal(sc.k_z, again.k_z)


@pytest.mark.parametrize("study_file", ["sobol.yaml", "morris.yaml"])
def test_sensitivity_studies_draw_branch_diameters_from_the_preset(study_file, oak):
    study = validate_study(ROOT / "studies" / study_file).study
    item = build_inputs(study)["branch_diameter"]
    assert isinstance(item, PopulationLaw) and item.law == oak.diameter
    u = np.linspace(0.01, 0.99, 7)[:, None]
    np.testing.assert_array_equal(item.transform(u, 0, np.arange(7))["branch_diameter"],
                                  oak.diameter.ppf(u[:, 0]))
