"""Parameter sets and units at the boundary."""

from headopt.errors import InputError, did_you_mean
from headopt.params.sets import (
    ParameterSet,
    ParameterSetError,
    UnknownNameError,
    available_parameter_sets,
    data_dir,
    load_parameter_set,
    lookup,
)
from headopt.params.units import UnitError, closest_name, parse_quantity, to_si

__all__ = [
    "InputError",
    "ParameterSet",
    "ParameterSetError",
    "UnknownNameError",
    "UnitError",
    "available_parameter_sets",
    "closest_name",
    "data_dir",
    "did_you_mean",
    "load_parameter_set",
    "lookup",
    "parse_quantity",
    "to_si",
]
