"""One closest-name helper and one exception type for unknown names, in every layer."""

import pytest

import headopt.params as params
from headopt.errors import InputError, UnknownNameError, closest_name, did_you_mean
from headopt.laws.delimbing import KnifeGeometry
from headopt.laws.feeding import RollerGeometry
from headopt.params import UnitError, parse_quantity
from headopt.params.units import suggest_unit


def test_params_re_exports_the_shared_helper_and_type():
    assert params.UnknownNameError is UnknownNameError
    assert params.closest_name is closest_name
    assert params.did_you_mean is did_you_mean


def test_unknown_name_is_a_key_error_and_a_value_error():
    exc = UnknownNameError("drive", "idael", ["ideal", "torque_limited"])
    assert isinstance(exc, KeyError) and isinstance(exc, ValueError)
    assert isinstance(exc, InputError)
    assert str(exc) == "unknown drive 'idael'; did you mean 'ideal'? (valid: ideal, torque_limited)"
    assert exc.brief == "unknown drive 'idael'; did you mean 'ideal'?"
    assert exc.closest == "ideal" and exc.valid == ["ideal", "torque_limited"]
    assert did_you_mean("zzz", ["ideal"]) == ""


def test_roller_and_knife_fields_raise_the_same_type():
    with pytest.raises(UnknownNameError, match="did you mean 'rows'") as roller:
        RollerGeometry.from_params({"rwos": 24})
    assert isinstance(roller.value, KeyError)  # as before: a failed look-up
    with pytest.raises(UnknownNameError, match="did you mean 'thickness'") as knife:
        KnifeGeometry.from_params({"thicknes": 0.01})
    assert isinstance(knife.value, ValueError)  # as before: a bad mapping
    assert "missing knife field(s)" in str(knife.value)


@pytest.mark.parametrize(("number", "unit", "typical", "suggested"), [
    (350, "m", None, "mm"), (0.35, "m", None, "m"), (20, "m", None, "mm"),
    (5, "m", "5 m", "m"), (5000, "m", "5 m", "mm"), (8, "N", None, "kN"),
    (8000, "N", None, "N"), (22.14, "Pa", None, "MPa"), (0.25, "s", "1 ms", "ms"),
    (4, "m/s", None, "m/s"),
])
def test_a_bare_number_gets_the_unit_it_most_plausibly_meant(number, unit, typical,
                                                             suggested):
    assert suggest_unit(number, unit, typical) == suggested


def test_bare_number_message_has_its_two_halves():
    with pytest.raises(UnitError) as err:
        parse_quantity(350, "m", where="roller_diameter")
    assert str(err.value) == ("roller_diameter: 350 has no unit; expected a length with a "
                              "unit, e.g. '350 mm'")
    assert err.value.problem == "350 has no unit"
    assert err.value.expected == "a length with a unit, e.g. '350 mm'"
