"""Simulation settings, results and the KPI definitions shared by both fidelity levels."""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

try:  # pandas >= 3: a frame straight from its column blocks (public: pandas.api.internals)
    from pandas.api.internals import create_dataframe_from_blocks
except ImportError:  # pandas 2: the DataFrame constructor
    create_dataframe_from_blocks = None

from headopt.params import UnknownNameError
from headopt.sim.lazy import MadeOnRead, Pending
from headopt.sim.names import (
    DEFAULT_DT,
    EVENT_COLUMNS,
    KPI_NAMES,
    ROLLER_CONTACTS,
    STUB_KPI_NAMES,
    UNFED_LENGTH,
)

__all__ = ["StallPolicy", "NO_REATTACK", "Settings", "SimulationResult", "RunPeaks",
           "run_kpis", "failed_result", "hydraulic_kpis", "outcome_kpis", "stub_kpis",
           "CONTACT_CONSTANTS"]

#: The :class:`Settings` fields that are contact constants without a published value
#: (name -> what it is, with its unit): the ones a sensitivity study varies.
CONTACT_CONSTANTS: dict[str, str] = {
    "drum_stiffness_factor": "drum stiffness beyond the spike height, x the spikes' [-]",
    "normal_damping_ratio": "rollers' normal contact damping ratio [-]",
    "tangential_damping_ratio": "rollers' stick-spring damping ratio [-]",
    "stick_displacement": "rollers' stick travel to the traction limit [m]",
    "edge_damping_ratio": "knife edges' contact damping ratio [-]",
    "edge_friction_speed": "knife friction's regularisation speed [m/s]",
    "stop_stiffness": "arms' end stops' stiffness at the arm's tip [N/m]",
    "stop_damping_ratio": "arms' end stops' damping ratio [-]",
}


@dataclass(frozen=True)
class StallPolicy:
    """Operator policy on stall: feed back a distance and attack again.

    Attributes
    ----------
    back_distance : float
        Distance fed backwards before a new attack [m].
    max_attempts : int
        Number of new attacks allowed before the run is given up.
    back_speed_fraction : float
        Reverse speed as a fraction of the feed speed [-].
    """

    back_distance: float = 0.3
    max_attempts: int = 2
    back_speed_fraction: float = 0.5

    def __post_init__(self) -> None:
        if not self.back_distance > 0:
            raise ValueError(f"StallPolicy.back_distance must be > 0 m, got "
                             f"{self.back_distance!r}")
        if int(self.max_attempts) != self.max_attempts or self.max_attempts < 0:
            raise ValueError(f"StallPolicy.max_attempts must be a whole number >= 0, got "
                             f"{self.max_attempts!r}")
        if not 0 < self.back_speed_fraction <= 1:
            raise ValueError("StallPolicy.back_speed_fraction must lie in (0, 1], got "
                             f"{self.back_speed_fraction!r}")

    @classmethod
    def of_head(cls, head: Any) -> StallPolicy:
        """The re-attack of a head's ``processing`` block (:data:`NO_REATTACK` without one)."""
        proc = getattr(head, "processing", None)
        if proc is None:
            return NO_REATTACK
        return cls(back_distance=float(proc.reattack_back_distance),
                   max_attempts=int(proc.reattack_attempts),
                   back_speed_fraction=float(proc.reattack_back_speed_fraction))


#: No re-attack: the first stall ends the run.
NO_REATTACK = StallPolicy(max_attempts=0)


