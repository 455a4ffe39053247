"""Validation reports every problem at once, with field path, line and expected form."""

import pytest

from headopt.cli import main
from headopt.study import StudyValidationError, validate_text

BASE = """\
name: check
description: validation test
kind: cadh_map
seed: 7
cadh_map:
  roller:
    width: 200 mm
    rows: 24
    spikes_per_row_odd: 4
    spikes_per_row_even: 5
    front_cut_angle: 45 deg
    back_cut_angle: 45 deg
  spike_types: [{diameter: 20 mm, height: 14 mm}]
  roller_diameters: [350 mm]
  trunk_diameters: {start: 150 mm, stop: 500 mm, num: 8}
  clamp_force: 20 kN
"""

THREE_MISTAKES = (BASE.replace("seed: 7", "sede: 7")            # misspelt key (line 4)
                  .replace("clamp_force: 20 kN", "clamp_force: 20 kg")   # wrong unit
                  .replace("[350 mm]", "[-350 mm]"))                    # negative diameter


def _problems(text):
    with pytest.raises(StudyValidationError) as info:
        validate_text(text, source="s.yaml")
    return info.value


def test_three_mistakes_reported_together_with_paths_and_lines():
    err = _problems(THREE_MISTAKES)
    msg = str(err)
    by_path = {p.path: p for p in err.problems}
    assert ("sede",) in by_path and "did you mean 'seed'" in by_path[("sede",)].message
    assert by_path[("sede",)].line == 4
    assert ("cadh_map", "clamp_force") in by_path
    assert "not convertible to N" in by_path[("cadh_map", "clamp_force")].message
    assert by_path[("cadh_map", "clamp_force")].line == 16
    assert ("cadh_map", "roller_diameters", 0) in by_path
    assert "positive" in by_path[("cadh_map", "roller_diameters", 0)].message
    # one message holds all three, each with its dotted path
    for text in ("sede", "cadh_map.clamp_force", "cadh_map.roller_diameters[0]"):
        assert text in msg
    # the missing 'seed' is the consequence of the misspelling and is reported as well
    assert ("seed",) in by_path


def test_three_mistakes_on_the_command_line(tmp_path, capsys, monkeypatch):
    study = tmp_path / "bad.yaml"
    study.write_text(THREE_MISTAKES)
    monkeypatch.chdir(tmp_path)
    for command in (["validate", str(study)], ["run", str(study)]):
        rc = main(command)
        err = capsys.readouterr().err
        assert rc != 0
        assert "sede" in err and "cadh_map.clamp_force" in err
        assert "cadh_map.roller_diameters[0]" in err
    # validation happens before anything is created
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


@pytest.mark.parametrize("name", ["../../etc", "a/b", "..", "with space", "", "x" * 81])
def test_unsafe_study_names_are_rejected(name):
    err = _problems(BASE.replace("name: check", f"name: {name!r}"))
    assert any(p.path == ("name",) for p in err.problems)


def test_unknown_nested_key_names_closest_and_valid_keys():
    err = _problems(BASE.replace("rows: 24", "rwos: 24"))
    p = next(p for p in err.problems if p.path == ("cadh_map", "roller", "rwos"))
    assert "did you mean 'rows'" in p.message
    assert "spikes_per_row_odd" in p.expected


def test_sobol_size_must_be_power_of_two():
    text = BASE + "sampler: {method: saltelli, n: 100}\n"
    err = _problems(text)
    p = next(p for p in err.problems if p.path[0] == "sampler")
    assert "power of two" in p.message and p.line == 17


def test_wrong_kind_names_valid_kinds():
    err = _problems(BASE.replace("kind: cadh_map", "kind: sobool"))
    p = next(p for p in err.problems if p.path == ("kind",))
    assert "did you mean 'sobol'?" in p.message
    assert p.expected.startswith("one of: ") and "sobol" in p.expected


def test_block_required_for_kind():
    err = _problems("name: x\nkind: simulation\nseed: 1\nfidelity: planar\n")
    assert any(p.path == ("simulation",) for p in err.problems)


def test_duplicate_key_is_a_problem():
    err = _problems(BASE + "seed: 8\n")
    assert any("twice" in p.message and p.line == 17 for p in err.problems)


def test_overrides_are_validated_too():
    err = _problems_over(BASE, {"cadh_map.clamp_force": "5 m"})
    assert any(p.path == ("cadh_map", "clamp_force") for p in err.problems)


def _problems_over(text, overrides):
    with pytest.raises(StudyValidationError) as info:
        validate_text(text, overrides=overrides)
    return info.value
