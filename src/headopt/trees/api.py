"""Public entry points: one tree, or a population from one root seed."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from headopt.errors import InputError, read_text_file, yaml_error_message
from headopt.params import load_parameter_set
from headopt.trees.flexuosity import Flexuosity
from headopt.trees.generator import grow_tree
from headopt.trees.harvest import HarvestRule
from headopt.trees.parameters import WeberPennParameters, load_weber_penn
from headopt.trees.species import SpeciesPreset, load_species
from headopt.trees.tree import Tree, build_tree

__all__ = ["generate_tree", "generate_population", "resolve_spec", "default_density"]


def default_density() -> tuple[float, str]:
    """Green density used for plain Weber-Penn files [kg/m³]: the Wood Handbook fresh oak."""
    wh = load_parameter_set("wood_handbook_green")
    return float(wh["fresh_oak_density"]), "wood_handbook_green:fresh_oak_density"


def resolve_spec(spec: Any) -> SpeciesPreset | WeberPennParameters:
    """Turn a species name, a preset, a parameter file or parameters into a generator input.

    Parameters
    ----------
    spec : str, PathLike, SpeciesPreset or WeberPennParameters
        A species name of ``headopt/data/species``; a ``.xml`` Weber-Penn file (Arbaro format); a
        ``.yaml`` file that is either a species preset (it has ``correlated:``) or
        Weber-Penn names.
    """
    if isinstance(spec, (SpeciesPreset, WeberPennParameters)):
        return spec
    if isinstance(spec, (str, os.PathLike)):
        path = Path(spec)
        if path.suffix.lower() == ".xml":
            return load_weber_penn(path)
        if path.suffix.lower() in (".yaml", ".yml"):
            if not path.is_file():
                raise FileNotFoundError(f"tree parameter file not found: {path}")
            try:
                doc = yaml.safe_load(read_text_file(path))
            except yaml.YAMLError as exc:
                raise InputError(f"{path}: {yaml_error_message(exc)}") from None
            if isinstance(doc, dict) and "correlated" in doc:
                return load_species(path)
            return load_weber_penn(path)
        return load_species(str(spec))
    raise ValueError(f"params_or_species: expected a species name, a file path, a "
                     f"SpeciesPreset or WeberPennParameters, got {type(spec).__name__}")


def _seed_sequence(seed: Any) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, (bool, float)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed: expected a non-negative integer or a SeedSequence, got {seed!r}")
    return np.random.SeedSequence(int(seed))


def generate_tree(params_or_species: Any, seed: Any, *, flexuosity: Flexuosity | None = None,
                  sweep_class: Any = None, levels: int | None = None,
                  density_kg_m3: float | None = None, harvest: Any = None) -> Tree:
    """Generate one tree, deterministically from ``seed``.

    Leaves and pruning are not generated. ``levels=2`` gives the simulator's fast path
    (trunk and its first-level branches).

    Parameters
    ----------
    params_or_species : str, PathLike, SpeciesPreset or WeberPennParameters
        See :func:`resolve_spec`.
    seed : int or numpy.random.SeedSequence
        Seed of the tree's random stream.
    flexuosity : Flexuosity, optional
        Trunk sweep and crook; default: the species preset's, none for plain files.
    sweep_class : str or (float, float), optional
        Requested sweep class [cm/m]: ``"<=2"``, ``"2-4"``, ``">4"`` or ``(low, high)``.
    levels : int, optional
        Stem levels to grow (1-4); default the parameters' ``Levels``.
    density_kg_m3 : float, optional
        Green density [kg/m³]; default the preset's, or the Wood Handbook fresh oak value.
    harvest : None, True or HarvestRule, optional
        ``None`` (default): the whole tree as grown. ``True``: as harvested with the
        preset's ``harvest`` rule; a :class:`~headopt.trees.harvest.HarvestRule`: with
        that rule (:meth:`Tree.as_harvested`; the growth itself is the same either way).

    Returns
    -------
    Tree
    """
    spec = resolve_spec(params_or_species)
    ss = _seed_sequence(seed)
    rng = np.random.default_rng(ss)
    info: dict[str, Any] = {}
    if isinstance(spec, SpeciesPreset):
        params, drawn = spec.draw(rng)
        info["drawn_targets"] = drawn
        info["preset"] = spec.source
        if flexuosity is None:
            flexuosity = spec.flexuosity
        density, dsource = spec.density_kg_m3, spec.density_source
        name = spec.name
        if spec.harvest is not None:
            info["_harvest_default"] = spec.harvest
    else:
        params = spec
        density, dsource = default_density()
        name = spec.name
    if density_kg_m3 is not None:
        if not np.isfinite(density_kg_m3) or density_kg_m3 <= 0:
            raise ValueError(f"density_kg_m3: expected a positive density [kg/m^3], "
                             f"got {density_kg_m3!r}")
        density, dsource = float(density_kg_m3), "argument"
    info["density_source"] = dsource
    info["sweep_class"] = None if sweep_class is None else (
        sweep_class if isinstance(sweep_class, str) else list(sweep_class))
    grown = grow_tree(params, rng, levels=levels, flexuosity=flexuosity,
                      sweep_class=sweep_class)
    seed_record: Any = {"entropy": ss.entropy, "spawn_key": list(ss.spawn_key)}
    tree = build_tree(grown, density_kg_m3=density, seed=seed_record, species=name, info=info)
    if harvest is None or harvest is False:
        return tree
    if harvest is True:
        return tree.as_harvested()
    if isinstance(harvest, HarvestRule):
        return tree.as_harvested(harvest)
    raise ValueError(f"harvest: expected None, True or a HarvestRule, got {harvest!r}")


def generate_population(spec: Any, n: int, root_seed: int, **kwargs: Any) -> list[Tree]:
    """Generate ``n`` trees from one root seed (``SeedSequence(root_seed).spawn(n)``).

    Parameters
    ----------
    spec : str, PathLike, SpeciesPreset or WeberPennParameters
        See :func:`resolve_spec` (resolved once).
    n : int
        Number of trees [-].
    root_seed : int
        Root seed, recorded in every tree.
    **kwargs
        Passed to :func:`generate_tree` (``flexuosity``, ``sweep_class``, ``levels``...).

    Returns
    -------
    list[Tree]
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n: expected a non-negative integer, got {n!r}")
    resolved = resolve_spec(spec)
    children = _seed_sequence(root_seed).spawn(int(n))
    return [generate_tree(resolved, child, **kwargs) for child in children]