@dataclass(frozen=True)
class Settings:
    """Numerical and detection settings (defaults are the documented criteria).

    Attributes
    ----------
    dt : float or None
        Fixed time step [s]; None (default): the model's own
        (:data:`headopt.sim.names.DEFAULT_DT`: planar 0.25 ms, reduced 1 ms), set by
        :meth:`for_model` (``simulate`` calls it).
    sample_rate : float
        Rate of the output time series [Hz]; must divide 1/dt.
    ramp_time : float
        Time for the speed command to ramp from 0 to the feed speed [s].
    max_time : float or None
        Time limit [s]; None: 3 × (length / feed speed) + 5 s.
    iterations : int or None
        Chipmunk solver iterations per step; None (default): the planar model's own
        (:func:`headopt.sim.planar.space.solver_iterations`: 10, and 4 with the grip
        law, whose solver holds only the joints and the motors, at steps up to the
        default 0.25 ms).
    stall_speed_fraction : float
        Stall: over the last ``stall_time`` the trunk advanced less than this fraction
        of what the feed speed would give, with a knife in a branch (net progress, so
        a trunk chattering on a branch is stalled too) [-].
    stall_time : float
        Window of the stall test [s].
    slip_speed_fraction : float
        Slip: roller surface speed minus trunk speed at the contact above this fraction
        of the feed speed (the required feed force exceeded c_adh × clamp force) [-].
    slip_speed_floor : float
        ... and above this absolute speed [m/s].
    lock_time : float
        Over-centre locking: the moment about the arm's pivot of the tangential load on
        its contact (knife friction and cutting force, or roller traction) is closing,
        and has driven the arm's normal force above ``lock_factor`` times the clamp its
        cylinder alone gives at that pose, for this long, with the arm off its opening
        stop (planar model) [s].
    lock_factor : float
        See ``lock_time`` [-].
    slip_release_time : float
        A slip episode ends after this long without slip [s].
    feed_length : float or None
        Distance to feed [m]; None: until the upper knives pass the last branch.
    compiled_reduced : bool
        Reduced model: run the step loop compiled with numba (False: the same source in
        the Python interpreter, slow; an independent execution route for checks).
    bite_contact_gap : float
        Biting is tested when a knife edge is within this gap of the stem [m].
    bite_lookahead : float
        Distance ahead of the edge over which the stem slope is measured [m].
    max_penetration : float
        Numerical health: roller or edge penetration into the stem beyond this fails [m].
    max_trunk_angle : float
        Numerical health: trunk rotation beyond this fails [rad].
    outline_step : float
        Length of the trunk outline segments [m].
    end_margin : float
        Delimbing ends when the upper knives pass the last branch by this distance [m].
    roller_contact : {"grip", "rigid"}
        Planar model only: the rollers' and knife edges' contact (:data:`ROLLER_CONTACTS`).
        "grip" (default): the gripping law's compliant contact, converged in dt;
        "rigid": Chipmunk's rigid collision, the former default. The reduced model
        ignores it (its grip is always the law's stick spring).
    bucking : bool
        Feed a harvested stem that carries a log length (``TrunkProfile.meta
        ["log_length_m"]``, from its harvest rule) log by log, stopping and starting
        again from rest at each cross-cut (:mod:`headopt.sim.bucking`); False feeds it in
        one pass. Ignored when ``feed_length`` is given.

    The contact constants below have no published value (headopt assumptions, each
    chosen where the KPIs converge in dt; docs/simulator.md tabulates them and the
    reference study shows each KPI's change for ±50 % of each,
    :data:`CONTACT_CONSTANTS`):

    drum_stiffness_factor : float
        Beyond the spike height the drum bears: the grip curve's slope there as a
        multiple of the spike curve's greatest slope (the wood under the drum crushes as
        under the spikes' full section; 4x made the ideal drive's peak torque move 14 %
        between dt = 1 and 0.25 ms on the benchmark trunk, 1x 0.6 %) [-].
    normal_damping_ratio : float
        Damping ratio of the rollers' normal contact on its local stiffness (wood crushing
        under spikes is strongly dissipative; 0.7 against 0.3 moved the ideal drive's peak
        power by 1.5 % instead of 4.4 % between dt = 1 and 0.25 ms) [-].
    tangential_damping_ratio : float
        Damping ratio of the rollers' stick spring [-].
    stick_displacement : float
        Elastic travel at which the stick spring reaches the nominal traction limit (of
        the order of a spike's bending plus the wood's crushing ahead of it) [m].
    edge_damping_ratio : float
        Damping ratio of the knife edges' contact on its stiffness and the tip's mass
        (crushing is dissipative, as under the spikes) [-].
    edge_friction_speed : float
        Sliding speed over which the knives' Coulomb friction ramps from 0 to μN (a
        regularisation, below the slip tolerance of 0.05 m/s) [m/s].
    stop_stiffness : float
        Planar model, grip law: an arm's rotation stops are compliant, a one-sided
        spring of this stiffness at the arm's tip (k·L² about the pivot), of the order of
        the clamp cylinder's oil column seen at the tip. A rigid stop stops the arm in
        one step, and the speed-held roller on it with it: the ideal drive's torque was
        J·Δω/dt there (6.1 / 12.6 / 22.0 kN·m at 0.5 / 0.25 / 0.125 ms on as-harvested
        oak 33 of the reference population) [N/m].
    stop_damping_ratio : float
        Damping ratio of the stops on the arm's inertia about its pivot [-].
    """

    dt: float | None = None
    sample_rate: float = 100.0
    ramp_time: float = 0.25
    max_time: float | None = None
    iterations: int | None = None
    stall_speed_fraction: float = 0.1
    stall_time: float = 0.3
    slip_speed_fraction: float = 0.05
    slip_speed_floor: float = 0.05
    lock_time: float = 0.02
    lock_factor: float = 3.0
    slip_release_time: float = 0.02
    feed_length: float | None = None
    compiled_reduced: bool = True
    bite_contact_gap: float = 0.003
    bite_lookahead: float = 0.02
    max_penetration: float = 0.03
    max_trunk_angle: float = 0.6
    outline_step: float = 0.05
    end_margin: float = 0.1
    roller_contact: str = "grip"
    bucking: bool = True
    drum_stiffness_factor: float = 1.0
    normal_damping_ratio: float = 0.7
    tangential_damping_ratio: float = 0.5
    stick_displacement: float = 2e-3
    edge_damping_ratio: float = 0.7
    edge_friction_speed: float = 0.02
    stop_stiffness: float = 1e7
    stop_damping_ratio: float = 0.7

    def __post_init__(self) -> None:
        if self.roller_contact not in ROLLER_CONTACTS:
            raise UnknownNameError("Settings.roller_contact", self.roller_contact,
                                   ROLLER_CONTACTS)
        problems = []
        if self.dt is not None and not (self.dt > 0 and self.dt <= 0.01):
            problems.append(f"dt must lie in (0, 0.01] s, got {self.dt!r}")
        if self.iterations is not None and not self.iterations >= 1:
            problems.append(f"iterations must be >= 1, got {self.iterations!r}")
        if self.sample_rate <= 0:
            problems.append(f"sample_rate must be > 0 Hz, got {self.sample_rate!r}")
        elif self.dt is not None:
            ratio = 1.0 / (self.dt * self.sample_rate) if self.dt > 0 else 0
            if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
                problems.append(f"sample_rate {self.sample_rate} Hz must divide 1/dt = "
                                f"{1 / self.dt:g} Hz")
        for name in CONTACT_CONSTANTS:
            if not getattr(self, name) > 0:
                problems.append(f"{name} must be > 0, got {getattr(self, name)!r}")
        if problems:
            raise ValueError("Settings: " + "; ".join(problems))

    @property
    def contact_constants(self) -> dict[str, float]:
        """The uncited contact constants by name (:data:`CONTACT_CONSTANTS`)."""
        return {name: float(getattr(self, name)) for name in CONTACT_CONSTANTS}

    def for_model(self, fidelity: str) -> Settings:
        """These settings with the model's default step where ``dt`` is None."""
        if self.dt is not None:
            return self
        if fidelity not in DEFAULT_DT:
            raise UnknownNameError("fidelity", fidelity, list(DEFAULT_DT))
        return dataclasses.replace(self, dt=DEFAULT_DT[fidelity])

    @property
    def steps_per_sample(self) -> int:
        """Number of time steps between two samples."""
        if self.dt is None:
            raise ValueError("Settings.dt is None (the model's default): take "
                             "Settings.for_model(fidelity) first")
        return int(round(1.0 / (self.dt * self.sample_rate)))


