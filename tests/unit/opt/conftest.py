"""Shared fixtures of the optimisation tests (solves are cached per session)."""

import pytest

from headopt.opt import load_design_problem, solve_ipopt

REFERENCE_INTEGERS = {"rows": 36, "spikes_per_row": 5}


@pytest.fixture(scope="session")
def head_problem():
    return load_design_problem("harvester_head")


@pytest.fixture(scope="session")
def light_branch_problem(head_problem):
    # thinner branches (median 12 mm): a population for which a 1 % stall probability
    # is reachable (with the hardwood population every design stalls on ~20 % of them)
    return head_problem.with_parameters(branch_diameter_median=0.012,
                                        branch_diameter_log_sd=0.25)


@pytest.fixture(scope="session")
def traction_optimum(head_problem):
    return solve_ipopt(head_problem, objective="traction_margin",
                       integers=REFERENCE_INTEGERS, starts=2)

