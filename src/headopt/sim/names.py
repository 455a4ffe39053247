"""The simulator's names: its KPIs, drives, fidelities, contact models and event columns.

The one definition of each; every layer that lists a simulator name imports it from here.
This module imports nothing, so reading a name costs no simulator import (no pymunk, no
numba): the study validator, the UQ and optimisation layers and the command line's start-up
path read these names without loading a model.
"""

from __future__ import annotations

__all__ = ["KPI_NAMES", "HYDRAULIC_KPI_NAMES", "STUB_KPI_NAMES", "EVENT_COLUMNS",
           "ROLLER_CONTACTS", "DRIVES", "FIDELITIES", "OUTCOME_KPI_NAMES", "TIME_KPI_NAMES",
           "STALL_OUTCOMES", "OUTCOME_KPI", "OUTCOME_LABEL", "DEFAULT_DT",
           "REDUCED_RUNS_PER_TASK"]

#: Each model's default time step [s] (``Settings.dt`` None, ``simulate(dt=None)``): the
#: step from which each KPI and each stem's stall outcome is converged on the as-harvested
#: oaks of the reference population (docs/simulator.md, "Convergence on populations"). The
#: planar model's outcomes at 1 ms differ from those at 0.5 and 0.25 ms; the reduced model's
#: agree from 1 ms but for one near-tangency of a re-attack (stem 33, hydraulic drive: its
#: third attack comes to rest 0.2 mm short of a log mark at 0.5 ms and below, at it at 1 ms).
DEFAULT_DT = {"planar": 2.5e-4, "reduced": 1e-3}

#: A stem's stall outcome and the operator's re-attacks (0/1 flags, counts, seconds):
#: ``first_attack_stall`` 1 if any attack stalled (the first attack failed somewhere on the stem: at
#: a branch, or where the rollers could not move it); ``cannot_process`` 1 if the head did not feed
#: the stem to its end (a stall its re-attacks did not clear, or a feed out of time); ``attempts``
#: the new attacks after stalls; ``reattack_time_s`` the time lost to them (each stall's window,
#: back-off and feed back to where it stalled; the regain is read from the output samples, so it
#: resolves one output period, the only KPI that does).
OUTCOME_KPI_NAMES = ("first_attack_stall", "cannot_process", "attempts", "reattack_time_s")

#: Processing time: ``cross_cuts`` the saw's cross-cuts of a bucked stem,
#: ``processing_time_s`` the delimbing time plus their saw time (the head's
#: ``processing.cross_cut_time`` each), ``time_per_metre_s_m`` that over the length fed.
TIME_KPI_NAMES = ("cross_cuts", "processing_time_s", "time_per_metre_s_m")

#: The KPIs taken per metre fed. A run that fed the stem less than :data:`UNFED_LENGTH`
#: leaves them undefined (NaN): a stem the rollers cannot move has no energy or time per
#: metre (dividing by the few micrometres its springs give made them ~1e11); it counts
#: in the stall and cannot-process shares, and the statistics of these KPIs are over the
#: stems that define them, saying how many did not.
PER_METRE_KPI_NAMES = ("energy_per_metre_kJ_m", "time_per_metre_s_m")

#: A run that fed the stem less than this has not fed it [m] (one centimetre: the
#: grip's spring travel and the trunk's settling stay well below it; a stem that moves
#: at all at full command moves metres).
UNFED_LENGTH = 0.01

#: The KPIs of every run, whatever the drive. The peaks are taken from the per-step
#: values: ``peak_roller_torque_Nm`` (the largest torque of a roller) and ``peak_power_kW``
#: (the largest total motor power of the rollers) while a knife is in a branch after the
#: start-up; ``startup_peak_*`` the same over the start-up from rest (the speed ramp until
#: the trunk has reached the feed speed). ``slip_fraction``: the share of the steps in
#: which a roller slips.
KPI_NAMES = ("delimbing_time_s", "mean_speed_m_s", "peak_power_kW", "mean_power_kW",
             "peak_roller_torque_Nm", "energy_per_metre_kJ_m", "stalls", "slip_fraction",
             "branches_uncut", "startup_peak_power_kW", "startup_peak_roller_torque_Nm"
             ) + OUTCOME_KPI_NAMES + TIME_KPI_NAMES

#: The stall outcomes a study's UQ, optimisation, robust design and verification may use
#: as "the stem stalls": the first attack failed, or the head cannot process the stem.
STALL_OUTCOMES = ("first_attack", "cannot_process")

#: The per-stem 0/1 KPI of each stall outcome.
OUTCOME_KPI = {"first_attack": "first_attack_stall", "cannot_process": "cannot_process"}

#: How a report names each stall outcome's share ("the cannot-process share").
OUTCOME_LABEL = {"first_attack": "first-attack stall", "cannot_process": "cannot-process"}

#: KPIs of the hydraulic drive (only in the KPIs of a run with ``drive="hydraulic"``):
#: peak pressure across a roller motor [MPa], peak (while a knife is in a branch), mean
#: and start-up peak hydraulic input power of all roller circuits (valve side, p·Q) [kW].
HYDRAULIC_KPI_NAMES = ("peak_pressure_MPa", "peak_hydraulic_power_kW",
                       "mean_hydraulic_power_kW", "startup_peak_hydraulic_power_kW")

#: KPIs of the planar model (only in the KPIs of a planar run, whose knives lift off the
#: stem; the reduced model's cut every branch on the stem): the longest and the mean stub
#: the branches cut through keep [m], a stub the knife edge's lift off the stem surface as
#: it cut through (0 on the stem; 0 when no branch is cut). Each cut branch's stub is in
#: the run's ``meta["stubs"]``.
STUB_KPI_NAMES = ("stub_length_max_m", "stub_length_mean_m")

#: Reduced-model runs one worker task of a study runs side by side
#: (:func:`headopt.sim.batch.simulate_many`; ~0.3 s of work, stored as the task ends, so an
#: interrupt loses little).
REDUCED_RUNS_PER_TASK = 8

#: The columns of a run's event table.
EVENT_COLUMNS = ("kind", "subject", "branch", "start_s", "end_s", "peak_force_N",
                 "energy_J", "detail")

#: The planar model's roller and knife-edge contact models (``Settings.roller_contact``):
#: "grip", the gripping law's compliant force-penetration contact with a stick-slip
#: traction and the knife edges' crushing compliance (:mod:`headopt.sim.core.grip`; the
#: default); "rigid", Chipmunk's rigid collision with friction c_adh, whose peaks under the
#: ideal drive scale as impulse / dt (kept to reproduce earlier runs).
ROLLER_CONTACTS = ("grip", "rigid")

#: The roller drives: ideal speed control, a torque-limited motor, a hydraulic circuit.
DRIVES = ("torque_limited", "ideal", "hydraulic")

#: The simulator's two models: the planar multibody model and the reduced model.
FIDELITIES = ("planar", "reduced")