@dataclass
class SimulationResult:
    """Outcome of one simulation.

    Attributes
    ----------
    ok : bool
        False if the run failed numerically (see ``failure_reason``).
    failure_reason : str or None
    kpis : dict
        The KPIs named in :data:`KPI_NAMES`.
    timeseries : pandas.DataFrame
        Samples at a fixed rate (``time_s`` first).
    events : pandas.DataFrame
        Columns :data:`EVENT_COLUMNS`.
    energy : dict
        Energy books of the run [J] (motor, cylinders, cutting, losses, kinetic change,
        residual).
    meta : dict
        Inputs and settings (head, trunk, feed speed, drive, fidelity, dt ...).
    geometry : dict
        What the animation needs (outline and arm geometry).
    """

    ok: bool
    failure_reason: str | None
    kpis: dict[str, float]
    timeseries: pd.DataFrame
    events: pd.DataFrame
    energy: dict[str, float] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    geometry: dict[str, Any] = field(default_factory=dict)

    def __getstate__(self) -> dict[str, Any]:
        """The fields with every table made (a deferred one is made here)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


class _Deferred(Pending):
    """A result's table not made yet: what it is made of, and how (``make(source)``)."""

    __slots__ = ("source", "make")

    def __init__(self, source: Any, make: Any) -> None:
        self.source, self.make = source, make

    def made(self, name: str) -> Any:
        """The table, made of its source."""
        return self.make(self.source)


