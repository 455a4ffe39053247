"""The design-problem schema: all problems reported together, with closest names."""

import pytest
import yaml

from headopt.opt import DesignProblemError, available_design_problems, load_design_problem
from headopt.opt.problem import problem_from_dict


def _doc(name):
    with open(load_design_problem(name).source) as fh:
        return yaml.safe_load(fh)


def _quadratic_doc():
    return _doc("constrained_quadratic")


def test_shipped_problems_load():
    names = available_design_problems()
    assert {"harvester_head", "constrained_quadratic", "cylinder_can"} <= set(names)
    p = load_design_problem("harvester_head")
    assert p.variables["roller_diameter"].reference == pytest.approx(0.35)
    assert p.variables["rows"].integer and p.variables["rows"].choices()[0] == 24
    # constraint bounds taken from parameter sets ($name)
    assert p.constraints["spike_strength"].upper == pytest.approx(500e6)
    assert p.constraints["stud_mark_depth"].upper == pytest.approx(0.009)
    assert len(p.integer_combinations()) == 10


def test_every_problem_reported_at_once():
    doc = _quadratic_doc()
    doc["variables"]["x1"]["lowr"] = 0  # misspelt key
    doc["variables"]["x2"] = {"lower": 5, "upper": 1, "reference": 3}  # reversed bounds
    doc["constraints"]["g1"]["output"] = "g11"  # unknown output
    doc["objectives"]["objective"]["sense"] = "maximise"  # misspelt sense
    doc["constraints"]["g2"]["upper"] = "$no_such_parameter"
    with pytest.raises(DesignProblemError) as err:
        problem_from_dict(doc, "test.yaml")
    msg = str(err.value)
    assert "5 problem(s)" in msg or msg.count("test.yaml") >= 5
    assert "'lowr'" in msg and "'lower'" in msg
    assert "lower (5.0) must be below upper (1.0)" in msg
    assert "'g11'" in msg and "did you mean 'g1'" in msg
    assert "did you mean 'maximize'" in msg
    assert "no_such_parameter" in msg


def test_units_checked_and_converted():
    doc = _doc("cylinder_can")
    doc["variables"]["radius"]["upper"] = "50 kg"
    with pytest.raises(DesignProblemError, match="radius.upper"):
        problem_from_dict(doc, "can.yaml")
    p = load_design_problem("cylinder_can")
    assert p.variables["radius"].lower == pytest.approx(0.01)
    assert p.parameters["volume"] == pytest.approx(1e-3)


def test_unknown_problem_and_model_named():
    with pytest.raises(DesignProblemError, match="did you mean 'harvester_head'"):
        load_design_problem("harvester_haed")
    doc = _quadratic_doc()
    doc["model"] = "constrained_quadratc"
    with pytest.raises(DesignProblemError, match="did you mean 'constrained_quadratic'"):
        problem_from_dict(doc)
