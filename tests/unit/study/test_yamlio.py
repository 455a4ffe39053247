import pytest

from headopt.study.yamlio import load_yaml_text

TEXT = """\
name: a
sampler:
  method: mc
  n: 16
cases:
  - drive: ideal
  - drive: torque_limited
"""


def test_lines_of_nested_keys_and_list_items():
    doc = load_yaml_text(TEXT)
    assert doc.lines[("name",)] == 1
    assert doc.lines[("sampler", "n")] == 4
    assert doc.lines[("cases", 1)] == 7
    assert doc.lines[("cases", 1, "drive")] == 7
    # an unknown deeper path falls back to its closest parent
    assert doc.line_of(("sampler", "n", "x")) == 4


def test_duplicate_keys_are_recorded():
    doc = load_yaml_text("a: 1\nb: 2\na: 3\n")
    assert doc.duplicates == [(("a",), 3)]


def test_no_object_construction():
    with pytest.raises(ValueError, match="not valid YAML"):
        load_yaml_text("x: !!python/object/apply:os.system ['echo hacked']\n")


def test_syntax_error_names_the_line():
    with pytest.raises(ValueError, match="line 2"):
        load_yaml_text("a: 1\n  b: [\n")