# each table as given, or made on its first read from what a run gave in its place
SimulationResult.timeseries = MadeOnRead("timeseries")  # type: ignore[assignment]
SimulationResult.events = MadeOnRead("events")  # type: ignore[assignment]


def deferred(source: Any, make: Any) -> Any:
    """A table for :class:`SimulationResult` made on its first read, as ``make(source)``.

    A run whose tables may never be read (a log of a bucked stem, which the join reads
    as its sources: :func:`table_source`) gives them so; reading one makes it once.
    """
    return _Deferred(source, make)


def table_source(result: SimulationResult, name: str) -> Any:
    """What ``result``'s table ``name`` is to be made of, while it is not made (else None)."""
    value = result.__dict__.get(name)
    return value.source if type(value) is _Deferred else None


class SeriesBlocks(NamedTuple):
    """A time series as its two blocks: the float columns and the flags (bool)."""

    columns: pd.Index
    floats: np.ndarray  #: the float columns, one row each [columns, samples]
    float_places: np.ndarray  #: their positions among ``columns`` (increasing)
    flags: np.ndarray  #: the flag columns, one row each (bool) [columns, samples]
    flag_places: np.ndarray  #: their positions (increasing)


def series_frame(blocks: SeriesBlocks) -> pd.DataFrame:
    """The frame of a :class:`SeriesBlocks` (its blocks as they are, where pandas allows)."""
    n = blocks.floats.shape[1]
    if create_dataframe_from_blocks is not None:
        return create_dataframe_from_blocks(
            [(blocks.floats, blocks.float_places), (blocks.flags, blocks.flag_places)],
            index=pd.RangeIndex(n), columns=blocks.columns)
    values = np.zeros((n, len(blocks.columns)))
    values[:, blocks.float_places] = blocks.floats.T
    df = pd.DataFrame(values, columns=blocks.columns)
    for row, place in enumerate(blocks.flag_places.tolist()):
        df.isetitem(place, blocks.flags[row])
    return df


class RunPeaks(NamedTuple):
    """The run's peaks from its per-step values (0 where no step counts).

    ``torque``: the largest roller torque magnitude [N·m]; ``power``: the largest total
    motor power of the rollers [W]; ``hydraulic_power``: the largest input power of the
    roller circuits [W] (hydraulic drive); each over the steps in which a knife is in a
    branch after the start-up, and as ``startup_*`` over the start-up from rest (the
    speed ramp, until the trunk has reached the feed speed:
    :data:`headopt.sim.core.control.STARTUP_SPEED_FRACTION`), whatever it meets.
    """

    torque: float = 0.0
    power: float = 0.0
    hydraulic_power: float = 0.0
    startup_torque: float = 0.0
    startup_power: float = 0.0
    startup_hydraulic_power: float = 0.0


def stub_kpis(stubs: list[float]) -> dict[str, float]:
    """The stub KPIs (:data:`~headopt.sim.names.STUB_KPI_NAMES`) of the branches cut [m].

    ``stubs``: the stub each cut branch left (0 where the knife cut on the stem); the
    longest and the mean, 0 when no branch was cut.
    """
    longest = max(stubs) if stubs else 0.0
    mean = sum(stubs) / len(stubs) if stubs else 0.0
    return dict(zip(STUB_KPI_NAMES, (float(longest), float(mean)), strict=True))


