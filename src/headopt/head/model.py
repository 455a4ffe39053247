"""Harvester head described as data: frame, sub-frames, arms, cylinders, drives.

A head is read from a YAML file under ``headopt/data/heads/`` (see :func:`load_head`). Every
number carries a unit and a citation key, as in the parameter sets. Geometry is given
in the *head frame*: ``x`` along the feed (the trunk moves towards +x, butt first, so
branches arrive from -x), ``y`` in the clamping direction, origin on the trunk axis at
the roller station. Arms are described on the +y side at the reference trunk diameter;
``mirrored: true`` adds the same arm reflected to the -y side. Sides are called
``left`` (+y) and ``right`` (-y), the paper's rollers G and D.

Roller and knife geometries are referenced by name in the parameter sets owned by the
feeding and delimbing layers (``headopt/data/parameters/rollers.yaml`` and ``knives.yaml``)
and resolved with :meth:`HarvesterHead.roller_geometry` and
:meth:`HarvesterHead.knife_geometry`.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from headopt.errors import InputError, did_you_mean, read_text_file, yaml_error_message
from headopt.laws.delimbing import KnifeGeometry
from headopt.laws.feeding import RollerGeometry
from headopt.params import (
    UnitError,
    UnknownNameError,
    closest_name,
    data_dir,
    load_parameter_set,
    lookup,
    parse_quantity,
)

__all__ = [
    "HeadError",
    "Cylinder",
    "Arm",
    "SubFrame",
    "Drive",
    "Hydraulics",
    "Processing",
    "HarvesterHead",
    "available_heads",
    "load_head",
    "heads_dir",
]

SIDES = {"left": 1.0, "right": -1.0}
ARM_KINDS = ("knife", "roller")
STATIONS = ("upper_knives", "rollers", "lower_knives")
ARCHITECTURES = ("one_piece", "articulated")
#: How a head's roller motors share their oil supply (``drive.hydraulic.circuit``).
HYDRAULIC_CIRCUITS = ("parallel", "series")


class HeadError(InputError):
    """A head file is malformed; the message lists every problem found."""


@dataclass(frozen=True)
class Cylinder:
    """Hydraulic clamp cylinder: force = pressure × piston area along its line.

    Attributes
    ----------
    frame_anchor : tuple of float
        Anchor on the arm's parent (frame or sub-frame), head frame [m].
    arm_anchor : tuple of float
        Anchor on the arm at the reference trunk diameter, head frame [m].
    piston_area : float
        Piston area on the pressurised side [m²].
    pressure : float
        Clamp pressure [Pa].
    """

    frame_anchor: tuple[float, float]
    arm_anchor: tuple[float, float]
    piston_area: float
    pressure: float

    @property
    def force(self) -> float:
        """Cylinder force [N]."""
        return self.pressure * self.piston_area


@dataclass(frozen=True)
class Arm:
    """A hinged arm carrying a knife edge or a feed roller.

    Attributes
    ----------
    name : str
        Unique name, including its side (``upper_knife_left``).
    kind : str
        ``"knife"`` or ``"roller"``.
    station : str
        ``upper_knives``, ``rollers`` or ``lower_knives`` (the sub-assembly it belongs to).
    side : float
        +1 (left, +y) or -1 (right, -y).
    pivot : tuple of float
        Hinge on the parent body, head frame [m].
    tip : tuple of float
        Knife edge point, or roller axis, at the reference trunk diameter [m].
    mass : float
        Arm mass (roller included for roller arms) [kg].
    inertia : float
        Arm moment of inertia about its centre of mass [kg·m²].
    cylinder : Cylinder
        Clamp cylinder of the arm.
    open_limit, close_limit : float
        Rotation stops relative to the reference pose, opening and closing [rad].
    component : str
        Knife or roller name in the delimbing / feeding parameter sets.
    """

    name: str
    kind: str
    station: str
    side: float
    pivot: tuple[float, float]
    tip: tuple[float, float]
    mass: float
    inertia: float
    cylinder: Cylinder
    open_limit: float
    close_limit: float
    component: str


@dataclass(frozen=True)
class SubFrame:
    """A hinged sub-assembly of an articulated frame.

    Attributes
    ----------
    name : str
        ``upper_knives``, ``rollers`` or ``lower_knives``.
    hinge : tuple of float
        Hinge on the tilt support, head frame [m].
    mass : float
        [kg]
    inertia : float
        About the hinge [kg·m²].
    stiffness : float
        Centring rotary stiffness [N·m/rad].
    damping_ratio : float
        Damping ratio of the centring spring with the sub-frame inertia [-].
    """

    name: str
    hinge: tuple[float, float]
    mass: float
    inertia: float
    stiffness: float
    damping_ratio: float

    @property
    def damping(self) -> float:
        """Rotary damping coefficient 2ζ√(kI) [N·m·s/rad]."""
        return 2.0 * self.damping_ratio * (self.stiffness * self.inertia) ** 0.5


@dataclass(frozen=True)
class Hydraulics:
    """The roller motors' oil supply (the ``hydraulic`` drive of the simulator).

    One load-sensing pump with a pressure cut-off feeds all roller motors through one
    proportional valve (:mod:`headopt.sim.core.hydraulics`).

    Attributes
    ----------
    displacement : float
        Displacement of one roller motor [m³/rev].
    efficiency : float
        Hydromechanical efficiency of a motor: torque η D Δp / 2π motoring, D Δp / (2π η)
        pumping [-].
    cutoff_pressure : float
        The pump's pressure cut-off (compensator): the highest supply pressure [Pa].
    relief_pressure : float
        The motors' cross-port reliefs: the highest pressure of any line, braking
        included [Pa].
    margin_pressure : float
        Load-sensing margin: the pump delivers at the load's pressure plus this [Pa].
    meter_out_pressure : float
        Pressure drop of the valve's meter-out edge at the commanded flow [Pa]: the
        motors' back-pressure while they run at the command, their brake beyond it.
    pump_flow : float
        Flow the pump gives the roller circuit (all motors together): it sets the top
        speed [m³/s].
    bulk_modulus : float
        Effective bulk modulus of the oil [Pa].
    line_volume : float
        Oil volume between valve and one motor port [m³].
    leakage : float
        Motor leakage coefficient [m³/(s·Pa)].
    loop_bandwidth : float
        Bandwidth of the speed loop (valve and operator command) [Hz].
    circuit : {"parallel", "series"}
        How the motors share the supply: in parallel on one pressure (the flow divides
        by their speeds), or in series (one flow through all, the pressure divides).
    """

    displacement: float
    efficiency: float
    cutoff_pressure: float
    relief_pressure: float
    margin_pressure: float
    meter_out_pressure: float
    pump_flow: float
    bulk_modulus: float
    line_volume: float
    leakage: float
    loop_bandwidth: float
    circuit: str = "parallel"

    @property
    def max_torque(self) -> float:
        """A motor's highest driving torque, at the cut-off pressure η D p_max / 2π [N·m]."""
        from headopt.head.performance import hydraulic_motor_torque

        return hydraulic_motor_torque(self.displacement, min(self.cutoff_pressure,
                                                             self.relief_pressure),
                                      self.efficiency)


