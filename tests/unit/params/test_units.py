"""Units at the boundary: parse_quantity converts once to SI and fails loudly."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from headopt.params import UnitError, parse_quantity, to_si


@pytest.mark.parametrize(
    ("text", "unit", "expected"),
    [
        ("350 mm", "m", 0.35),
        ("22.14 MPa", "Pa", 22.14e6),
        ("7.76 N/mm^2", "Pa", 7.76e6),
        ("85.27 N/mm", "N/m", 85270.0),
        ("4 m/s", "m/s", 4.0),
        ("2500 N*m", "N*m", 2500.0),
        ("90 deg", "rad", math.pi / 2),
        ("1080 kg/m^3", "kg/m^3", 1080.0),
        ("100 kW", "W", 1e5),
    ],
)
def test_parse_quantity_converts_to_si(text, unit, expected):
    # exact decimal conversions: only round-off is allowed
    assert parse_quantity(text, unit) == pytest.approx(expected, rel=1e-12)


def test_bare_number_needs_a_unit_unless_allowed():
    with pytest.raises(UnitError, match="has no unit"):
        parse_quantity(0.35, "m", where="study.yaml: head.roller_diameter")
    assert to_si(0.35, "m") == 0.35
    assert parse_quantity(0.5, "1") == 0.5


def test_wrong_dimension_names_the_field():
    with pytest.raises(UnitError, match=r"head\.roller_diameter.*not convertible to m"):
        parse_quantity("350 kg", "m", where="head.roller_diameter")


def test_unknown_unit_is_an_error():
    with pytest.raises(UnitError, match="cannot read"):
        parse_quantity("350 furlongz", "m")


@given(st.floats(min_value=1e-6, max_value=1e6, allow_nan=False))
def test_mm_round_trip(value):
    assert parse_quantity(f"{value!r} mm", "m") == pytest.approx(value / 1000, rel=1e-12)