def run_kpis(*, motor_work: float, duration: float, distance: float, peaks: RunPeaks,
             slip_fraction: float, stalls: int, n_branches: int, n_cut: int
             ) -> dict[str, float]:
    """The KPIs of a run (:data:`KPI_NAMES`) from its books and per-step values.

    The one definition of the KPIs, for both models and for a run joined from logs
    (:mod:`headopt.sim.bucking`). Nothing in them is read from the output samples, so
    they do not depend on the output rate.

    Parameters
    ----------
    motor_work : float
        Work of the roller motors [J].
    duration : float
        Delimbing time (start of feed to end of run) [s].
    distance : float
        Distance fed [m]; below :data:`~headopt.sim.names.UNFED_LENGTH` the per-metre
        KPIs are undefined (NaN).
    peaks : RunPeaks
        The per-step peaks (fields ``torque``, ``power``, ``startup_torque``,
        ``startup_power`` [N·m, W]): the
        largest roller torque and total motor power while a knife is in a branch after
        the start-up, and over the start-up from rest.
    slip_fraction : float
        Share of the steps in which a roller slips [-].
    stalls : int
        Stall events.
    n_branches, n_cut : int
        Branches of the trunk and branches severed.

    Returns
    -------
    dict
        KPI name → value (:data:`KPI_NAMES`): ``peak_roller_torque_Nm`` and
        ``peak_power_kW`` are the branch-contact peaks, ``startup_peak_*`` the start-up's.
    """
    fed = distance >= UNFED_LENGTH  # else the per-metre KPIs are undefined
    dur = max(duration, 1e-9)
    return {
        "delimbing_time_s": float(duration),
        "mean_speed_m_s": float(distance / dur),
        "peak_power_kW": float(peaks.power) / 1e3,
        "mean_power_kW": float(motor_work / dur / 1e3),
        "peak_roller_torque_Nm": float(peaks.torque),
        "energy_per_metre_kJ_m": float(motor_work / distance / 1e3) if fed else math.nan,
        "stalls": float(stalls),
        "slip_fraction": float(slip_fraction),
        "branches_uncut": float(n_branches - n_cut),
        "startup_peak_power_kW": float(peaks.startup_power) / 1e3,
        "startup_peak_roller_torque_Nm": float(peaks.startup_torque),
    }


def _reattack_time(kinds: np.ndarray, events: Callable[[], tuple],
                   ts: Callable[[], tuple]) -> float:
    """Time lost to re-attacks [s]: from each recovered stall's start to the regain.

    Each back-off follows a stall: the time from the start of that stall's window until
    the trunk, having backed off (past its lowest position before the next stall), is
    back at the position where the stall was declared (the samples' ``trunk_position_m``,
    linear between samples; the run's end if it never gets there), the union of these
    intervals. ``kinds``: the events' ``kind`` column; ``events()`` their ``start_s`` and
    ``end_s``, ``ts()`` the samples' ``time_s`` and ``trunk_position_m`` (float arrays,
    read only when a back-off follows a stall).
    """
    is_stall, is_back = kinds == "stall", kinds == "backoff"
    if not is_back.any() or not is_stall.any():
        return 0.0
    t, x = ts()
    if not len(t):
        return 0.0
    starts, ends = events()
    backs = starts[is_back]
    s_end, s_start = ends[is_stall], starts[is_stall]
    spans = []
    for tb in backs:
        k = int(np.argmin(np.abs(s_end - tb)))
        x_s = float(np.interp(tb, t, x))
        # the back-off's turn: the lowest position before the next stall is declared
        later = s_end[s_end > tb + 1e-12]
        window = np.nonzero((t > tb) & (t <= (later.min() if len(later) else np.inf)))[0]
        turn = float(t[window[np.argmin(x[window])]]) if len(window) else tb
        after = np.nonzero((t >= turn) & (x >= x_s))[0]
        if len(after):
            j = int(after[0])
            t_back = float(t[j]) if j == 0 or x[j] == x[j - 1] else float(
                t[j - 1] + (x_s - x[j - 1]) * (t[j] - t[j - 1]) / (x[j] - x[j - 1]))
        else:
            t_back = float(t[-1])
        spans.append((float(s_start[k]), max(t_back, float(s_start[k]))))
    spans.sort()
    total, (lo, hi) = 0.0, spans[0]
    for a, b in spans[1:]:
        if a > hi:
            total, lo = total + hi - lo, a
        hi = max(hi, b)
    return total + hi - lo