#: Fields of a head file's ``drive.hydraulic`` block and their SI units (and ``circuit``,
#: one of ``parallel`` (the default) or ``series``).
HYDRAULIC_FIELDS = {"displacement": "m^3", "efficiency": "1", "cutoff_pressure": "Pa",
                    "relief_pressure": "Pa", "margin_pressure": "Pa",
                    "meter_out_pressure": "Pa",
                    "pump_flow": "m^3/s", "bulk_modulus": "Pa", "line_volume": "m^3",
                    "leakage": "m^3/(s*Pa)", "loop_bandwidth": "Hz"}


@dataclass(frozen=True)
class Drive:
    """Roller drive: speed-controlled hydraulic motors.

    Attributes
    ----------
    max_torque_per_roller : float
        Torque limit of each roller motor [N·m].
    power_available : float
        Power announced for the head, for comparison [W].
    roller_inertia : float
        Rotational inertia of one roller with its motor [kg·m²].
    hydraulic : Hydraulics or None
        The motors' hydraulic circuit (needed by the ``hydraulic`` drive only).
    """

    max_torque_per_roller: float
    power_available: float
    roller_inertia: float
    hydraulic: Hydraulics | None = None


#: Fields of a head file's ``processing`` block and their SI units.
PROCESSING_FIELDS = {"reattack_back_distance": "m", "reattack_attempts": "1",
                     "reattack_back_speed_fraction": "1", "cross_cut_time": "s",
                     "ground_friction": "1"}


