"""``headopt calibrate`` on bad record files: every file's problems in one run, exit 2.

The record files are built here from the schemas (one valid record each), then broken
in a different way each, so the test needs no data folder.
"""

import pytest

from headopt.calibration.pipeline import FILES, read_record_folder
from headopt.calibration.records import SCHEMAS, RecordError
from headopt.cli import main

VALUES = {"text": "k1", "int": "1", "bool": "yes", "float": "0.5"}


def _record_file(schema) -> str:
    header = ",".join(f"{c.name} [{c.unit}]" if c.kind == "float" else c.name
                      for c in schema.columns)
    row = ",".join(VALUES[c.kind] for c in schema.columns)
    return f"# written by a test\n{header}\n{row}\n"


@pytest.fixture
def folder(tmp_path):
    for schema, name in FILES.items():
        (tmp_path / name).write_text(_record_file(SCHEMAS[schema]))
    return tmp_path


def test_the_built_folder_is_valid(folder):
    tables = read_record_folder(folder)
    assert sorted(tables) == sorted(FILES)
    assert tables["knives"].frame["thickness"].iloc[0] == 0.5


def _break_three_files(folder):
    grip = folder / FILES["gripping"]
    grip.write_bytes(grip.read_bytes().replace(b"\nk1,", b"\nk\xf0\x28,", 1))  # line 3
    feed = folder / FILES["feeding"]
    feed.write_text(feed.read_text().replace("clamp_force [N]", "clamp_forse [N]"))
    knives = folder / FILES["knives"]
    text = knives.read_text().splitlines()
    cells = text[2].split(",")
    cells[6] = "-1"  # thickness
    knives.write_text("\n".join([*text[:2], ",".join(cells)]) + "\n")


def test_every_file_s_problems_are_reported_in_one_run(folder):
    _break_three_files(folder)
    with pytest.raises(RecordError) as err:
        read_record_folder(folder)
    files = sorted({p.file for p in err.value.problems})
    assert files == sorted(str(folder / FILES[k]) for k in ("gripping", "feeding", "knives"))
    msg = str(err.value)
    assert f"{folder / FILES['gripping']}, row 3: character 2: byte 0xf0 is not UTF-8" in msg
    assert "column 'clamp_forse': unknown column for schema 'feeding'; did you mean " \
           "'clamp_force'?" in msg
    assert f"{folder / FILES['knives']}, row 3, column 'thickness': must be > 0" in msg


def test_a_knife_missing_from_knives_csv_is_reported_with_the_other_files(folder):
    cut = folder / FILES["cutting"]
    cut.write_text(cut.read_text().replace("\nk1,k1,k1,", "\nc1,oak,k2,"))
    feed = folder / FILES["feeding"]
    feed.write_text(feed.read_text().replace("lever_arm [m]", "lever_arm [kg]"))
    with pytest.raises(RecordError) as err:
        read_record_folder(folder)
    msg = str(err.value)
    assert "column 'knife': knife 'k2' is not in the knives table; did you mean 'k1'?" in msg
    assert "column 'lever_arm': wrong unit 'kg'" in msg


def test_calibrate_command_exits_2_naming_each_file_once(folder, capsys):
    _break_three_files(folder)
    rc = main(["calibrate", str(folder), "--out", str(folder / "out"), "--no-figures"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("headopt calibrate: error: 3 problem(s) in test records:")
    for key in ("gripping", "feeding", "knives"):
        assert err.count(str(folder / FILES[key])) == 1, err
    assert err.count("did you mean 'clamp_force'?") == 1
    assert "codec" not in err
    assert not (folder / "out").exists()  # nothing written


def test_header_without_unit_suggests_the_unit_of_its_numbers(folder):
    grip = folder / FILES["gripping"]
    text = grip.read_text().replace("roller_diameter [m]", "roller_diameter")
    grip.write_text(text.replace("\nk1,k1,0.5,", "\nk1,k1,350,"))
    with pytest.raises(RecordError) as err:
        read_record_folder(folder)
    (problem,) = err.value.problems
    assert problem.column == "roller_diameter"
    assert problem.message == ("no unit; expected a unit convertible to m, e.g. "
                               "'roller_diameter [mm]'")
