"""The schema of a study file (pydantic), with quantities carrying units.

A study file is YAML. Its top-level keys are the fields of :class:`Study`; each study
``kind`` reads its own block (``cadh_map``, ``simulation``, ``comparison``,
``sensitivity``, ``optimisation``). Quantities may carry units (``350 mm``,
``22.14 MPa``, ``4 m/s``) and are converted to SI here, once. Unknown keys are errors.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    Field,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from headopt.sim.names import STALL_OUTCOMES
from headopt.study.fields import (
    _NAME_RE,
    STUDY_NAME_PATTERN,
    Angle,
    NonNegativeLength,
    PositiveForce,
    PositiveLength,
    PositiveLongLength,
    PositiveSpeed,
    PositiveTime,
    PositiveTorque,
    QuantityText,
    _Strict,
)
from headopt.study.schema_design import (
    PARAMETER_STUDY_METHODS,
    DesignLevels,
    DesignMapSpec,
    ParameterStudySpec,
    SizingSpec,
)

__all__ = [
    "KINDS",
    "BLOCK_OF_KIND",
    "Study",
    "SetRef",
    "HeadRef",
    "TreePopulation",
    "HarvestSpec",
    "UncertainInputSpec",
    "Sampler",
    "Execution",
    "CadhMapSpec",
    "SimulationSpec",
    "ComparisonSpec",
    "SampleSizeSpec",
    "SensitivitySpec",
    "OptimisationSpec",
    "SimulatedDesignSpec",
    "VerificationSpec",
    "DesignLevels",
    "DesignMapSpec",
    "SizingSpec",
    "ParameterStudySpec",
    "PARAMETER_STUDY_METHODS",
    "SIMULATED_KPIS",
    "STUDY_NAME_PATTERN",
    "BUILTIN_MODELS",
]

KINDS = ("cadh_map", "simulation", "monte_carlo", "sobol", "morris", "optimisation",
         "robust_optimisation", "design_comparison", "parameter_study")

#: the block each kind reads
BLOCK_OF_KIND = {
    "cadh_map": "cadh_map",
    "simulation": "simulation",
    "monte_carlo": "sensitivity",
    "sobol": "sensitivity",
    "morris": "sensitivity",
    "optimisation": "optimisation",
    "robust_optimisation": "optimisation",
    "design_comparison": "comparison",
    "parameter_study": "parameter_study",
}

class SetRef(_Strict):
    """A named parameter set plus overrides (``{set: kesla_25rh, overrides: {...}}``)."""

    set: str = Field(min_length=1, description="name of a parameter set of "
                     "headopt/data/parameters (or of heads, for a head)")
    overrides: dict[str, QuantityText] = Field(
        default_factory=dict, description="parameter -> value with its unit, replacing the "
        "set's value (e.g. {stress_perpendicular: 20 MPa}); the unit must match the set's")


class HeadRef(SetRef):
    """A head: a named set (or a head file), overrides, and design values.

    ``design`` maps names of :data:`headopt.head.design.DESIGN_VALUES` (roller, spikes,
    knife, clamp, motor and hydraulic sizing) to quantities with units
    (``{roller_diameter: 450 mm, clamp_pressure: 16 MPa}``), applied after the
    ``overrides`` by :func:`headopt.head.design.apply_design`; the optimiser writes its
    optimum as such a block. A head file named by a relative path is read relative to
    the study file.
    """

    design: dict[str, QuantityText] = Field(default_factory=dict, description=(
        "design value name -> quantity with its unit (roller_diameter: 450 mm, "
        "clamp_pressure: 16 MPa, motor_max_torque: 4 kN*m, ...), applied after overrides"))


class HarvestSpec(_Strict):
    """A study's departure from the species preset's harvest rule (where stems are topped).

    Each field left out keeps the preset's value (:class:`headopt.trees.HarvestRule`):
    ``top_diameter`` (merchantable top, over bark), ``crown_break_branch_diameter`` (a
    trunk branch at least this thick ends the stem below it), ``stop_at_fork``,
    ``log_length`` (the bucking length: the feed stops and cross-cuts after each log and
    starts again from rest). ``reason``
    says why the study departs from the preset; it is recorded as the changed fields'
    citation and shown in the report.
    """

    top_diameter: NonNegativeLength | None = Field(
        default=None, description="merchantable top diameter, over bark (the stem ends "
        "where it is thinner); default the preset's")
    crown_break_branch_diameter: PositiveLength | None = Field(
        default=None, description="a trunk branch at least this thick ends the stem below "
        "it; default the preset's")
    stop_at_fork: bool | None = Field(default=None, description="end the stem at the first "
                                      "fork; default the preset's")
    #: bucking length: the stem is fed log by log, from rest after each cross-cut
    log_length: PositiveLongLength | None = Field(
        default=None, description="bucking length: the stem is fed log by log, from rest "
        "after each cross-cut; default the preset's")
    reason: str = Field(default="", max_length=2000, description="why the study departs from "
                        "the preset (required when a field above is given); recorded as the "
                        "changed fields' citation")

    @model_validator(mode="after")
    def _reason_given(self) -> HarvestSpec:
        changed = [k for k in ("top_diameter", "crown_break_branch_diameter", "stop_at_fork",
                               "log_length")
                   if getattr(self, k) is not None]
        if changed and not self.reason:
            raise PydanticCustomError(
                "harvest_reason", "harvest: {fields} depart from the species preset without "
                "a reason", {"fields": ", ".join(changed),
                             "expected": "a 'reason:' saying why (cited, or an assumption)"})
        return self


def _harvest_flag(value: Any) -> Any:
    """Read ``trees.harvest``: a flag or a mapping of the rule's changes.

    ``true`` -> the preset's rule unchanged (an empty :class:`HarvestSpec`), ``false`` ->
    None (whole trees); a mapping is validated as a :class:`HarvestSpec`.
    """
    if value is True:
        return {}
    if value is False:
        return None
    return value


def _flag_or_mapping(schema: dict[str, Any]) -> None:
    """JSON Schema of ``trees.harvest``: also a flag (:func:`_harvest_flag`)."""
    schema.setdefault("anyOf", []).insert(0, {"type": "boolean"})


class TreePopulation(_Strict):
    """The trees a study feeds through the head (:func:`headopt.trees.generate_population`).

    ``species`` is a preset of ``headopt/data/species`` (or a Weber-Penn file), ``sweep_class`` a
    graders' class (``"<=2"``, ``"2-4"``, ``">4"`` cm/m) the trunk is scaled into,
    ``levels`` the stem levels grown (2 = trunk and first-order branches: the simulator's
    fast path), ``seed`` the population's root seed (default: the study's). ``harvest``:
    ``false`` feeds the whole tree as grown; ``true`` the merchantable stem the preset's
    harvest rule leaves (:meth:`headopt.trees.Tree.as_harvested`); a mapping
    (:class:`HarvestSpec`) that rule with the study's stated changes.
    """

    species: str = Field(default="oak", description="species preset of headopt/data/species "
                         "(or a Weber-Penn parameter file)")
    count: int = Field(default=1, ge=1, le=100_000, description="number of trees [-]")
    sweep_class: Literal["<=2", "2-4", ">4"] | None = Field(
        default=None, description="graders' sweep class [cm/m] the trunk is scaled into; "
        "default as grown")
    levels: int = Field(default=2, ge=1, le=4, description="stem levels grown [-] (2: trunk "
                        "and first-order branches, the simulator's fast path)")
    seed: int | None = Field(default=None, ge=0, description="root seed of the population; "
                             "default the study's seed")
    harvest: Annotated[HarvestSpec | None, BeforeValidator(_harvest_flag)] = Field(
        default=None, json_schema_extra=_flag_or_mapping,
        description="false: the whole tree as grown; true: the merchantable stem of the "
        "preset's harvest rule; a mapping: that rule with the changes given")


class UncertainInputSpec(_Strict):
    """The distribution of one uncertain input.

    ``distribution`` names the family: ``norm`` (mean, sd), ``lognorm`` (mean, sd of the
    variable itself), ``uniform`` (low, high), ``triang`` (low, mode, high), or
    ``calibrated`` (taken from a calibrated parameter set, ``parameter_set``), or
    ``species`` (a branch input, ``branch_diameter`` or ``insertion_angle``, from the
    as-harvested branch population of the species preset ``species``,
    :func:`headopt.trees.branch_population`). Values are quantities whose unit must match
    the input's SI unit. For the simulator model, the tree population: ``stems``
    (``tree_seed`` only: which stem of a pool of ``pool`` stems grown from the study's
    seed, :class:`headopt.uq.SeedPool`, so that Sobol and Morris can attribute the
    stem-to-stem spread) and ``categorical`` (``sweep_class``, ``species``: one of
    ``values``, equally likely unless ``probabilities`` are given,
    :class:`headopt.uq.Categorical`).
    """

    distribution: Literal["norm", "lognorm", "uniform", "triang", "calibrated", "species",
                          "categorical", "stems"] = Field(description=(
                              "the family: norm, lognorm, uniform, triang, calibrated, "
                              "species, categorical, stems"))
    mean: QuantityText | None = Field(default=None, description=(
        "mean (norm, lognorm), a quantity in the input's unit, e.g. '22.12 MPa'"))
    sd: QuantityText | None = Field(default=None, description=(
        "standard deviation (norm, lognorm), a quantity in the input's unit, > 0"))
    low: QuantityText | None = Field(default=None, description=(
        "lower end (uniform, triang), a quantity in the input's unit, e.g. '3 m/s'"))
    high: QuantityText | None = Field(default=None, description=(
        "upper end (uniform, triang), a quantity in the input's unit, above low"))
    mode: QuantityText | None = Field(default=None, description=(
        "most likely value (triang), a quantity in the input's unit"))
    parameter_set: str | None = Field(default=None, description=(
        "calibrated parameter set the input is taken from (calibrated; default "
        "calibrated_oak)"))
    species: str | None = Field(default=None, description=(
        "species preset of headopt/data/species whose branch population is sampled "
        "(species)"))
    values: list[str | float] | None = Field(default=None, min_length=1, description=(
        "the categories (categorical): sweep classes as the tree generator names them "
        "(cm of sweep per m of stem: '<=2', '2-4', '>4') or species presets"))
    probabilities: list[Annotated[float, Field(ge=0, le=1)]] | None = Field(
        default=None, min_length=1, description=(
            "share of each category [-] (categorical; default equal), summing to 1"))
    pool: int | None = Field(default=None, ge=1, le=100_000, description=(
        "number of stems in the pool [-] (stems): stem k of the pool grows from the "
        "study's seed, the same for every run of the study"))

    @model_validator(mode="after")
    def _fields_of_family(self) -> UncertainInputSpec:
        need = {"norm": ("mean", "sd"), "lognorm": ("mean", "sd"), "uniform": ("low", "high"),
                "triang": ("low", "mode", "high"), "calibrated": (),
                "species": ("species",), "categorical": ("values",),
                "stems": ("pool",)}[self.distribution]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise PydanticCustomError(
                "family_fields", "distribution {family} needs {missing}",
                {"family": repr(self.distribution), "missing": ", ".join(missing),
                 "expected": f"fields {', '.join(need)}"})
        if self.probabilities is not None and self.distribution == "categorical":
            n = len(self.values or ())
            if len(self.probabilities) != n or abs(sum(self.probabilities) - 1.0) > 1e-9:
                raise PydanticCustomError(
                    "probabilities", "{k} probabilities summing to {total} for {n} values",
                    {"k": len(self.probabilities), "total": f"{sum(self.probabilities):.6g}",
                     "n": n, "expected": f"{n} shares summing to 1"})
        return self


class Sampler(_Strict):
    """Sampling method and size."""

    method: Literal["mc", "lhs", "sobol", "saltelli", "morris"] = Field(
        default="mc", description="sampling design: mc (random), lhs (Latin hypercube), "
        "sobol or saltelli (Sobol sequence; n a power of two), morris (trajectories)")
    n: int = Field(ge=1, le=10_000_000, description="sample size [-]: samples (mc, lhs), "
                   "base samples (sobol: n (d + 2) evaluations), trajectories (morris)")
    levels: int = Field(default=4, ge=2, le=32, description="grid levels of a Morris "
                        "design [-]")
    bootstrap: int = Field(default=200, ge=10, le=100_000, description="bootstrap resamples "
                           "of the indices' confidence intervals [-]")
    second_order: bool = Field(default=False, description="also compute second-order Sobol "
                               "indices (n (2d + 2) evaluations)")

    @model_validator(mode="after")
    def _power_of_two(self) -> Sampler:
        if self.method in ("sobol", "saltelli") and self.n & (self.n - 1):
            raise PydanticCustomError(
                "power_of_two", "n = {n} is not a power of two (Sobol sequences need one)",
                {"n": self.n, "expected": "n = 2^k, e.g. 64, 128, 256"})
        return self


class Execution(_Strict):
    """Where the evaluations run: joblib workers, or a dask scheduler address."""

    workers: int = Field(default=1, ge=1, le=1024, description="worker processes [-] "
                         "(1: in the running process)")
    #: samples per task (smaller: stored more often, so an interrupted run loses less)
    chunk_size: int | None = Field(
        default=None, ge=1, le=1_000_000, description="samples per task [-] (smaller: "
        "stored more often, so an interrupted run loses less); default sized by time")
    scheduler: str | None = Field(default=None, pattern=r"^(tcp|tls|inproc)://\S+$",
                                  description="a dask.distributed scheduler address "
                                  "(tcp://host:port) to run the evaluations on")


class SpikeType(_Strict):
    """One spike type ``Φs × hs`` (named as the paper does, e.g. ``20x14``)."""

    name: str | None = Field(default=None, description="label in tables and figures "
                             "(default: diameter x height in mm)")
    diameter: PositiveLength = Field(description="spike base diameter Φs")
    height: PositiveLength = Field(description="spike height hs")


class LengthSweep(_Strict):
    """Evenly spaced lengths from ``start`` to ``stop`` (``num`` points)."""

    start: PositiveLength = Field(description="first length")
    stop: PositiveLength = Field(description="last length")
    num: int = Field(ge=2, le=10_000, description="number of points [-]")


class RollerSpec(_Strict):
    """The roller pattern of a c_adh map (the diameter and spike type are swept)."""

    width: PositiveLength = Field(description="roller width (along its axis)")
    rows: int = Field(ge=3, le=200, description="spike rows around the roller [-]")
    spikes_per_row_odd: int = Field(ge=1, le=50, description="spikes in each odd row [-]")
    spikes_per_row_even: int = Field(ge=1, le=50, description="spikes in each even row [-]")
    phase: Angle = Field(default=0.0, description="angular phase of the spike pattern")
    front_cut_angle: Angle = Field(description="angle of the spikes' front cut face")
    back_cut_angle: Angle = Field(description="angle of the spikes' back cut face")


class CadhMapSpec(_Strict):
    """c_adh against trunk diameter for spike types and roller diameters (paper Fig. 11)."""

    roller: RollerSpec = Field(description="the roller's spike pattern")
    spike_types: list[SpikeType] = Field(min_length=1, description="spike types, one curve "
                                         "each")
    roller_diameters: list[PositiveLength] = Field(min_length=1, description="roller "
                                                   "diameters, one panel each")
    trunk_diameters: LengthSweep = Field(description="trunk diameters on the x axis")
    clamp_force: PositiveForce = Field(description="clamp force F_s of one roller")
    #: a clamp force above the spikes' capacity (drum on the trunk): fail, or saturate h0
    on_overload: Literal["raise", "saturate"] = Field(
        default="raise", description="a clamp force above the spikes' capacity (the drum on "
        "the trunk): fail (raise) or saturate the penetration h0 (saturate)")


class Case(_Strict):
    """One simulated case: a head (set + overrides), a drive, a feed speed, a trunk.

    ``drive`` names one of the simulator's drives (``headopt.sim.names.DRIVES``, checked
    when the study is validated). ``trunk`` names a trunk of ``headopt/data/trunks`` (e.g.
    ``paper_standard``) the case runs on instead of the study's tree population.
    """

    head: HeadRef | None = Field(default=None, description="the head (a set of "
                                 "headopt/data/heads with overrides and design values); "
                                 "default the study's")
    drive: str = Field(default="torque_limited", min_length=1, description="roller drive: "
                       "torque_limited, ideal or hydraulic")
    feed_speed: PositiveSpeed | None = Field(default=None, description="commanded feed "
                                             "speed; default the block's")
    fidelity: Literal["planar", "reduced"] | None = Field(
        default=None, description="simulator model; default the study's")
    trunk: str | None = Field(default=None, min_length=1, description="a trunk of "
                              "headopt/data/trunks (e.g. paper_standard) instead of the "
                              "study's trees")
    branch_sizing: Literal["peak", "mean"] | None = Field(
        default=None, description="on a named trunk: what its branches' force figure (the "
        "paper's 28 kN) sizes, each branch's peak cutting force or its mean over the cut; "
        "default the trunk file's force_reading")

    @model_validator(mode="after")
    def _sizing_needs_trunk(self) -> Case:
        if self.branch_sizing is not None and self.trunk is None:
            raise PydanticCustomError(
                "branch_sizing", "branch_sizing applies to a named trunk only; give the "
                "case a trunk (e.g. trunk: paper_standard) or remove branch_sizing", {})
        return self


class ConstantSensitivitySpec(_Strict):
    """Each uncited contact constant scaled by each factor, one at a time, on some cases.

    ``constants`` are names of ``headopt.sim.result.CONTACT_CONSTANTS`` (the simulator's
    contact constants) and the head's ``knife_friction`` and ``clamp_pressure.knife``
    (default: all of them); ``cases`` the cases re-run (on their trunk, or on the first
    ``stems`` trees of their population); ``factors`` multiply the nominal value.
    """

    cases: list[str] = Field(min_length=1, description="the cases re-run with each "
                             "constant scaled")
    constants: list[str] | None = Field(default=None, description="the constants scaled; "
                                        "default every uncited one")
    factors: list[Annotated[float, Field(gt=0)]] = Field(
        default=[0.5, 1.5], min_length=1, description="factors on the nominal value [-]")
    stems: int = Field(default=1, ge=1, description="stems of a population case re-run "
                       "[-]")


class SimulationSpec(_Strict):
    """Named simulation cases run on the same trees."""

    feed_speed: PositiveSpeed = Field(default=4.0, description="commanded feed speed of "
                                      "every case that gives none")
    dt: PositiveTime | None = Field(default=None, description="the simulator's fixed time "
                                    "step; default the model's own (planar 0.25 ms, "
                                    "reduced 1 ms)")
    cases: dict[str, Case] = Field(min_length=1, description="case name -> case; every case "
                                   "runs on the same trees")
    #: the case the others are compared with (default: the first)
    baseline: str | None = Field(default=None, description="the case the others are "
                                 "compared with; default the first")
    paper_reading: Literal["peak", "mean"] = Field(
        default="peak", description="which reading of the paper's 28 kN the paper "
        "comparison takes: the paper_standard cases of that branch_sizing are set beside "
        "the paper's figures")
    constant_sensitivity: ConstantSensitivitySpec | None = Field(
        default=None, description="each KPI's change when each uncited contact constant "
        "is scaled alone")

    @field_validator("cases")
    @classmethod
    def _case_names(cls, value: dict[str, Case]) -> dict[str, Case]:
        for key in value:
            if not _NAME_RE.match(key):
                raise PydanticCustomError("case_name", "case name {name} is not allowed",
                                          {"name": repr(key), "expected": STUDY_NAME_PATTERN})
        return value


class SampleSizeSpec(_Strict):
    """How many stems a comparison (or samples a Monte Carlo study) takes, said out loud.

    Every comparison states the smallest difference of each KPI it resolves at 80 %
    power (two-sided 5 %; :mod:`headopt.uq.power`) and the stems a difference would
    need: ``differences`` names that difference per KPI (default: half the resolvable
    one, rounded down). With ``target_half_width``, stems are added ``batch`` at a time
    (the same seed: the first stems are the same, and their stored runs are reused)
    until the 95 % interval of ``kpi`` is that narrow, or ``max`` stems are reached.
    """

    target_half_width: float | None = Field(default=None, gt=0, description=(
        "half-width of the 95 % interval to reach, in the KPI's own unit (the unit its "
        "name says; a share for a 0/1 KPI); none: the given size only"))
    kpi: str | None = Field(default=None, min_length=1, description=(
        "the KPI whose interval is targeted (default: the stall share, "
        "stall_probability, for a comparison; the first output for a Monte Carlo study)"))
    batch: int = Field(default=16, ge=1, le=100_000, description=(
        "stems (samples) added per batch [-]"))
    max: int = Field(default=512, ge=2, le=1_000_000, description=(
        "most stems (samples) the study may reach [-]"))
    differences: dict[str, float] = Field(default_factory=dict, description=(
        "KPI -> the difference (KPI unit) whose needed number of stems is stated; "
        "default half the resolvable one, rounded down to 1, 2 or 5 x 10^k"))

    @field_validator("differences")
    @classmethod
    def _positive_differences(cls, value: dict[str, float]) -> dict[str, float]:
        bad = {k: v for k, v in value.items() if not v > 0}
        if bad:
            raise PydanticCustomError("differences", "differences must be positive, got "
                                      "{bad}", {"bad": repr(bad), "expected": "KPI: value > 0"})
        return value


class ComparisonSpec(SimulationSpec):
    """Designs (heads) compared on the same trees: each a case of a simulation."""

    sample_size: SampleSizeSpec | None = Field(default=None, description=(
        "the differences whose needed stems are stated, and an optional target "
        "half-width reached by adding trees in batches"))


#: the UQ models a sensitivity block may name besides a plug-in ``package.module:function``
BUILTIN_MODELS = ("adhesion", "cutting_load", "stall", "simulator")


class SensitivitySpec(_Strict):
    """Which UQ model a Monte Carlo / Sobol / Morris study evaluates, at which fixed point.

    The models are the UQ layer's adapters of :mod:`headopt.uq.models`:

    - ``adhesion``: c_adh of a roller (``roller`` + ``roller_diameter`` + ``spike``, or the
      roller of the study's ``head``) at a ``clamp_force`` and ``trunk_diameter``;
    - ``cutting_load``: the cutting load of one branch (``branch_diameter``,
      ``insertion_angle``) by the ``knife`` of ``headopt/data/parameters/knives.yaml``;
    - ``stall``: both, and the stall margin of the feed: ``rollers`` times the feed
      capacity per roller (traction, capped by ``max_torque_per_roller`` over the roller
      radius; default the head's motor limit) against the branch's peak cutting load;
    - ``simulator``: the study's ``head`` simulated at its ``fidelity`` with ``drive`` on
      one generated tree per sample (the ``trees`` block's species and sweep class),
      through :func:`headopt.uq.models.simulator_model`; outputs are the simulator's
      KPIs. The tree seed comes from the sample's own stream (a new tree per sample,
      ``monte_carlo`` only), or, with ``tree_seed: {distribution: stems, pool: 64}``
      under ``uncertain``, is a stem of a pool grown from the study's seed (an input
      ``sobol`` and ``morris`` can rank; :mod:`headopt.study.kinds.tree_inputs`). The
      trees are as grown, or as harvested when ``trees.harvest`` says so (the same
      rule as a ``simulation`` study's).

    - ``package.module:function``: the user's own vectorised model (an ``(n, d)`` array
      of inputs to an ``(n,)`` or ``(n, k)`` array of outputs; the contract, with how
      inputs and outputs are named, is :mod:`headopt.uq.plugin`'s), imported and called
      on a probe sample when the study is validated.

    Inputs listed under ``uncertain`` replace the fixed values given here or in the
    material parameter set.
    """

    model: str = Field(min_length=1, max_length=300, description=(
        "the model evaluated: one of " + ", ".join(BUILTIN_MODELS) + ", or a plug-in "
        "'package.module:function' (a vectorised function of an (n, d) array of inputs "
        "in SI units, returning (n,) or (n, k) outputs)"))
    roller: RollerSpec | None = Field(default=None, description="roller pattern (adhesion, "
                                      "stall); default the study head's")
    roller_diameter: PositiveLength | None = Field(default=None,
                                                   description="roller diameter")
    spike: SpikeType | None = Field(default=None, description="spike type")
    trunk_diameter: PositiveLength | None = Field(default=None, description="trunk diameter "
                                                  "(unless sampled)")
    clamp_force: PositiveForce | None = Field(default=None, description="clamp force of one "
                                              "roller (unless sampled)")
    knife: str = Field(default="plain_knife", description="a knife of "
                       "headopt/data/parameters/knives.yaml")
    branch_diameter: PositiveLength | None = Field(default=None, description="branch "
                                                   "diameter (unless sampled)")
    insertion_angle: Angle | None = Field(default=None, description="branch insertion angle "
                                          "to the stem (unless sampled)")
    max_torque_per_roller: PositiveTorque | None = Field(
        default=None, description="motor torque limit per roller (stall); default the "
        "head's")
    rollers: int = Field(default=2, ge=1, le=8, description="driven rollers [-] (stall)")
    #: c_adh route of the UQ adapter: the law for every sample, or its tabulated equilibrium
    method: Literal["law", "table"] = Field(
        default="law", description="c_adh route: the law for every sample, or its "
        "tabulated equilibrium")
    #: simulator model: the roller drive (a name of ``headopt.sim.names.DRIVES``, checked
    #: when the study is validated) and the feed speed (unless sampled)
    drive: str = Field(default="torque_limited", min_length=1, description="roller drive of "
                       "the simulator model: torque_limited, ideal or hydraulic")
    feed_speed: PositiveSpeed | None = Field(default=None, description="feed speed of the "
                                             "simulator model (unless sampled)")
    #: report P(output > threshold) of every output, with a Wilson interval
    threshold: float | None = Field(default=None, description="report P(output > "
                                    "threshold) of every output, with a Wilson interval "
                                    "[output's unit]")
    sample_size: SampleSizeSpec | None = Field(default=None, description=(
        "monte_carlo only (sampler mc): the differences whose needed samples are stated, "
        "and an optional target half-width reached by adding samples in batches"))


class OptimisationSpec(_Strict):
    """A design optimisation (or robust optimisation) handed to :mod:`headopt.opt`."""

    problem: str = Field(default="reference", description="a design problem of "
                         "headopt/data/design")
    method: str = Field(default="ipopt", description="optimiser: ipopt, slsqp, "
                        "trust-constr or de")
    pareto_points: int = Field(default=0, ge=0, le=200, description="points of the Pareto "
                               "front [-] (0: none)")
    robust_measure: Literal["mean", "mean_minus_k_sd", "quantile"] = Field(
        default="mean", description="statistic of the robust objective over the scenarios")
    robust_k: float = Field(default=1.0, ge=0, description="k of mean_minus_k_sd [-]")
    robust_samples: int = Field(default=32, ge=2, le=100_000, description="scenarios of the "
                                "robust design [-]")
    integers: dict[str, int] | None = Field(default=None, description="values of the "
                                            "problem's integer variables (rows, spikes per "
                                            "row) the solves hold; default the reference's")


#: simulator KPIs a design study may target (per tree; ``stall_probability`` is 1 for a
#: stem that stalled the feed); the same names as :data:`headopt.opt.verify.KPI_SENSE`
SIMULATED_KPIS = ("stall_probability", "stalls", "energy_per_metre_kJ_m", "delimbing_time_s",
                  "delimbing_time_per_metre_s_m", "branches_uncut", "peak_roller_torque_Nm")
SimulatedKpi = Literal[SIMULATED_KPIS]  # type: ignore[valid-type]
#: KPIs the simulated design step may weight in its objective (means over the trees)
ObjectiveKpi = Literal["stall_probability", "energy_per_metre_kJ_m", "delimbing_time_s",
                       "delimbing_time_per_metre_s_m", "branches_uncut"]


class SimulatedDesignSpec(_Strict):
    """The simulated design step after the closed-form optimum (CMA-ES, ``cma``).

    Every candidate runs on the same ``trees`` as-harvested stems of ``species`` (root
    seed ``seed``, default the study's + 101: common random numbers) at ``fidelity``;
    the objective is ``sum w_k mean_k / mean_k(start)`` over ``objective`` (KPI ->
    weight) under the design problem's constraints and P(stall) <= ``stall_limit``.
    """

    trees: int = Field(default=64, ge=2, le=10_000, description="scenario trees every "
                       "candidate runs on [-]")
    species: str = Field(default="oak", description="species preset of the scenario trees")
    seed: int | None = Field(default=None, ge=0, lt=2**63, description="root seed of the "
                             "scenario trees; default the study's + 101")
    fidelity: Literal["reduced", "planar"] = Field(default="reduced",
                                                   description="simulator model")
    feed_speed: PositiveSpeed = Field(default=4.0, description="commanded feed speed")
    generations: int = Field(default=20, ge=1, le=10_000, description="CMA-ES generations "
                             "[-] (at most)")
    popsize: int | None = Field(default=None, ge=2, le=1000, description="CMA-ES population "
                                "[-]; default 4 + 3 ln(variables)")
    sigma0: float = Field(default=0.15, gt=0, le=1, description="initial CMA-ES step in the "
                          "unit box of the design variables [-]")
    objective: dict[ObjectiveKpi, float] = Field(  # type: ignore[valid-type]
        default_factory=lambda: {"energy_per_metre_kJ_m": 1.0,
                                 "delimbing_time_per_metre_s_m": 1.0,
                                 "stall_probability": 1.0}, min_length=1,
        description="KPI -> weight [-] of the objective sum w_k mean_k / mean_k(start)")
    stall_limit: float = Field(default=0.05, ge=0, le=1, description="largest simulated "
                               "P(stall) a design may have [-]")
    restarts: int = Field(default=0, ge=0, le=20, description="CMA-ES restarts after the "
                          "first run, each doubling the population (IPOP) [-]")
    retest_trees: int | None = Field(default=None, ge=0, le=10_000, description="fresh "
                                     "stems the winner must be better on before it is "
                                     "accepted [-]; default as many as trees, 0: no re-test")
    retest_seed: int | None = Field(default=None, ge=0, lt=2**63, description="root seed of "
                                    "the fresh stems; default the study's + 211")
    retest_fidelity: Literal["reduced", "planar"] | None = Field(
        default=None, description="simulator model of the re-test; default the step's")
    retest_dt: PositiveTime | None = Field(default=None, description="time step of the "
                                               "re-test; default the simulator's")
    dt: PositiveTime | None = Field(default=None, description="time step of the "
                                        "step's runs; default the simulator's")

    @field_validator("objective")
    @classmethod
    def _weights(cls, value: dict[str, float]) -> dict[str, float]:
        bad = {k: w for k, w in value.items() if not w >= 0}
        if bad or not any(w > 0 for w in value.values()):
            raise PydanticCustomError("weights", "objective weights must be >= 0 with one "
                                      "> 0, got {value}", {"value": repr(value),
                                                           "expected": "KPI: weight >= 0"})
        return value


class VerificationSpec(_Strict):
    """The reference and the optimum on a fresh held-out population, planar model.

    The optimum is "confirmed" when its stall share (the study's ``stall_outcome``) has
    a one-sided Clopper-Pearson upper bound at ``conf_level`` ``<= stall_limit`` on the
    held-out stems and none of the ``targets`` (they must be stated) got significantly
    worse: a target pinned at a limit in both designs (peak roller torque at the drive's
    limit) is reported and left out of the decision. ``seed`` (default the study's + 7919) must
    differ from the simulated step's, so the trees are held out.
    """

    targets: list[SimulatedKpi] = Field(  # type: ignore[valid-type]
        min_length=1, description="the KPIs none of which may get worse for the optimum to "
        "be confirmed")
    trees: int = Field(default=64, ge=2, le=10_000, description="held-out trees [-]")
    species: str = Field(default="oak", description="species preset of the held-out trees")
    seed: int | None = Field(default=None, ge=0, lt=2**63, description="root seed of the "
                             "held-out trees; default the study's + 7919")
    fidelity: Literal["planar", "reduced"] = Field(default="planar",
                                                   description="simulator model")
    feed_speed: PositiveSpeed = Field(default=4.0, description="commanded feed speed")
    #: the simulator's time step (None: the model's default, planar 0.25 ms, reduced 1 ms)
    dt: PositiveTime | None = Field(default=None, description="the simulator's fixed time "
                                    "step; default the model's own (planar 0.25 ms, "
                                    "reduced 1 ms)")
    conf_level: float = Field(default=0.95, gt=0.5, lt=1, description="confidence level of "
                              "the paired intervals and of the stall share's one-sided "
                              "bound [-]")
    stall_limit: float | None = Field(default=None, gt=0, lt=1, description="the stall "
                                      "share alpha the optimum must be shown below (one-"
                                      "sided Clopper-Pearson upper bound) [-]; default the "
                                      "robust study's alpha, else the simulated design "
                                      "step's stall_limit, else 0.05")

    @field_validator("targets")
    @classmethod
    def _distinct(cls, value: list[str]) -> list[str]:
        if len(set(value)) != len(value):
            raise PydanticCustomError("repeated", "targets repeat: {value}",
                                      {"value": repr(value), "expected": "each KPI once"})
        return value


#: how a parameter study places its designs
class Study(_Strict):
    """A whole study file."""

    name: str = Field(description="the study's name: its report folder, "
                      "reports/<name>/ (letters, digits, '_' and '-')")
    description: str = Field(default="", description="what the study shows (the report's "
                             "first paragraph)")
    kind: Literal[KINDS] = Field(  # type: ignore[valid-type]
        description="what the study does; it reads the block of its kind")
    seed: int = Field(ge=0, lt=2**63, description="root seed of every random draw (trees, "
                      "samples), recorded in every output")
    head: HeadRef | None = Field(default=None, description="the head: a set of "
                                 "headopt/data/heads with overrides and design values")
    knife: SetRef | None = Field(default=None, description="a knife of "
                                 "headopt/data/parameters/knives.yaml with overrides")
    parameters: SetRef = Field(default=SetRef(set="paper_reference"), description="wood and "
                               "cutting parameters: a set of headopt/data/parameters")
    trees: TreePopulation | None = Field(default=None, description="the generated trees fed "
                                         "through the head")
    uncertain: dict[str, UncertainInputSpec] = Field(
        default_factory=dict, description="input name -> its distribution (sensitivity "
        "kinds)")
    fidelity: Literal["analytic", "reduced", "planar"] = Field(
        default="analytic", description="model: the closed forms (analytic) or a simulator")
    sampler: Sampler | None = Field(default=None, description="sampling design and size "
                                    "(sensitivity kinds)")
    outputs: list[str] = Field(default_factory=list, description="outputs analysed; default "
                               "every output of the model")
    execution: Execution = Field(default=Execution(), description="where the evaluations "
                                 "run")
    cadh_map: CadhMapSpec | None = Field(default=None, description="the block of a cadh_map "
                                         "study")
    simulation: SimulationSpec | None = Field(default=None, description="the block of a "
                                              "simulation study")
    comparison: ComparisonSpec | None = Field(default=None, description="the block of a "
                                              "design_comparison study")
    sensitivity: SensitivitySpec | None = Field(default=None, description="the block of a "
                                                "monte_carlo, sobol or morris study")
    optimisation: OptimisationSpec | None = Field(default=None, description="the block of an "
                                                  "optimisation or robust_optimisation study")
    simulated_design: SimulatedDesignSpec | None = Field(
        default=None, description="the simulated design step after the closed-form optimum "
        "(optimisation kinds)")
    verification: VerificationSpec | None = Field(
        default=None, description="the reference and the optimum on held-out trees "
        "(optimisation kinds)")
    parameter_study: ParameterStudySpec | None = Field(
        default=None, description="the block of a parameter_study study")
    stall_outcome: Literal[STALL_OUTCOMES] = Field(  # type: ignore[valid-type]
        default="cannot_process", description="what 'the stem stalls' means for the study's "
        "UQ, optimisation, robust design and verification: cannot_process (the head does "
        "not feed the stem to its end after its re-attacks) or first_attack (the first "
        "attack stalled)")

    @field_validator("name")
    @classmethod
    def _safe_name(cls, value: str) -> str:
        if not _NAME_RE.match(value):
            raise PydanticCustomError(
                "study_name",
                "study name {name} is not allowed: it names the report folder and may "
                "hold only letters, digits, '_' and '-' (no '/', '..' or spaces)",
                {"name": repr(value), "expected": "a name matching " + STUDY_NAME_PATTERN})
        return value

    @model_validator(mode="after")
    def _held_out(self) -> Study:
        if self.verification is not None and self.simulated_design is not None:
            a = self.simulated_design.seed if self.simulated_design.seed is not None \
                else self.seed + 101
            b = self.verification.seed if self.verification.seed is not None \
                else self.seed + 7919
            if a == b and self.simulated_design.species == self.verification.species:
                raise PydanticCustomError(
                    "held_out", "the verification trees (seed {seed}) are the simulated "
                    "step's: they would not be held out", {"seed": b,
                                                           "expected": "another seed"})
        return self

    def block(self) -> BaseModel | None:
        """The kind-specific block of this study (``cadh_map``, ``simulation``...)."""
        return getattr(self, BLOCK_OF_KIND[self.kind])