@dataclass(frozen=True)
class Processing:
    """How the head processes a stem: the operator's re-attack, the saw, the ground.

    Attributes
    ----------
    reattack_back_distance : float
        On a stall the operator feeds the stem back this far before attacking again [m].
    reattack_attempts : int
        New attacks after stalls before the stem is given up (cannot be processed) [-].
    reattack_back_speed_fraction : float
        Reverse feed speed as a fraction of the feed speed [-].
    cross_cut_time : float
        Time of one cross-cut with the saw, the stem at rest [s].
    ground_friction : float
        Coulomb coefficient of the stem's top and crown dragging on the ground [-].
    """

    reattack_back_distance: float
    reattack_attempts: int
    reattack_back_speed_fraction: float
    cross_cut_time: float
    ground_friction: float

    def problems(self) -> list[str]:
        """What is out of range (empty: all well)."""
        out = []
        if not self.reattack_back_distance > 0:
            out.append(f"reattack_back_distance must be > 0 m, got {self.reattack_back_distance}")
        if self.reattack_attempts != int(self.reattack_attempts) or self.reattack_attempts < 0:
            out.append(f"reattack_attempts must be a whole number >= 0, got "
                       f"{self.reattack_attempts}")
        if not 0 < self.reattack_back_speed_fraction <= 1:
            out.append("reattack_back_speed_fraction must lie in (0, 1], got "
                       f"{self.reattack_back_speed_fraction}")
        if not self.cross_cut_time >= 0:
            out.append(f"cross_cut_time must be >= 0 s, got {self.cross_cut_time}")
        if not self.ground_friction >= 0:
            out.append(f"ground_friction must be >= 0, got {self.ground_friction}")
        return out