def outcome_kpis(events: pd.DataFrame, timeseries: pd.DataFrame, end_reason: Any, *,
                 delimbing_time: float, distance: float, cross_cuts: int = 0,
                 cross_cut_time: float = 0.0) -> dict[str, float]:
    """The stall outcome, re-attack and processing-time KPIs of a run.

    :data:`headopt.sim.names.OUTCOME_KPI_NAMES` and
    :data:`headopt.sim.names.TIME_KPI_NAMES`, from the run's events (``stall`` and
    ``backoff`` rows), its time series and how it ended (``meta["end_reason"]``:
    "delimbed" is a stem fed to its end; "stalled" or "time limit" one the head cannot
    process).

    Parameters
    ----------
    events, timeseries : pandas.DataFrame
        The run's tables.
    end_reason : str
        How the run ended.
    delimbing_time : float
        Feeding time [s].
    distance : float
        Length fed [m].
    cross_cuts : int
        Cross-cuts of the saw (a bucked stem's stops) [-].
    cross_cut_time : float
        Time of one cross-cut [s].

    Returns
    -------
    dict
    """
    kinds = events["kind"].to_numpy(dtype=object) if len(events) else np.array([], object)
    return outcome_kpis_of(
        kinds, lambda: (events["start_s"].to_numpy(dtype=float),
                        events["end_s"].to_numpy(dtype=float)),
        lambda: (timeseries["time_s"].to_numpy(dtype=float),
                 timeseries["trunk_position_m"].to_numpy(dtype=float)) if len(timeseries)
        else (np.zeros(0), np.zeros(0)),
        end_reason, delimbing_time=delimbing_time, distance=distance, cross_cuts=cross_cuts,
        cross_cut_time=cross_cut_time)


def outcome_kpis_of(kinds: np.ndarray, events: Callable[[], tuple], ts: Callable[[], tuple],
                    end_reason: Any, *, delimbing_time: float, distance: float,
                    cross_cuts: int = 0, cross_cut_time: float = 0.0) -> dict[str, float]:
    """:func:`outcome_kpis` of a run's events and samples as arrays (tables not made).

    ``kinds``: the events' ``kind`` column (an object array); ``events()`` their
    ``start_s`` and ``end_s``, ``ts()`` the samples' ``time_s`` and ``trunk_position_m``
    (float arrays), read only when a back-off follows a stall.
    """
    processing = float(delimbing_time) + int(cross_cuts) * float(cross_cut_time)
    return {"first_attack_stall": float(bool(np.any(kinds == "stall"))),
            "cannot_process": float(end_reason != "delimbed"),
            "attempts": float(np.count_nonzero(kinds == "backoff")),
            "reattack_time_s": float(_reattack_time(kinds, events, ts)),
            "cross_cuts": float(cross_cuts), "processing_time_s": processing,
            "time_per_metre_s_m": processing / float(distance)
            if distance >= UNFED_LENGTH else math.nan}




def hydraulic_kpis(peak_pressure: float, peaks: RunPeaks, hydraulic_input: float,
                   duration: float) -> dict[str, float]:
    """The hydraulic drive's KPIs (:data:`HYDRAULIC_KPI_NAMES`).

    ``peak_pressure`` over all steps [Pa]; ``peaks`` as for :func:`run_kpis` (its
    ``hydraulic_power`` and ``startup_hydraulic_power``: the largest input power of all
    roller circuits in a step, while a knife is in a branch and over the speed ramp
    [W]); ``hydraulic_input`` their work over the run [J]; ``duration`` [s].
    """
    return {"peak_pressure_MPa": float(peak_pressure / 1e6),
            "peak_hydraulic_power_kW": float(peaks.hydraulic_power) / 1e3,
            "mean_hydraulic_power_kW": float(hydraulic_input / max(duration, 1e-9) / 1e3),
            "startup_peak_hydraulic_power_kW": float(peaks.startup_hydraulic_power) / 1e3}


@functools.lru_cache(maxsize=64)
def column_index(names: tuple[str, ...]) -> pd.Index:
    """The time-series column labels as an index, made once per head layout.

    Building the labels is a fair share of a short run's DataFrame construction; an
    index is immutable, so the frames can share it.
    """
    return pd.Index(names)


def failed_result(reason: str, meta: dict[str, Any] | None = None,
                  timeseries: pd.DataFrame | None = None,
                  events: pd.DataFrame | None = None) -> SimulationResult:
    """A failed run: ``ok=False``, KPIs NaN (flagged by ``ok``), the reason kept."""
    nan = math.nan
    return SimulationResult(
        ok=False, failure_reason=reason, kpis={k: nan for k in KPI_NAMES},
        timeseries=timeseries if timeseries is not None else pd.DataFrame(),
        events=events if events is not None else pd.DataFrame(columns=list(EVENT_COLUMNS)),
        meta=dict(meta or {}))
