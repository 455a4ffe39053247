"""Checks and helpers shared by the study kinds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from headopt.params import (
    ParameterSet,
    ParameterSetError,
    UnitError,
    UnknownNameError,
    load_parameter_set,
    parse_quantity,
)
from headopt.study.errors import Problem, unknown_name_problem
from headopt.study.schema import SetRef, Study
from headopt.study.yamlio import YamlDocument

__all__ = ["check_parameter_ref", "material_parameters", "PAPER_REFERENCE", "store_file"]

#: the results store's file in a run's ``store_dir`` (every kind writes to this one)
STORE_FILE = "evaluations.sqlite"

PAPER_REFERENCE = ("Modelling and simulation of an harvester head mechanism (ECOMEF project): "
                   "spike contact areas (Eq. 1-2), equivalent adhesion coefficient (Fig. 10-11), "
                   "delimbing law (Eq. 3-4, Table 2), simulation of the reference head "
                   "(Fig. 16-17).")


def check_parameter_ref(ref: SetRef, path: tuple, doc: YamlDocument) -> list[Problem]:
    """Problems of a parameter-set reference: unknown set, unknown override, wrong unit."""
    try:
        pset = load_parameter_set(ref.set)
    except UnknownNameError as exc:
        return [unknown_name_problem((*path, "set"), exc, doc.line_of((*path, "set")),
                                     "a set of headopt/data/parameters: " + ", ".join(exc.valid))]
    except ParameterSetError as exc:
        return [Problem((*path, "set"), f"parameter set is malformed: {exc}", "",
                        doc.line_of((*path, "set")))]
    problems = []
    for key, value in ref.overrides.items():
        where = (*path, "overrides", key)
        if key not in pset.data:
            problems.append(unknown_name_problem(where, UnknownNameError(
                f"parameter of set {pset.name!r}", key, pset.data), doc.line_of(where)))
            continue
        unit = pset.units[key]
        try:
            parse_quantity(value, unit, where="", allow_bare=False)
        except UnitError as exc:
            problems.append(Problem(where, exc.problem, exc.expected or f"a quantity in {unit}",
                                    doc.line_of(where)))
    return problems


def material_parameters(study: Study) -> ParameterSet:
    """The study's material parameter set with its overrides applied (SI)."""
    ref = study.parameters
    pset = load_parameter_set(ref.set)
    values = {k: parse_quantity(v, pset.units[k], where=f"parameters.overrides.{k}")
              for k, v in ref.overrides.items()}
    return pset.with_overrides(values)


def store_file(ctx: Any) -> Path | None:
    """The results store of a run context, or None when it has no ``store_dir``.

    A kind called outside :func:`headopt.study.run_study` (a notebook, a test) with a
    context that has no store computes everything and stores nothing.
    """
    folder = getattr(ctx, "store_dir", None)
    return None if folder is None else Path(folder) / STORE_FILE
