import dataclasses

import numpy as np
import pytest

from headopt.head import load_head
from headopt.sim import BranchSpec, TrunkProfile


@pytest.fixture(scope="session")
def head():
    return load_head("kesla25rh_like")


@pytest.fixture(scope="session")
def frictionless_head(head):
    """Reference head with frictionless knives: the paper's check case isolates F(p)."""
    return dataclasses.replace(head, knife_friction=0.0)


@pytest.fixture(scope="session")
def check_head(frictionless_head):
    """Frictionless knives and a firm roller clamp (32 MPa): no slip in the check case."""
    return frictionless_head.with_cylinder_pressure("roller", 32e6)


@pytest.fixture(scope="session")
def check_trunk():
    """Straight cylinder, 300 mm, one perpendicular 30 mm branch (paper §4.2 check case)."""
    return TrunkProfile.straight_cylinder(4.0, 0.3,
                                          branches=[BranchSpec(1.6, 1.0, 0.03, np.pi / 2)])


@pytest.fixture(scope="session")
def two_branch_trunk():
    return TrunkProfile.straight_cylinder(
        6.0, 0.3, branches=[BranchSpec(1.8, 1.0, 0.02, np.pi / 2),
                            BranchSpec(2.6, -1.0, 0.03, np.pi / 3)])
