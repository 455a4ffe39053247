"""The c_adh map (report layer over headopt.laws.feeding) and ``headopt cadh-map``.

Kept beside the feeding tests: it exercises the shipped spike and roller parameter sets
through the batch route and checks the written figure and table.
"""

import numpy as np
import pandas as pd
import pytest

from headopt.cli import main
from headopt.laws import feeding as f
from headopt.params import UnknownNameError, load_parameter_set
from headopt.report.cadh_map import cadh_table, plot_cadh_map


def test_parameter_sets_build_valid_rollers():
    spikes = load_parameter_set("spikes")
    rollers = load_parameter_set("rollers")
    for rname in ("kesla_350", "r250", "r150"):
        for sname in ("s16x14", "s20x14", "s22x14"):
            r = f.RollerGeometry.from_params(rollers.group(rname), spikes.group(sname))
            assert r.spikes_per_row_odd % 2 == 1  # the reference spike exists
            assert 24 <= r.rows <= 48 and r.rows % 2 == 0  # paper Table 1, staggered
    assert rollers.group("kesla_350")["diameter"] == pytest.approx(0.35)
    assert spikes.group("s22x14")["diameter"] == pytest.approx(0.022)
    assert spikes.citation_of("s22x14.front_cut_angle").startswith("headopt assumption")
    assert set(rollers.extra["default_spike"].values()) <= {"s16x14", "s20x14", "s22x14"}


def test_table_matches_single_design_route():
    table = cadh_table(12e3, [0.15, 0.3, 0.55], rollers=("kesla_350",), spikes=("s20x14",))
    assert len(table) == 6 and np.all(np.isfinite(table["c_adh"]))
    ref = load_parameter_set("paper_reference")
    r = f.RollerGeometry.from_params(load_parameter_set("rollers").group("kesla_350"),
                                     load_parameter_set("spikes").group("s20x14"))
    for _, row in table.iterrows():
        c = f.adhesion_coefficient(12e3, row["trunk_diameter_m"], r,
                                   ref["stress_perpendicular"], ref["stress_parallel"],
                                   on_overload="saturate", model=row["model"])
        assert row["c_adh"] == pytest.approx(c, rel=1e-8)


def test_unknown_names_fail_with_closest():
    with pytest.raises(UnknownNameError, match="kesla_350"):
        cadh_table(rollers=("kesla350",))
    with pytest.raises(UnknownNameError, match="s22x14"):
        cadh_table(spikes=("s22x15",))
    with pytest.raises(ValueError, match="clamp_force"):
        cadh_table(-1.0)


def test_command_writes_png_and_csv(tmp_path, capsys):
    assert main(["cadh-map", "--out", str(tmp_path), "--clamp-force", "15 kN"]) == 0
    png = tmp_path / "cadh_map.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    table = pd.read_csv(tmp_path / "cadh_map.csv")
    assert len(table) == 2 * 3 * 3 * 51
    assert set(table["spike_type"]) == {"s16x14", "s20x14", "s22x14"}
    assert set(table["model"]) == {"paper", "sections"}
    assert np.all(table["clamp_force_N"] == 15e3)
    assert np.all(np.isfinite(table["c_adh"])) and np.all(table["c_adh"] > 0)
    assert "cadh_map.png" in capsys.readouterr().out


def test_command_rejects_bad_force(tmp_path, capsys):
    assert main(["cadh-map", "--out", str(tmp_path), "--clamp-force", "15 kg"]) == 2
    assert "--clamp-force" in capsys.readouterr().err


def test_plot_returns_paths(tmp_path):
    paths = plot_cadh_map(tmp_path / "sub", 10e3, [0.2, 0.4], rollers=("r150",),
                          spikes=("s16x14", "s22x14"), models=("paper",))
    assert paths["png"].exists() and paths["csv"].exists()
    assert set(pd.read_csv(paths["csv"])["model"]) == {"paper"}
