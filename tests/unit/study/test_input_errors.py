"""Every input error names its place once, says what was expected, and exits 2.

One test per message a user met: a binary study file, an unknown head (once, not once
per case), a misspelt kind (closest name, the kinds listed once), a YAML syntax error
(exit 2 like a schema error), a ``--set`` field (named as the option, not as a line of
the file), and a number without a unit (a sensible unit suggested).
"""

import pytest

from headopt.cli import main
from headopt.study import StudyValidationError, validate_study, validate_text

from .test_validate import BASE

SIMULATION = """\
name: sim
kind: simulation
seed: 1
head: {set: kesla25}
fidelity: planar
simulation:
  cases:
    ideal: {trunk: paper_standard, drive: ideal}
    limited: {trunk: paper_standard, drive: torque_limited}
    hydraulic: {trunk: paper_standard, drive: hydraulic}
    fourth: {trunk: paper_standard, drive: ideal}
"""


def _cli(capsys, *argv):
    rc = main(list(argv))
    return rc, capsys.readouterr().err


def _write(tmp_path, data, name="study.yaml"):
    path = tmp_path / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data)
    return path


def test_binary_study_file_names_the_file_and_line(tmp_path, capsys):
    data = BASE.encode().replace(b"kind: cadh_map", b"kind: cadh\xf0\x28map")
    path = _write(tmp_path, data)
    with pytest.raises(StudyValidationError) as err:
        validate_study(path)
    (problem,) = err.value.problems
    assert (problem.line, problem.column) == (3, 11)
    assert "byte 0xf0 is not UTF-8 text" in problem.message
    for command in ("validate", "run"):
        rc, out = _cli(capsys, command, str(path))
        assert rc == 2
        assert out.count(str(path)) == 1 and out.count("line 3, column 11") == 1
        assert out.count("not UTF-8") == 1 and "codec" not in out


def test_unknown_head_is_reported_once_not_once_per_case(tmp_path, capsys):
    rc, out = _cli(capsys, "validate", str(_write(tmp_path, SIMULATION)))
    assert rc == 2
    assert out.count("unknown head 'kesla25'; did you mean 'kesla25rh_like'?") == 1, out
    assert out.count("kesla25rh_like") == 2  # the hint, and the valid heads listed once
    assert out.count("line 4: head.set") == 1
    assert "1 problem in the study file" in out


def test_misspelt_kind_gets_the_closest_and_the_kinds_once(tmp_path, capsys):
    rc, out = _cli(capsys, "validate",
                   str(_write(tmp_path, BASE.replace("kind: cadh_map", "kind: cadh_mapp"))))
    assert rc == 2
    assert out.count("line 3: kind: 'cadh_mapp' is not one of the choices; did you mean "
                     "'cadh_map'? (expected one of: cadh_map, simulation,") == 1, out
    assert out.count("design_comparison") == 1  # the valid kinds, listed once
    assert out.count("cadh_mapp") == 1


@pytest.mark.parametrize(("old", "new", "hint"), [
    ("seed: 7", "seed: 7\nfidelity: planer", "did you mean 'planar'?"),
    ("seed: 7", "seed: 7\nsampler: {method: lhss, n: 4}", "did you mean 'lhs'?"),
    ("seed: 7", "seed: 7\ntrees: {sweep_class: '2-5'}", "did you mean '2-4'?"),
])
def test_every_enumerated_field_gets_a_did_you_mean(old, new, hint):
    with pytest.raises(StudyValidationError) as err:
        validate_text(BASE.replace(old, new))
    assert str(err.value).count(hint) == 1, str(err.value)


def test_yaml_syntax_error_exits_2_like_a_schema_error(tmp_path, capsys):
    path = _write(tmp_path, BASE.replace("seed: 7", "seed: [7"))
    for command in ("validate", "run"):
        rc, out = _cli(capsys, command, str(path))
        assert rc == 2
        assert out.count(str(path)) == 1
        assert out.count("not valid YAML") == 1 and out.count("line 5, column 9") == 1, out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.yaml"]  # nothing written


def test_set_option_is_named_not_a_line_of_the_file(tmp_path, capsys):
    path = _write(tmp_path, BASE)
    with pytest.raises(StudyValidationError) as err:
        validate_study(path, {"sampler.nn": 5})
    assert {p.option for p in err.value.problems} == {"sampler.nn"}
    assert all(p.line is None for p in err.value.problems)
    rc, out = _cli(capsys, "validate", str(path), "--set", "sampler.nn=5")
    assert rc == 2
    assert out.count("--set sampler.nn: unknown key 'nn'; did you mean 'n'?") == 1, out
    assert "line " not in out
    # a value the option put in place of the file's is the option's too
    rc, out = _cli(capsys, "validate", str(path), "--set", "cadh_map.clamp_force=5 m")
    assert rc == 2 and out.count("--set cadh_map.clamp_force: '5 m' has unit") == 1
    assert "line " not in out
    # a path through a scalar, and a malformed option, are input errors too
    rc, out = _cli(capsys, "validate", str(path), "--set", "seed.x=1")
    assert rc == 2 and out.count("--set seed.x: seed is 7, not a mapping") == 1, out
    rc, out = _cli(capsys, "validate", str(path), "--set", "sampler")
    assert rc == 2 and out.count("--set 'sampler': expected KEY=VALUE") == 1


def test_a_number_without_unit_names_a_sensible_unit(tmp_path, capsys):
    path = _write(tmp_path, BASE.replace("[350 mm]", "[350]"))
    rc, out = _cli(capsys, "validate", str(path))
    assert rc == 2
    assert out.count("line 14: cadh_map.roller_diameters[0]: 350 has no unit (expected a "
                     "length with a unit, e.g. '350 mm')") == 1, out
    assert "'350 m'" not in out
    with pytest.raises(StudyValidationError, match=r"e\.g\. '0\.35 m'"):
        validate_text(BASE.replace("[350 mm]", "[0.35]"))
    with pytest.raises(StudyValidationError, match=r"e\.g\. '8 kN'"):
        validate_text(BASE.replace("clamp_force: 20 kN", "clamp_force: 8"))


def test_log_length_without_unit_suggests_metres():
    text = BASE.replace("seed: 7", "seed: 7\ntrees: {harvest: {log_length: 5, reason: r}}")
    with pytest.raises(StudyValidationError) as err:
        validate_text(text)
    p = next(p for p in err.value.problems if p.path[-1] == "log_length")
    assert p.message == "5 has no unit"
    assert p.expected == "a length with a unit, e.g. '5 m'"


@pytest.mark.parametrize("argv", [
    ["tree", "--species", "oka", "--seed", "1"],
    ["tree", "--species", "oak", "--seed", "1", "--sweep-class", "bogus"],
    ["simulate", "--head", "kesla25", "--seed", "1", "--no-animation"],
    ["simulate", "--seed", "1", "--speed", "4", "--no-animation"],
])
def test_tree_and_simulate_exit_2_on_bad_input(tmp_path, capsys, argv):
    rc, out = _cli(capsys, *argv, "--out", str(tmp_path / "out"))
    assert rc == 2
    assert out.count("error:") == 1 and "Traceback" not in out
    assert not (tmp_path / "out").exists()


def test_simulate_names_a_binary_head_file(tmp_path, capsys):
    head = _write(tmp_path, b"name: x\n\xff\n", "head.yaml")
    rc, out = _cli(capsys, "simulate", "--head", str(head), "--seed", "1", "--out",
                   str(tmp_path / "out"))
    assert rc == 2
    assert out.count("line 2, column 1: byte 0xff is not UTF-8 text") == 1, out
