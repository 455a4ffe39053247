"""One tree population for every layer: a preset's branches on the merchantable stem.

:func:`branch_population` gives, for a species preset, the law of the branches that a
harvester head meets, i.e. the first-level branches of the as-harvested stem
(:meth:`headopt.trees.Tree.as_harvested` with the preset's ``harvest`` rule):

- ``diameter``: the preset's ``branch_diameter_m`` law (the truncated lognormal the
  generator draws each trunk branch from, :class:`~headopt.trees.distributions.TruncatedLognormal`)
  truncated further below the crown-break diameter of the harvest rule. Why exactly that:
  the generator draws the branches independently of their position and of the fork and
  top-diameter criteria, and the stem ends below the first branch of at least the
  crown-break diameter, so every branch left on the stem is a draw conditioned on being
  thinner than it (the stem diameter caps a branch only where the stem is thinner than
  ``max_m``, never on a merchantable stem whose top diameter exceeds ``max_m``);
- ``insertion_angle``: uniform in ``1DownAngle ± 1DownAngleV`` [rad], the Weber-Penn down
  angle the generator draws (the grown geometry adds a few degrees of stem and branch
  curvature);
- ``branches_per_m``: mean and sd of the preset's branches per metre of crown (the branchy
  part of the stem above the crown base);
- optionally (``n_trees > 0``) the per-stem statistics of that many generated,
  as-harvested trees: branches per stem, merchantable length, reasons of the stem end.

``tests/unit/trees/test_population.py`` checks this object against the generator
(Kolmogorov-Smirnov at the 1 % level on the branches of 80 generated stems per preset).
The design problem, the UQ stall model and the simulator's trees can all take their
branches from here instead of separate distributions.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from headopt.trees.api import generate_population
from headopt.trees.distributions import TruncatedLognormal
from headopt.trees.harvest import HarvestRule
from headopt.trees.species import SpeciesPreset, load_species

__all__ = ["BranchPopulation", "UniformLaw", "branch_population"]


@dataclass(frozen=True)
class UniformLaw:
    """Uniform law on ``[low, high]`` (the unit of the bounds)."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not self.low < self.high:
            raise ValueError(f"UniformLaw: need low < high, got {self.low}, {self.high}")

    def cdf(self, x) -> np.ndarray:
        """``P(X <= x)``."""
        return np.clip((np.asarray(x, float) - self.low) / (self.high - self.low), 0.0, 1.0)

    def pdf(self, x) -> np.ndarray:
        """Density."""
        x = np.asarray(x, float)
        return np.where((x >= self.low) & (x <= self.high), 1.0 / (self.high - self.low), 0.0)

    def ppf(self, u) -> np.ndarray:
        """Quantile function."""
        return self.low + np.asarray(u, float) * (self.high - self.low)

    quantile = ppf

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` values from ``rng``."""
        return self.ppf(rng.uniform(0.0, 1.0, int(n)))

    @property
    def mean(self) -> float:
        """``E[X]``."""
        return 0.5 * (self.low + self.high)

    @property
    def sd(self) -> float:
        """Standard deviation."""
        return (self.high - self.low) / math.sqrt(12.0)

    def to_dict(self) -> dict:
        """JSON-ready description."""
        return {"law": "uniform", "low": self.low, "high": self.high}


@dataclass(frozen=True)
class BranchPopulation:
    """A preset's first-level branches on the as-harvested stem (see the module docstring).

    Attributes
    ----------
    species : str
        Preset name.
    diameter : TruncatedLognormal
        Branch base diameter Φ [m] on the merchantable stem.
    generator_diameter : TruncatedLognormal
        The law every trunk branch is drawn from (before the harvest cut) [m].
    insertion_angle : UniformLaw
        Insertion angle θ_b [rad].
    branches_per_m : tuple of float
        ``(mean, sd)`` of the branches per metre of crown [1/m].
    harvest : HarvestRule
        The preset's harvest rule.
    per_stem : dict
        Empty, or (``n_trees > 0``) ``n_trees``, ``seed``, ``branches_mean``,
        ``branches_sd``, ``length_mean_m``, ``branches_per_m_of_stem`` (total branches over
        total merchantable length), ``stem_end_reasons`` (counts).
    source : str
        The preset file.
    """

    species: str
    diameter: TruncatedLognormal
    generator_diameter: TruncatedLognormal
    insertion_angle: UniformLaw
    branches_per_m: tuple[float, float]
    harvest: HarvestRule
    per_stem: dict = field(default_factory=dict)
    source: str = ""

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``n`` branches: diameters [m] and insertion angles [rad] (diameters drawn first)."""
        return self.diameter.sample(n, rng), self.insertion_angle.sample(n, rng)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (SI units)."""
        return {"species": self.species, "diameter_m": self.diameter.to_dict(),
                "generator_diameter_m": self.generator_diameter.to_dict(),
                "insertion_angle_rad": self.insertion_angle.to_dict(),
                "branches_per_m_of_crown": {"mean": self.branches_per_m[0],
                                            "sd": self.branches_per_m[1]},
                "harvest": self.harvest.to_dict(), "per_stem": dict(self.per_stem),
                "source": self.source}


def branch_population(species: str | SpeciesPreset, *, n_trees: int = 0, seed: int = 0,
                      harvest: HarvestRule | None = None) -> BranchPopulation:
    """The branch population of a preset on its merchantable stem.

    Parameters
    ----------
    species : str or SpeciesPreset
        A preset name of ``headopt/data/species`` or a loaded preset; it must use
        ``branch_diameter_m`` and carry a ``harvest`` rule (or pass ``harvest``).
    n_trees : int
        If > 0, also grow that many as-harvested trees (``generate_population(species,
        n_trees, seed, levels=2, harvest=...)``) and record their per-stem statistics.
    seed : int
        Root seed of those trees.
    harvest : HarvestRule, optional
        Another harvest rule than the preset's.

    Returns
    -------
    BranchPopulation
    """
    preset = species if isinstance(species, SpeciesPreset) else load_species(species)
    law = preset.branch_diameter_law()
    if law is None:
        raise ValueError(f"branch_population: preset {preset.name!r} ({preset.source}) draws "
                         f"branch diameters as a ratio of the stem diameter "
                         f"(branch_diameter_ratio), not from a law; give it "
                         f"correlated.branch_diameter_m")
    rule = harvest if harvest is not None else preset.harvest
    if rule is None:
        raise ValueError(f"branch_population: preset {preset.name!r} ({preset.source}) has "
                         f"no harvest rule; add a 'harvest:' block or pass harvest=")
    merchantable = law.truncated(high=rule.crown_break_branch_diameter_m)
    ia = preset.correlated["insertion_angle_deg"]
    angle = UniformLaw(math.radians(ia["mean"] - ia["spread"]),
                       math.radians(ia["mean"] + ia["spread"]))
    bp = preset.correlated["branches_per_m"]
    per_stem: dict[str, Any] = {}
    if n_trees:
        trees = generate_population(preset, int(n_trees), int(seed), levels=2, harvest=rule)
        counts = np.array([len(t.planar().branches) for t in trees], dtype=float)
        lengths = np.array([t.stem_end.position_m for t in trees])
        per_stem = {"n_trees": int(n_trees), "seed": int(seed),
                    "branches_mean": float(counts.mean()),
                    "branches_sd": float(counts.std(ddof=1)) if counts.size > 1 else 0.0,
                    "length_mean_m": float(lengths.mean()),
                    "branches_per_m_of_stem": float(counts.sum() / lengths.sum()),
                    "stem_end_reasons": dict(Counter(t.stem_end.reason for t in trees))}
    return BranchPopulation(preset.name, merchantable, law, angle,
                            (float(bp["mean"]), float(bp["sd"])), rule, per_stem,
                            preset.source)
