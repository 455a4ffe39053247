"""Parameter sets: YAML with units and citations, closest-name errors."""

import textwrap

import pytest

from headopt.params import (
    ParameterSetError,
    UnknownNameError,
    available_parameter_sets,
    load_parameter_set,
    lookup,
)


def test_paper_reference_values_in_si():
    p = load_parameter_set("paper_reference")
    assert p["stress_perpendicular"] == pytest.approx(22.14e6, rel=1e-12)
    assert p["stress_parallel"] == pytest.approx(24.14e6, rel=1e-12)
    assert p["cutting_coefficient_x"] == pytest.approx(7.76e6, rel=1e-12)
    assert p["cutting_coefficient_z"] == pytest.approx(182.09e6, rel=1e-12)
    assert p["cutting_coefficient_edge"] == pytest.approx(85.27e3, rel=1e-12)
    assert "Table 2" in p.citation_of("cutting_coefficient_x")


def test_every_shipped_set_loads_and_cites_every_value():
    names = available_parameter_sets()
    assert "paper_reference" in names and "wood_handbook_green" in names
    for name in names:
        p = load_parameter_set(name)
        for key in p:
            assert p.citation_of(key), f"{name}:{key} has no citation text"


def test_wood_handbook_groups():
    p = load_parameter_set("wood_handbook_green")
    oak = p.group("species.white_oak")
    assert oak["compression_parallel"] == pytest.approx(24.5e6)
    assert oak["specific_gravity"] == pytest.approx(0.60)
    assert p["coefficient_of_variation.compression_perpendicular"] == pytest.approx(0.28)


def test_misspelt_names_name_the_closest():
    p = load_parameter_set("paper_reference")
    with pytest.raises(UnknownNameError, match="did you mean 'stress_parallel'"):
        p["stress_paralel"]
    with pytest.raises(UnknownNameError, match="did you mean 'paper_reference'"):
        load_parameter_set("paper_referense")
    with pytest.raises(UnknownNameError, match="did you mean 'oak'"):
        lookup({"oak": 1, "beech": 2}, "oaak", "species")


def test_malformed_file_lists_every_problem(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(textwrap.dedent("""
        name: bad
        citations: {a: "A source"}
        paramters: {}
    """))
    with pytest.raises(ParameterSetError) as info:
        load_parameter_set(f)
    msg = str(info.value)
    assert "did you mean 'parameters'" in msg
    assert "'parameters' must be a mapping" in msg

    f.write_text(textwrap.dedent("""
        name: bad
        citations: {a: "A source"}
        parameters:
          length: {value: 3 kg, unit: m, citation: a}
          width: {value: 3 mm, citation: a}
          depth: {value: 3 mm, unit: m, citation: b}
    """))
    with pytest.raises(ParameterSetError) as info:
        load_parameter_set(f)
    msg = str(info.value)
    assert "parameters.length" in msg and "not convertible to m" in msg
    assert "parameters.width: missing 'unit'" in msg
    assert "parameters.depth: citation 'b'" in msg


def test_overrides_keep_names_strict():
    p = load_parameter_set("paper_reference")
    q = p.with_overrides({"stress_parallel": 20e6})
    assert q["stress_parallel"] == 20e6 and p["stress_parallel"] == pytest.approx(24.14e6)
    with pytest.raises(UnknownNameError):
        p.with_overrides({"stres_parallel": 1.0})


def test_a_parameter_set_pickles_to_an_equal_read_only_set():
    """Its read-only map pickles (a mappingproxy has no pickle of its own), e.g. to a
    study's workers by the standard pickle."""
    import pickle
    from types import MappingProxyType

    from headopt.params import load_parameter_set

    ps = load_parameter_set("paper_reference")
    back = pickle.loads(pickle.dumps(ps))
    assert back == ps and dict(back) == dict(ps)
    assert isinstance(back.data, MappingProxyType)
    assert (back.name, back.units, back.citations, back.citation_keys) == (
        ps.name, ps.units, ps.citations, ps.citation_keys)
    changed = ps.with_overrides({"stress_parallel": 1.0e7})
    again = pickle.loads(pickle.dumps(changed))
    assert again["stress_parallel"] == 1.0e7 and type(again.data) is dict