@dataclass(frozen=True)
class HarvesterHead:
    """A harvester head: the things the simulator builds bodies from.

    Attributes
    ----------
    name : str
    architecture : str
        ``one_piece`` or ``articulated``.
    reference_trunk_diameter : float
        Diameter at which the arm tips are described [m].
    arms : tuple of Arm
    subframes : tuple of SubFrame
        Empty for a one-piece frame.
    drive : Drive
    knife_friction : float
        Coulomb friction coefficient of a knife on the stem [-].
    tilt_support, fixed_knife, saw : tuple of float
        Positions on the frame, head frame [m] (the saw is a position only).
    source : str
        File the head was read from.
    citations : dict
        Citation key to text.
    design_roller : RollerGeometry or None
        A designed roller (spikes, rows, diameter...) that every roller arm mounts instead
        of the part its ``component`` names in the parameter sets (an optimum, a
        parameter study's point); None: the named parts.
    design_knife : KnifeGeometry or None
        Likewise a designed knife that every knife arm mounts.
    processing : Processing or None
        The file's ``processing`` block (re-attack, cross-cut time, ground friction);
        None for a file without one (the simulator then ends a run at its first stall,
        counts no cross-cut time and no ground drag).
    """

    name: str
    architecture: str
    reference_trunk_diameter: float
    arms: tuple[Arm, ...]
    subframes: tuple[SubFrame, ...]
    drive: Drive
    knife_friction: float
    tilt_support: tuple[float, float]
    fixed_knife: tuple[float, float]
    saw: tuple[float, float]
    source: str = ""
    citations: dict[str, str] = field(default_factory=dict)
    design_roller: RollerGeometry | None = None
    design_knife: KnifeGeometry | None = None
    processing: Processing | None = None

    def arm(self, name: str) -> Arm:
        """Return the arm called ``name`` (``UnknownNameError`` names the closest)."""
        for a in self.arms:
            if a.name == name:
                return a
        raise UnknownNameError(f"arm of head {self.name!r}", name, [a.name for a in self.arms])

    @property
    def knives(self) -> tuple[Arm, ...]:
        """Knife arms, in feed order (first met by a branch first)."""
        got = self.__dict__.get("_knives")  # the arms are immutable: sorted once
        if got is None:
            got = tuple(sorted((a for a in self.arms if a.kind == "knife"),
                               key=lambda a: a.tip[0]))
            object.__setattr__(self, "_knives", got)
        return got

    @property
    def rollers(self) -> tuple[Arm, ...]:
        """Roller arms."""
        got = self.__dict__.get("_rollers")
        if got is None:
            got = tuple(a for a in self.arms if a.kind == "roller")
            object.__setattr__(self, "_rollers", got)
        return got

    def with_arm(self, name: str, **changes: Any) -> HarvesterHead:
        """Return a copy with fields of one arm replaced (for design variants)."""
        self.arm(name)
        arms = tuple(replace(a, **changes) if a.name == name else a for a in self.arms)
        return replace(self, arms=arms)

    def with_cylinder_pressure(self, kind: str, pressure: float) -> HarvesterHead:
        """Return a copy with the clamp pressure of every arm of ``kind`` set [Pa]."""
        if kind not in ARM_KINDS:
            raise UnknownNameError("arm kind", kind, ARM_KINDS)
        arms = tuple(replace(a, cylinder=replace(a.cylinder, pressure=float(pressure)))
                     if a.kind == kind else a for a in self.arms)
        return replace(self, arms=arms)

    def with_cylinder_pressure_scaled(self, kind: str, factor: float) -> HarvesterHead:
        """Return a copy with the clamp pressure of every arm of ``kind`` times ``factor``."""
        if kind not in ARM_KINDS:
            raise UnknownNameError("arm kind", kind, ARM_KINDS)
        arms = tuple(replace(a, cylinder=replace(a.cylinder,
                                                 pressure=float(a.cylinder.pressure) * factor))
                     if a.kind == kind else a for a in self.arms)
        return replace(self, arms=arms)

    def roller_geometry(self, name: str | None = None):
        """Resolve a roller name into a :class:`headopt.laws.feeding.RollerGeometry`.

        The roller's fields come from the ``rollers`` parameter set and its spike type
        from ``rollers.extra.default_spike`` in the ``spikes`` set; a head with a
        ``design_roller`` returns that roller for every name. Named parts are read once
        per head object (see :meth:`_named_part`).
        """
        if self.design_roller is not None:
            return self.design_roller
        return self._named_part("roller", name or self.rollers[0].component)

    def knife_geometry(self, name: str):
        """Resolve a knife name into a :class:`headopt.laws.delimbing.KnifeGeometry`.

        A head with a ``design_knife`` returns that knife for every name. Named parts are
        read once per head object (see :meth:`_named_part`).
        """
        if self.design_knife is not None:
            return self.design_knife
        return self._named_part("knife", name)

    def _named_part(self, kind: str, name: str):
        """The roller or knife ``name`` of the parameter sets, resolved once per head object.

        The simulator asks for the parts of a head at every log of every run; the first
        ask of a head object reads the parameter files (at their current version) and
        later asks of the same object, with the same data folder (``HEADOPT_DATA``),
        return the same part. A changed head (``dataclasses.replace``, the ``with_*``
        methods) is a new object that resolves its own; :func:`load_head` gives a new
        object when the head file or the parameter files it names parts from change.
        """
        cache = self.__dict__.get("_named_parts")
        if cache is None:
            cache = {}
            object.__setattr__(self, "_named_parts", cache)
        key = (kind, name, os.environ.get("HEADOPT_DATA"))
        part = cache.get(key)
        if part is None:
            if kind == "roller":
                part = _roller_geometry(name, _mtime("rollers"), _mtime("spikes"))
            else:
                part = _knife_geometry(name, _mtime("knives"))
            cache[key] = part
        return part

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the fields only: a head unpickled elsewhere resolves its parts there."""
        state = dict(self.__dict__)
        state.pop("_named_parts", None)
        return state


def _mtime(set_name: str) -> float:
    try:
        return os.stat(os.path.join(os.fspath(data_dir()), "parameters",
                                    f"{set_name}.yaml")).st_mtime
    except OSError:
        return 0.0


@functools.lru_cache(maxsize=64)
def _roller_geometry(name: str, *_mtimes: float):
    params = load_parameter_set("rollers")
    group = params.group(name)
    spike_name = lookup(params.extra.get("default_spike", {}), name,
                        "spike type of roller (rollers.extra.default_spike)")
    spike = load_parameter_set("spikes").group(spike_name)
    return RollerGeometry.from_params(group, spike)


@functools.lru_cache(maxsize=64)
def _knife_geometry(name: str, *_mtimes: float):
    return KnifeGeometry.from_params(load_parameter_set("knives").group(name))


# ---------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------


def heads_dir() -> Path:
    """Folder holding the shipped head files (``headopt/data/heads``)."""
    return data_dir() / "heads"


def available_heads() -> list[str]:
    """Names of the heads shipped in ``headopt/data/heads``."""
    return sorted(p.stem for p in heads_dir().glob("*.yaml"))


class _Reader:
    """Collects every problem of one file so they are reported together."""

    def __init__(self, where: str, citations: Mapping[str, str]) -> None:
        self.where = where
        self.citations = citations
        self.problems: list[str] = []

    def node(self, parent: Mapping, key: str, path: str) -> Any:
        if not isinstance(parent, Mapping) or key not in parent:
            valid = list(parent) if isinstance(parent, Mapping) else []
            best = closest_name(key, valid) if valid else None
            hint = f" (found {best!r}: misspelt?)" if best and best != key else ""
            self.problems.append(f"{self.where}: {path}.{key}: missing{hint}")
            return None
        return parent[key]

    def quantity(self, parent: Mapping, key: str, path: str, unit: str,
                 default: float | None = None) -> float:
        node = parent.get(key) if isinstance(parent, Mapping) else None
        if node is None and default is not None:
            return default
        node = self.node(parent, key, path)
        if node is None:
            return float("nan")
        return self._leaf(node, f"{path}.{key}", unit, vector=False)

    def vector(self, parent: Mapping, key: str, path: str) -> tuple[float, float]:
        node = self.node(parent, key, path)
        if node is None:
            return (float("nan"), float("nan"))
        return self._leaf(node, f"{path}.{key}", "m", vector=True)

    def _leaf(self, node: Any, path: str, unit: str, vector: bool):
        bad = (float("nan"), float("nan")) if vector else float("nan")
        if not isinstance(node, Mapping) or "value" not in node:
            self.problems.append(f"{self.where}: {path}: expected a mapping with value, unit "
                                 f"and citation, got {node!r}")
            return bad
        cite = node.get("citation")
        if cite is None:
            self.problems.append(f"{self.where}: {path}: missing 'citation'")
        elif cite not in self.citations:
            self.problems.append(f"{self.where}: {path}: citation {cite!r} is not a key of "
                                 f"'citations'{did_you_mean(str(cite), self.citations)}")
        declared = node.get("unit", unit)
        if str(declared) != unit:
            self.problems.append(f"{self.where}: {path}: unit must be {unit!r}, got {declared!r}")
        value = node["value"]
        try:
            if vector:
                if not isinstance(value, (list, tuple)) or len(value) != 2:
                    raise UnitError(f"{self.where}: {path}: expected a pair [x, y] of lengths, "
                                    f"got {value!r}")
                return tuple(parse_quantity(v, unit, where=f"{self.where}: {path}")
                             for v in value)
            return parse_quantity(value, unit, where=f"{self.where}: {path}")
        except UnitError as exc:
            self.problems.append(str(exc))
            return bad

    def text(self, parent: Mapping, key: str, path: str, choices=None) -> str:
        node = self.node(parent, key, path)
        if node is None:
            return ""
        value = str(node)
        if choices is not None and value not in choices:
            self.problems.append(f"{self.where}: {path}.{key}: {value!r} is not one of "
                                 f"{list(choices)}{did_you_mean(value, choices)}")
        return value

    def unknown_keys(self, node: Mapping, allowed, path: str) -> None:
        if not isinstance(node, Mapping):
            self.problems.append(f"{self.where}: {path}: expected a mapping")
            return
        for key in node:
            if key not in allowed:
                self.problems.append(f"{self.where}: {path}: unknown key {key!r}"
                                     + did_you_mean(str(key), allowed))


_TOP = ("name", "description", "architecture", "citations", "reference_trunk_diameter",
        "drive", "knife_friction", "frame", "subframes", "arms", "processing")
_ARM_KEYS = ("kind", "station", "component", "pivot", "tip", "mass", "inertia", "cylinder",
             "open_limit", "close_limit", "mirrored", "note")
_CYL_KEYS = ("frame_anchor", "arm_anchor", "piston_area", "pressure", "note")
_SUB_KEYS = ("hinge", "mass", "inertia", "stiffness", "damping_ratio", "note")


def _mirror(p: tuple[float, float]) -> tuple[float, float]:
    return (p[0], -p[1])


def load_head(name_or_path: str | os.PathLike) -> HarvesterHead:
    """Load a harvester head by name (``headopt/data/heads/<name>.yaml``) or by file path.

    Parameters
    ----------
    name_or_path : str or path-like
        A shipped head name (``"kesla25rh_like"``) or a path to a YAML file.

    Returns
    -------
    HarvesterHead

    Raises
    ------
    UnknownNameError
        If no head of that name exists (the message names the closest).
    HeadError
        If the file is malformed; every problem is listed with its field.
    """
    text = os.fspath(name_or_path)
    if not text.endswith((".yaml", ".yml")):
        # a shipped name: one stat of its file (the folder is listed only to name the
        # closest head when there is none of that name)
        path_text = os.path.join(os.fspath(heads_dir()), f"{text}.yaml")
        try:
            st = os.stat(path_text)
        except OSError:
            st = None
        if st is None or os.sep in text or "/" in text:
            raise UnknownNameError("head", text, available_heads())
        return _load_head_file(os.path.abspath(path_text), st.st_mtime, *_part_versions())
    path = Path(text)
    if not path.is_file():
        raise FileNotFoundError(f"head file {path} does not exist")
    return _load_head_file(str(path.resolve()), path.stat().st_mtime, *_part_versions())


def _part_versions() -> tuple:
    """What a head's named parts are read from: the data folder and the sets' versions."""
    return (os.environ.get("HEADOPT_DATA"), _mtime("rollers"), _mtime("spikes"),
            _mtime("knives"))


@functools.lru_cache(maxsize=32)
def _load_head_file(path_text: str, _mtime: float, *_versions) -> HarvesterHead:
    path = Path(path_text)
    where = str(path)
    try:
        doc = yaml.safe_load(read_text_file(path, HeadError))
    except yaml.YAMLError as exc:
        raise HeadError(f"{where}: {yaml_error_message(exc)}") from None
    if not isinstance(doc, Mapping):
        raise HeadError(f"{where}: expected a mapping at top level")
    citations = doc.get("citations") or {}
    r = _Reader(where, citations if isinstance(citations, Mapping) else {})
    r.unknown_keys(doc, _TOP, "(top level)")
    architecture = r.text(doc, "architecture", "(top level)", ARCHITECTURES)
    ref_d = r.quantity(doc, "reference_trunk_diameter", "(top level)", "m")
    knife_mu = r.quantity(doc, "knife_friction", "(top level)", "1")

    drive_node = r.node(doc, "drive", "(top level)") or {}
    r.unknown_keys(drive_node, ("max_torque_per_roller", "power_available", "roller_inertia",
                                "hydraulic"), "drive")
    hyd_node = drive_node.get("hydraulic") if isinstance(drive_node, Mapping) else None
    hydraulic = None
    if hyd_node is not None:
        r.unknown_keys(hyd_node, (*HYDRAULIC_FIELDS, "circuit", "note"), "drive.hydraulic")
        circuit = (r.text(hyd_node, "circuit", "drive.hydraulic", HYDRAULIC_CIRCUITS)
                   if isinstance(hyd_node, Mapping) and "circuit" in hyd_node else "parallel")
        hydraulic = Hydraulics(**{k: r.quantity(hyd_node, k, "drive.hydraulic", u)
                                  for k, u in HYDRAULIC_FIELDS.items()}, circuit=circuit)
    drive = Drive(
        max_torque_per_roller=r.quantity(drive_node, "max_torque_per_roller", "drive", "N*m"),
        power_available=r.quantity(drive_node, "power_available", "drive", "W"),
        roller_inertia=r.quantity(drive_node, "roller_inertia", "drive", "kg*m^2"),
        hydraulic=hydraulic,
    )

    processing = None
    proc_node = doc.get("processing")
    if proc_node is not None:
        r.unknown_keys(proc_node, (*PROCESSING_FIELDS, "note"), "processing")
        if isinstance(proc_node, Mapping):
            values = {k: r.quantity(proc_node, k, "processing", u)
                      for k, u in PROCESSING_FIELDS.items()}
            processing = Processing(**values)
            if all(v == v for v in values.values()):  # NaN: already reported
                r.problems.extend(f"{where}: processing: {p}" for p in processing.problems())
                processing = replace(processing,
                                     reattack_attempts=int(processing.reattack_attempts))

    frame = r.node(doc, "frame", "(top level)") or {}
    r.unknown_keys(frame, ("tilt_support", "fixed_knife", "saw", "note"), "frame")
    tilt = r.vector(frame, "tilt_support", "frame")
    fixed = r.vector(frame, "fixed_knife", "frame")
    saw = r.vector(frame, "saw", "frame")

    subframes: list[SubFrame] = []
    sub_node = doc.get("subframes") or {}
    if not isinstance(sub_node, Mapping):
        r.problems.append(f"{where}: subframes: expected a mapping")
        sub_node = {}
    for sname, snode in sub_node.items():
        spath = f"subframes.{sname}"
        if sname not in STATIONS:
            r.problems.append(f"{where}: {spath}: unknown sub-frame; expected one of "
                              f"{list(STATIONS)}" + did_you_mean(str(sname), STATIONS))
        r.unknown_keys(snode, _SUB_KEYS, spath)
        subframes.append(SubFrame(
            name=str(sname), hinge=r.vector(snode, "hinge", spath),
            mass=r.quantity(snode, "mass", spath, "kg"),
            inertia=r.quantity(snode, "inertia", spath, "kg*m^2"),
            stiffness=r.quantity(snode, "stiffness", spath, "N*m"),
            damping_ratio=r.quantity(snode, "damping_ratio", spath, "1"),
        ))
    if architecture == "articulated" and not subframes:
        r.problems.append(f"{where}: architecture 'articulated' needs a 'subframes' block")
    if architecture == "one_piece" and subframes:
        r.problems.append(f"{where}: architecture 'one_piece' must not have 'subframes'")

    arms: list[Arm] = []
    arms_node = r.node(doc, "arms", "(top level)") or {}
    for aname, anode in arms_node.items():
        apath = f"arms.{aname}"
        r.unknown_keys(anode, _ARM_KEYS, apath)
        if not isinstance(anode, Mapping):
            continue
        kind = r.text(anode, "kind", apath, ARM_KINDS)
        station = r.text(anode, "station", apath, STATIONS)
        cyl_node = r.node(anode, "cylinder", apath) or {}
        r.unknown_keys(cyl_node, _CYL_KEYS, f"{apath}.cylinder")
        cyl = Cylinder(
            frame_anchor=r.vector(cyl_node, "frame_anchor", f"{apath}.cylinder"),
            arm_anchor=r.vector(cyl_node, "arm_anchor", f"{apath}.cylinder"),
            piston_area=r.quantity(cyl_node, "piston_area", f"{apath}.cylinder", "m^2"),
            pressure=r.quantity(cyl_node, "pressure", f"{apath}.cylinder", "Pa"),
        )
        base = Arm(
            name=f"{aname}_left", kind=kind, station=station, side=1.0,
            pivot=r.vector(anode, "pivot", apath), tip=r.vector(anode, "tip", apath),
            mass=r.quantity(anode, "mass", apath, "kg"),
            inertia=r.quantity(anode, "inertia", apath, "kg*m^2"),
            cylinder=cyl,
            open_limit=r.quantity(anode, "open_limit", apath, "rad"),
            close_limit=r.quantity(anode, "close_limit", apath, "rad"),
            component=r.text(anode, "component", apath),
        )
        for label, value in (("mass", base.mass), ("inertia", base.inertia),
                             ("cylinder.piston_area", cyl.piston_area),
                             ("cylinder.pressure", cyl.pressure)):
            if value == value and value <= 0:  # NaN already reported
                r.problems.append(f"{where}: {apath}.{label}: must be > 0, got {value}")
        if base.tip[1] == base.tip[1] and base.tip[1] <= 0:
            r.problems.append(f"{where}: {apath}.tip: describe the arm on the +y (left) side, "
                              f"got y = {base.tip[1]}")
        if anode.get("mirrored", True):
            arms.append(base)
            arms.append(replace(
                base, name=f"{aname}_right", side=-1.0, pivot=_mirror(base.pivot),
                tip=_mirror(base.tip),
                cylinder=replace(cyl, frame_anchor=_mirror(cyl.frame_anchor),
                                 arm_anchor=_mirror(cyl.arm_anchor))))
        else:
            arms.append(base)
    if not any(a.kind == "roller" for a in arms):
        r.problems.append(f"{where}: arms: the head needs at least one roller arm")
    if architecture == "articulated":
        names = {s.name for s in subframes}
        for a in arms:
            if a.station not in names:
                r.problems.append(f"{where}: arms.{a.name.rsplit('_', 1)[0]}: station "
                                  f"{a.station!r} has no sub-frame")
    if ref_d == ref_d and ref_d <= 0:
        r.problems.append(f"{where}: reference_trunk_diameter: must be > 0")
    if r.problems:
        raise HeadError("\n".join(r.problems))
    return HarvesterHead(
        name=str(doc.get("name", path.stem)), architecture=architecture,
        reference_trunk_diameter=ref_d, arms=tuple(arms), subframes=tuple(subframes),
        drive=drive, knife_friction=knife_mu, tilt_support=tilt, fixed_knife=fixed, saw=saw,
        source=where, citations={str(k): str(v) for k, v in citations.items()},
        processing=processing,
    )
