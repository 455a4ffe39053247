"""The paper's figures are data: read once, in SI, each with its citation."""

import pytest

from headopt.errors import UnknownNameError
from headopt.report.paper_figures import paper_figure, paper_figures
from headopt.report.simulation import PAPER_FIG17


def test_the_papers_figures_in_si_with_citations():
    figs = paper_figures()
    assert figs["peak_power_kW"].value == 130e3  # W
    assert figs["peak_power_kW"].in_kpi_unit() == 130.0  # kW, as the KPI name says
    assert figs["mean_power_kW"].value == 41e3
    assert figs["peak_roller_torque_Nm"].relation == ">"
    assert figs["peak_roller_torque_Nm"].value == 5000.0
    assert figs["motor_limit_Nm"].value == 2500.0
    assert (figs["installed_power_kW"].low, figs["installed_power_kW"].value) == (75e3, 100e3)
    for fig in figs.values():
        assert "§4.2" in fig.citation and fig.text


def test_the_report_reads_them_from_the_data_file():
    for key, (relation, value, text) in PAPER_FIG17.items():
        fig = paper_figure(key)
        assert (relation, value, text) == (fig.relation, fig.in_kpi_unit(), fig.text)


def test_an_unknown_figure_names_the_closest(tmp_path):
    with pytest.raises(UnknownNameError, match="did you mean 'peak_power_kW'"):
        paper_figure("peak_powr_kW")
    bad = tmp_path / "f.yaml"
    bad.write_text("citations: {a: x}\nfigures:\n  k: {relation: '~', value: 1 kW, "
                   "unit: W, text: t, citation: b}\n")
    with pytest.raises(UnknownNameError, match="citation"):
        paper_figures(bad)
