"""What makes the planar model's step cheap at its default 0.25 ms, and that it costs nothing.

With the grip law no Chipmunk shape collides with the trunk's outline, so its segments are
not made; the compiled loop's arrays enter it as views without a reference count; and
Chipmunk's solver, which then holds only pivots and motors, runs fewer iterations at the
fine step. The first two change no number (``tests/unit/sim/data/compare_runs.py``); the
third is checked here against the solver's 10 iterations.
"""

from __future__ import annotations

import numpy as np
import pytest
from pymunk._chipmunk import ffi, lib

from headopt.sim import Settings, simulate
from headopt.sim.core.scene import build_scene
from headopt.sim.planar.space import (
    FINE_STEP,
    FINE_STEP_ITERATIONS,
    SOLVER_ITERATIONS,
    build_space,
    solver_iterations,
)
from headopt.sim.planar.step_loop import _unowned
from headopt.trees import paper_standard_trunk

_PARAMS = {"stress_perpendicular": 22.14e6, "stress_parallel": 24.14e6,
           "cutting_coefficient_x": 7.76e6, "cutting_coefficient_z": 182.09e6,
           "cutting_coefficient_edge": 85.27e3}


def _in_space(built) -> int:
    """Outline segments in the space (Chipmunk's own count, not pymunk's registry)."""
    space = built["space"]._space
    seg = built["window"].seg
    return sum(bool(lib.cpSpaceContainsShape(space, ffi.cast("cpShape *", int(p))))
               for p in seg.ravel() if p)


def test_the_grip_laws_outline_is_not_in_chipmunks_space(head, two_branch_trunk):
    scene = build_scene(head, two_branch_trunk, feed_speed=4.0, drive="ideal",
                        params=_PARAMS, end_margin=0.3)
    rigid = build_space(scene, Settings(), grip=False)
    soft = build_space(scene, Settings(), grip=True)
    win = soft["window"]
    assert _in_space(rigid) > 40  # the rigid contacts' window: ~2 m of 5 cm pairs
    assert not soft["window"].seg.any() and _in_space(soft) == 0
    assert win.update(0.0, 6.0) is False and win.state["lo"] == win.state["hi"] == 0
    # the loop still reads the outline's grid from the window
    assert win.state["h"] == pytest.approx(rigid["window"].state["h"])


@pytest.mark.parametrize(("dt", "grip", "want"), [
    (2e-3, True, SOLVER_ITERATIONS), (1e-3, True, SOLVER_ITERATIONS),
    (5e-4, True, SOLVER_ITERATIONS), (FINE_STEP, True, FINE_STEP_ITERATIONS),
    (6.25e-5, True, FINE_STEP_ITERATIONS), (FINE_STEP, False, SOLVER_ITERATIONS)])
def test_solver_iterations_by_step_and_contact(dt, grip, want):
    assert solver_iterations(Settings(dt=dt), grip) == want
    assert solver_iterations(Settings(dt=dt, iterations=7), grip) == 7


def test_solver_iterations_must_be_positive():
    with pytest.raises(ValueError, match="iterations must be >= 1"):
        Settings(iterations=0)


def test_an_unowned_view_is_the_arrays_memory():
    a = np.arange(12.0).reshape(3, 4)
    v = _unowned(a)
    v[1, 2] = -5.0
    assert a[1, 2] == -5.0 and v.shape == a.shape and np.array_equal(v, a)
    with pytest.raises(ValueError, match="C-contiguous"):
        _unowned(a[:, ::2])


@pytest.mark.parametrize("drive", ["ideal", "torque_limited", "hydraulic"])
def test_fewer_iterations_at_the_fine_step_keep_the_kpis(head, drive):
    """The paper's standard trunk at 0.25 ms: 4 iterations against 10, within 1 %."""
    trunk = paper_standard_trunk()
    runs = [simulate(head, trunk, feed_speed=4.0, drive=drive, fidelity="planar",
                     settings=Settings(dt=FINE_STEP, iterations=it))
            for it in (None, SOLVER_ITERATIONS)]
    fine, full = runs
    assert fine.ok and full.ok
    for k in ("stalls", "cannot_process", "first_attack_stall", "branches_uncut"):
        assert fine.kpis[k] == full.kpis[k], k
    for k in ("energy_per_metre_kJ_m", "time_per_metre_s_m", "mean_power_kW",
              "peak_roller_torque_Nm", "peak_power_kW"):
        assert fine.kpis[k] == pytest.approx(full.kpis[k], rel=0.01), k
