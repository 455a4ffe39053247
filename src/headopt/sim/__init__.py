"""Simulation of a head feeding and delimbing a trunk: planar multibody and reduced models.

``simulate(head, trunk, feed_speed=..., fidelity="planar"|"reduced", drive=...)`` returns
a :class:`SimulationResult` with KPIs, a time series and an event table.
"""

from headopt.head.model import load_head
from headopt.sim.api import FIDELITIES, simulate
from headopt.sim.result import KPI_NAMES, Settings, SimulationResult, StallPolicy
from headopt.sim.trunk import BranchSpec, TrunkProfile

__all__ = ["FIDELITIES", "KPI_NAMES", "BranchSpec", "Settings", "SimulationResult",
           "StallPolicy", "TrunkProfile", "load_head", "simulate"]
