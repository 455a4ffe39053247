"""Parameter files, determinism, generated geometry, exports and the command."""

import json
from pathlib import Path

import numpy as np
import pytest

from headopt.cli import main
from headopt.trees import (
    TreeParameterError,
    generate_population,
    generate_tree,
    load_species,
    load_weber_penn,
    parameters_from_mapping,
)
from headopt.trees.generator import TRUNK_POINTS, grow_tree

DATA = Path(__file__).resolve().parents[3] / "src" / "headopt" / "data"
OAK_XML = DATA / "weber-penn" / "ca_black_oak.xml"


def test_bad_file_reports_all_three_problems(tmp_path):
    bad = OAK_XML.read_text().replace('"Shape"', '"Shpae"').replace(
        '<param name="Scale" value="10"/>', '<param name="Scale" value="-3"/>').replace(
        '<param name="Levels" value="3"/>', '<param name="Levels" value="7"/>')
    path = tmp_path / "bad.xml"
    path.write_text(bad)
    with pytest.raises(TreeParameterError) as err:
        load_weber_penn(path)
    msg = str(err.value)
    assert len(err.value.problems) == 3
    assert "Shpae" in msg and "did you mean 'Shape'" in msg
    assert "Scale: value -3" in msg
    assert "Levels: value 7 out of range" in msg


def test_missing_parameter_takes_and_records_its_default(tmp_path):
    text = OAK_XML.read_text().replace('<param name="Flare" value="1.2"/>', "")
    path = tmp_path / "noflare.xml"
    path.write_text(text)
    params = load_weber_penn(path)
    assert params["Flare"] == 0.5
    assert "Flare" in params.defaults_used
    tree = generate_tree(params, 1, levels=1)
    record = json.loads(tree.to_json())
    assert "Flare" in record["weber_penn"]["defaults_used"]
    assert "leaves not generated" in record["notes"]


def test_yaml_with_the_same_names_gives_the_same_tree(tmp_path):
    import xml.etree.ElementTree as ET

    root = ET.parse(OAK_XML).getroot()
    names = {p.get("name"): float(p.get("value")) for p in root.iter("param")}
    import yaml

    path = tmp_path / "oak.yaml"
    path.write_text(yaml.safe_dump({"name": "ca_black_oak", "weber_penn": names}))
    a = generate_tree(OAK_XML, 3, levels=2)
    b = generate_tree(path, 3, levels=2)
    np.testing.assert_array_equal(a.stem_points, b.stem_points)
    assert len(a.branches) == len(b.branches)


def test_published_file_generates_a_full_tree():
    tree = generate_tree(OAK_XML, 11)
    counts = tree.to_dict(include_geometry=False)["stem_counts_per_level"]
    assert len(counts) == 3 and counts[1] > 0 and counts[2] > 0
    assert 0 < tree.height_m <= 20.0 + 1e-9  # Scale 10 +- 10, 0Length 1
    assert np.isfinite(tree.volume_m3) and tree.volume_m3 > 0


def test_same_seed_same_tree_different_seed_different_tree():
    oak = load_species("oak")
    a, b, c = (generate_tree(oak, s, levels=2) for s in (5, 5, 6))
    np.testing.assert_array_equal(a.stem_points, b.stem_points)
    assert a.to_json() == b.to_json()
    assert not np.array_equal(a.stem_points, c.stem_points)
    assert a.height_m != c.height_m
    pop1 = generate_population(oak, 3, 99, levels=1)
    pop2 = generate_population(oak, 3, 99, levels=1)
    assert [t.dbh_m for t in pop1] == [t.dbh_m for t in pop2]
    assert len({t.dbh_m for t in pop1}) == 3


def test_trunk_volume_matches_closed_form_of_a_cone():
    # straight, no flare, no lobes, linear taper to a point: V = pi r^2 L / 3
    p = parameters_from_mapping({"Scale": 10, "Ratio": 0.02, "Flare": 0, "0Taper": 1.0,
                                 "0CurveV": 0, "0Curve": 0, "Levels": 1})
    tree = generate_tree(p, 0)
    r0 = 10 * 0.02
    # frustum sums are exact for a cone made of straight pieces
    assert tree.volume_m3 == pytest.approx(np.pi * r0 ** 2 * 10 / 3, rel=1e-9)
    assert tree.height_m == pytest.approx(10.0, rel=1e-12)
    assert tree.dbh_m == pytest.approx(2 * r0 * (1 - 1.3 / 10), rel=1e-6)
    assert tree.mass_kg == pytest.approx(tree.volume_m3 * 1080.0)


