"""The reduced model reproduces its stored runs (``data/reduced_runs.json``).

A regression fixture, not a reference: it holds what the reduced model gave for the
planar fixture's cases, the hydraulic drive and a bucked as-harvested oak when it was
written (``data/make_reduced_fixture.py``), so that a change meant to change no number
(a refactor, a speed-up) is shown to change none. Compared as the planar fixture is.
"""

import importlib.util
import json
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parent / "data"


def _module():
    spec = importlib.util.spec_from_file_location("make_reduced_fixture",
                                                  DATA / "make_reduced_fixture.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


FIX = _module()
STORED = json.loads((DATA / "reduced_runs.json").read_text())["runs"]


@pytest.fixture(scope="module")
def current():
    return {name: FIX.record(run()) for name, run in FIX.cases().items()}


def test_every_case_is_stored():
    assert sorted(STORED) == sorted(FIX.cases())
    assert len(STORED) >= 9


@pytest.mark.parametrize("name", sorted(STORED))
def test_the_reduced_model_reproduces_its_stored_runs(name, current):
    assert FIX.PLANAR.differences(STORED[name], current[name]) == []


def test_the_comparison_sees_a_changed_number():
    ref = STORED["stall"]
    changed = json.loads(json.dumps(ref))
    changed["kpis"]["peak_power_kW"] *= 1 + 1e-6
    assert FIX.PLANAR.differences(ref, changed) == ["kpi peak_power_kW"]
