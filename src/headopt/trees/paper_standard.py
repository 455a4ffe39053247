"""The source paper's "standard trunk": crooked, with branches of the paper's 28 kN.

How it is chosen (``headopt/data/trunks/paper_standard.yaml`` holds every number with its
citation): the paper simulates its reference head on a standard, crooked trunk with
branches (§4.2, Fig. 17) and states one figure of it, the average delimbing force of
28 kN, and one shape of branch in its delimbing model, a cylindrical branch perpendicular
to the trunk. So every branch of ``paper_standard`` is perpendicular (θ_b = 90°) and has
the one diameter Φ* whose peak cutting force is 28 kN with the paper's Table 2 k's
(``paper_reference``) and the shipped knife (``plain_knife``, the knife of
``headopt/data/heads/kesla25rh_like.yaml``):

    max over p in [0, Φ//] of F(p; Φ*, 90°, knife, k's) = 28 kN,

``F`` being :func:`headopt.laws.delimbing.cutting_force`, the law the simulator tabulates
(``headopt.sim.core.cutting.CuttingTable``), and its maximum the one peak search of every layer,
:func:`headopt.head.performance.peak_cutting_force`. Φ* is a root of that equation (Brent's method),
not a value tuned against a simulated result; the mean delimbing force over the branches
is then 28 kN by construction. The trunk's length, taper, sweep and branch layout are not
in the paper and are marked as assumptions (or cited outside figures) in the data file.

The centreline is a sine of ``bend_length`` between inflection points whose amplitude
gives the stated sweep (``sweep * bend_length``: a bend's largest deviation from its chord
over its length); the radius tapers linearly from the butt to the top diameter.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from headopt.head.performance import branch_peak_force
from headopt.laws.delimbing import CuttingCoefficients, KnifeGeometry
from headopt.params import data_dir, load_parameter_set
from headopt.trees.tree import PlanarBranch, PlanarTrunk, branch_axes, planar_mass_properties

__all__ = ["paper_standard_trunk", "paper_standard_derivation", "paper_standard_file"]


def paper_standard_file() -> Path:
    """The data file, ``headopt/data/trunks/paper_standard.yaml``."""
    return data_dir() / "trunks" / "paper_standard.yaml"


def _inputs(path=None):
    params = load_parameter_set(path or paper_standard_file())
    knife = KnifeGeometry.from_params(load_parameter_set("knives").group(params.extra["knife"]))
    coeff = CuttingCoefficients.from_params(
        load_parameter_set(params.extra["cutting_coefficients"]))
    return params, knife, coeff


def paper_standard_derivation(path=None) -> dict[str, Any]:
    """How the branch size follows from the paper's 28 kN (JSON-ready).

    Returns
    -------
    dict
        ``branch_diameter_m`` (Φ*), ``insertion_angle_rad``, ``peak_force_N`` (at Φ*),
        ``target_force_N`` (28 kN), ``knife``, ``cutting_coefficients``, ``method``, and
        ``source`` (the data file).
    """
    params, knife, coeff = _inputs(path)
    target = params["average_delimbing_force"]
    theta = params["branch_insertion_angle"]
    def peak(d):
        return float(np.asarray(branch_peak_force(d, theta, knife, coeff)))

    d_star = brentq(lambda d: peak(d) - target, 1e-3, 0.3, xtol=1e-12, rtol=1e-12)
    return {"branch_diameter_m": float(d_star), "insertion_angle_rad": float(theta),
            "peak_force_N": peak(d_star),
            "target_force_N": float(target), "knife": params.extra["knife"],
            "cutting_coefficients": params.extra["cutting_coefficients"],
            "method": ("root of max_p F(p; D, theta_b) = average_delimbing_force for D "
                       "(Brent), F = headopt.laws.delimbing.cutting_force, its maximum "
                       "headopt.head.performance.peak_cutting_force (the simulator's)"),
            "source": str(params.source)}


def paper_standard_trunk(*, path=None) -> PlanarTrunk:
    """The paper's standard trunk as a :class:`PlanarTrunk` (the simulator's input).

    Parameters
    ----------
    path : PathLike, optional
        Another data file of the same form (default ``headopt/data/trunks/paper_standard.yaml``).

    Returns
    -------
    PlanarTrunk
        Crooked, tapered, with perpendicular branches of Φ* on alternating sides; the
        derivation of Φ* is :func:`paper_standard_derivation`.
    """
    params, _, _ = _inputs(path)
    der = paper_standard_derivation(path)
    length = params["length"]
    s = np.linspace(0.0, length, int(round(length / 0.05)) + 1)
    bend = params["bend_length"]
    offset = params["sweep"] * bend * np.sin(math.pi * s / bend)
    radius = 0.5 * (params["butt_diameter"]
                    + (params["top_diameter"] - params["butt_diameter"]) * s / length)
    rho = params["density"]
    mass, inertia, com = planar_mass_properties(s, offset, radius, rho)
    pos = np.arange(params["first_branch"], length - params["top_clear_length"] + 1e-9,
                    params["branch_spacing"])
    d, theta = der["branch_diameter_m"], der["insertion_angle_rad"]
    par, perp = branch_axes(d, theta)
    b_mass = rho * math.pi * d * d / 4.0 * params["branch_length"]
    branches = [PlanarBranch(float(x), 1 if k % 2 == 0 else -1, d, theta,
                             params["branch_length"], float(par), float(perp), b_mass)
                for k, x in enumerate(pos)]
    return PlanarTrunk(s, offset, radius, branches, mass, inertia, com, 0.0)