def test_generated_helix_has_the_rule_radius():
    p = parameters_from_mapping({"Scale": 10, "Levels": 2, "1Branches": 3, "1CurveV": -45,
                                 "1CurveRes": 2, "1Length": 0.5, "1LengthV": 0,
                                 "BaseSize": 0.2, "Shape": 3, "0CurveV": 0})
    grown = grow_tree(p, np.random.default_rng(0))
    br = grown.levels[1]
    for r in range(br.count):
        pts = br.points[r]
        axis = pts[-1] - pts[0]
        axis /= np.linalg.norm(axis)
        rel = pts - pts[0]
        lateral = rel - np.outer(rel @ axis, axis)
        # the helix winds around an axis offset by r from the base: its lateral extent
        # (diameter) is 2 r, r = tan(45) * L / (2 pi CurveRes)
        r_rule = br.length[r] / (2 * np.pi * 2)
        extent = np.max(np.linalg.norm(lateral[:, None] - lateral[None], axis=2))
        assert extent == pytest.approx(2 * r_rule, rel=0.03)  # 8 points per turn


def test_branch_records_and_section_axes():
    tree = generate_tree("oak", 4, levels=2)
    on_trunk = tree.branches_of_trunk()
    assert on_trunk
    for b in on_trunk:
        assert 0 < b.insertion_angle_rad < np.pi
        assert b.axis_perpendicular_m == pytest.approx(b.diameter_m)
        assert b.axis_parallel_m == pytest.approx(b.diameter_m / np.sin(b.insertion_angle_rad))
        assert 0 <= b.position_m <= tree.stem_s[-1]


def test_planar_mass_and_inertia_of_a_cylinder():
    p = parameters_from_mapping({"Scale": 8, "Ratio": 0.02, "Flare": 0, "0Taper": 0.0,
                                 "0CurveV": 0, "Levels": 1})
    tree = generate_tree(p, 0, density_kg_m3=1000.0)
    pl = tree.planar(0.3)
    r, L = 8 * 0.02, 8.0
    mass = 1000 * np.pi * r ** 2 * L
    assert pl.mass_kg == pytest.approx(mass, rel=1e-9)
    # rod about a diameter through the centre: m (L^2/12 + r^2/4)
    assert pl.inertia_kgm2 == pytest.approx(mass * (L ** 2 / 12 + r ** 2 / 4), rel=1e-4)
    assert pl.centre_of_mass_m[0] == pytest.approx(L / 2, rel=1e-9)
    assert np.all(np.diff(pl.s) > 0)


def test_planar_branch_sides_follow_the_azimuth():
    tree = generate_tree("beech", 2, levels=2)
    sides0 = np.array([b.side for b in tree.planar(0.0).branches])
    sides_pi = np.array([b.side for b in tree.planar(np.pi).branches])
    np.testing.assert_array_equal(sides0, -sides_pi)
    assert len(sides0) == len(tree.branches_of_trunk())


def test_trunk_resolution():
    tree = generate_tree("ash", 1, levels=1)
    assert tree.stem_points.shape[0] >= TRUNK_POINTS


def test_command_writes_json_mesh_and_png(tmp_path, capsys):
    out = tmp_path / "t"
    code = main(["tree", "--species", "chestnut", "--seed", "3", "--out", str(out),
                 "--sweep-class", "2-4", "--levels", "2"])
    assert code == 0
    d = json.loads((out / "tree.json").read_text())
    for key in ("height_m", "dbh_m", "volume_m3", "mass_kg", "sweep_cm_per_m", "branches"):
        assert key in d
    assert 2.0 <= d["sweep_cm_per_m"] <= 4.0
    for key in ("position_m", "azimuth_rad", "insertion_angle_rad", "diameter_m"):
        assert key in d["branches"][0]
    obj = (out / "tree.obj").read_text().splitlines()
    n_v = sum(line.startswith("v ") for line in obj)
    faces = np.array([[int(x) for x in line.split()[1:]] for line in obj
                      if line.startswith("f ")])
    assert faces.min() >= 1 and faces.max() <= n_v
    assert (out / "tree.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_command_reports_unknown_species(capsys):
    code = main(["tree", "--species", "oka", "--seed", "1", "--out", "/tmp/never"])
    assert code == 2  # bad input
    assert "did you mean 'oak'" in capsys.readouterr().err


def test_ply_export(tmp_path):
    tree = generate_tree("oak", 1, levels=1)
    path = tree.write_mesh(tmp_path / "t.ply")
    head = path.read_text().splitlines()
    n_v = int(next(x for x in head if x.startswith("element vertex")).split()[-1])
    assert n_v > 0 and head[0] == "ply"
    with pytest.raises(ValueError, match="obj or .ply"):
        tree.write_mesh(tmp_path / "t.stl")
