"""Model adapters: the force laws and the simulator as UQ models.

Analytic models (vectorised over samples, built on :mod:`headopt.laws`; no law is
re-implemented here, only called):

- :func:`adhesion_model` — c_adh of a roller (``adhesion_coefficient_batch``), or, with
  ``method="table"``, from the roller's :class:`headopt.head.performance.AdhesionTable`
  (the one c_adh table of the project, the simulator's too) at the trunk diameter: the
  law's clamp equilibrium solved once on 4096 values of ΣA_t = F_s/σ⊥ up to the spikes'
  capacity, then interpolated in F_s/σ⊥ by the table's rule (c_adh depends on the clamp
  force and σ⊥ only through that ratio): much faster, relative error below 1e-4 against
  the exact route (5.1e-5 measured; see the tests);
- :func:`cutting_load_model` — peak and mean cutting force and cut energy of a branch
  (``cutting_force``, ``cut_energy``; the peak by
  :func:`headopt.head.performance.peak_cutting_force`, the one peak search of every
  layer);
- :func:`stall_model` — both, and the stall margin of the feed: the rollers' feed
  capacity (traction ``c_adh·F_s`` per roller, capped by the motor torque over the
  effective roller radius) against the branch's peak force, all from
  :mod:`headopt.head.performance`.

Simulator adapter: :func:`simulator_model` runs ``headopt.sim.simulate`` on a tree of
``headopt.trees.generate_tree`` per sample (a :class:`~headopt.uq.PointModel`; the reduced
model runs a chunk of samples at once, a :class:`~headopt.uq.VectorModel` on
:func:`headopt.sim.batch.simulate_many`); a simulation that raises or reports
``ok = False`` is a failed sample with its reason.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import asdict, fields
from typing import Any

import numpy as np

from headopt.head import load_head, performance
from headopt.laws.delimbing import (
    CuttingCoefficients,
    branch_section_axes,
    cut_energy,
    cutting_coefficients,
)
from headopt.laws.feeding import adhesion_coefficient_batch, spike_clamp_capacity
from headopt.params import UnknownNameError, load_parameter_set

# The simulator's KPIs for every drive, and those only the ``hydraulic`` drive reports
# (absent from the other drives' models, not NaN: in a UQ frame NaN marks a failed sample)
from headopt.sim.names import HYDRAULIC_KPI_NAMES as HYDRAULIC_SIMULATOR_OUTPUTS
from headopt.sim.names import KPI_NAMES as SIMULATOR_OUTPUTS
from headopt.sim.names import PER_METRE_KPI_NAMES
from headopt.trees import HarvestRule, generate_tree
from headopt.uq.execution import (
    FAILURE_KEY,
    EvaluationFailure,
    PointModel,
    VectorModel,
    failure_reason,
)

__all__ = ["adhesion_model", "cutting_load_model", "stall_model", "simulator_model",
           "ADHESION_OUTPUTS", "CUTTING_OUTPUTS", "STALL_OUTPUTS", "SIMULATOR_OUTPUTS",
           "HYDRAULIC_SIMULATOR_OUTPUTS", "simulator_outputs", "HARVEST_INPUTS"]

ADHESION_OUTPUTS = ("c_adh", "max_feed_force_N", "reference_depth_m", "body_contact")
CUTTING_OUTPUTS = ("peak_force_N", "peak_penetration_m", "mean_force_N", "cut_energy_J")
STALL_OUTPUTS = ("c_adh", "peak_force_N", "feed_capacity_N", "stall_margin_N", "stall",
                 "drive_radius_m")
_ROLLER_PREFIX = "roller."


def _column(inputs: Mapping[str, np.ndarray], defaults: Mapping[str, Any], name: str,
            n: int) -> np.ndarray:
    value = inputs[name] if name in inputs else defaults[name]
    return np.broadcast_to(np.asarray(value, dtype=float), (n,))


def _length(inputs: Mapping[str, np.ndarray]) -> int:
    for v in inputs.values():
        return int(np.shape(v)[0])
    raise ValueError("the model received no inputs")


def _screen(checks: list[tuple[str, np.ndarray, float, float, bool]], n: int
            ) -> tuple[np.ndarray, np.ndarray]:
    """Rows outside the laws' domains: ``(valid mask, reasons)``, without raising.

    Each check is ``(name, values, low, high, low_inclusive)``; a value must lie in
    ``(low, high]`` (``[low, high]`` when ``low_inclusive``). The laws raise on such
    inputs; screening them here records each sample's reason and keeps the other
    samples of the chunk vectorised.
    """
    reasons = np.full(n, None, dtype=object)
    for name, values, low, high, inclusive in checks:
        below = values < low if inclusive else values <= low
        bad = below | (values > high) | ~np.isfinite(values)
        for i in np.flatnonzero(bad & (reasons == None)).tolist():  # noqa: E711
            side = ">=" if inclusive else ">"
            reasons[i] = (f"input {name} = {float(values[i])!r} outside the law's domain "
                          f"({side} {low:g}" + (f", <= {high:g})" if np.isfinite(high) else ")"))
    return np.equal(reasons, None), reasons


def _run_valid(function, valid: np.ndarray, reasons: np.ndarray, n: int,
               outputs: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Call ``function(index)`` on the valid rows only; NaN and a reason elsewhere."""
    out = {k: np.full(n, np.nan) for k in outputs}
    if valid.any():
        res = function(np.flatnonzero(valid))
        for k in outputs:
            out[k][valid] = res[k]
    if not valid.all():
        out["failure_reason"] = reasons
    return out


def _roller_fields(roller) -> dict[str, Any]:
    return {f.name: getattr(roller, f.name) for f in fields(roller) if f.name != "stud"}


def _check_defaults(defaults: Mapping[str, Any], allowed: tuple[str, ...], what: str) -> None:
    for k in defaults:
        if k not in allowed:
            raise UnknownNameError(f"fixed input of the {what} model", k, allowed)


class _AdhesionFunction:
    """Picklable vectorised c_adh (module-level so loky and dask can ship it)."""

    def __init__(self, roller, defaults: Mapping[str, Any], method: str, points: int) -> None:
        self.roller = roller
        self.defaults = dict(defaults)
        self.method = method
        self.points = points
        self._tables: dict[float, performance.AdhesionTable] = {}

    def __call__(self, inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        n = _length(inputs)
        fs = _column(inputs, self.defaults, "clamp_force", n)
        trunk_diameter = _column(inputs, self.defaults, "trunk_diameter", n)
        sp = _column(inputs, self.defaults, "stress_perpendicular", n)
        sq = _column(inputs, self.defaults, "stress_parallel", n)
        overrides = {k[len(_ROLLER_PREFIX):]: np.asarray(v, dtype=float)
                     for k, v in inputs.items() if k.startswith(_ROLLER_PREFIX)}
        valid, reasons = _screen([("clamp_force", fs, 0.0, np.inf, False),
                                  ("trunk_diameter", trunk_diameter, 0.0, np.inf, False),
                                  ("stress_perpendicular", sp, 0.0, np.inf, False),
                                  ("stress_parallel", sq, 0.0, np.inf, False)], n)
        if self.method == "table":
            if overrides or np.unique(trunk_diameter).size != 1:
                raise ValueError("adhesion_model(method='table') needs a fixed roller and a "
                                 "fixed trunk diameter; use method='law'")
            key = float(trunk_diameter[0])
            if key not in self._tables:
                # loads uniform up to the spikes' capacity (the last node saturated, so
                # the table's F_e,max held beyond it is the law's own)
                capacity = float(spike_clamp_capacity(key, self.roller, 1.0))
                self._tables[key] = performance.adhesion_table(
                    self.roller, key, capacity * np.linspace(0.0, 1.0, self.points)[1:],
                    reference_stress=1.0)
            table = self._tables[key]

            def run(ix):
                res = table.state(key, fs[ix], sp[ix], sq[ix])
                return {"c_adh": res.adhesion_coefficient,
                        "max_feed_force_N": res.max_feed_force,
                        "reference_depth_m": res.reference_depth,
                        "body_contact": res.body_contact.astype(float)}
        else:
            def run(ix):
                design = _roller_fields(self.roller) | {k: v[ix] for k, v in overrides.items()}
                res = adhesion_coefficient_batch(fs[ix], trunk_diameter[ix], design, sp[ix], sq[ix])
                return {"c_adh": res.adhesion_coefficient,
                        "max_feed_force_N": res.max_feed_force,
                        "reference_depth_m": res.reference_depth,
                        "body_contact": res.body_contact.astype(float)}
        return _run_valid(run, valid, reasons, n, ADHESION_OUTPUTS)


def adhesion_model(roller, *, defaults: Mapping[str, float] | None = None,
                   method: str = "law", table_points: int = 4097) -> VectorModel:
    """c_adh of a roller as a vectorised UQ model.

    Inputs (sampled, or fixed in ``defaults``): ``stress_perpendicular`` [Pa],
    ``stress_parallel`` [Pa], ``clamp_force`` (per roller) [N], ``trunk_diameter`` [m];
    design tolerances as ``roller.<field>`` inputs (e.g. ``roller.spike_height`` [m]).

    Parameters
    ----------
    roller : headopt.laws.feeding.RollerGeometry
        Nominal roller.
    defaults : mapping, optional
        Fixed values (SI) of inputs that are not sampled.
    method : {"law", "table"}
        ``law``: the exact batch route of the law for every sample; ``table``: the law's
        clamp equilibrium tabulated once per trunk diameter over F_s/σ⊥, then
        interpolated (fixed roller and trunk diameter only): a one-row
        :class:`headopt.head.performance.AdhesionTable`.
    table_points : int
        Points of the table's load grid, uniform from 0 to the spikes' capacity; the
        zero load is not a node (c_adh is held below the first one) [-].

    Returns
    -------
    VectorModel
        Outputs ``c_adh`` [-], ``max_feed_force_N`` [N], ``reference_depth_m`` [m],
        ``body_contact`` (1 where the clamp force exceeds the spikes' capacity).
    """
    names = ("stress_perpendicular", "stress_parallel", "clamp_force", "trunk_diameter")
    defaults = dict(defaults or {})
    _check_defaults(defaults, names, "adhesion")
    if method not in ("law", "table"):
        raise ValueError(f"method must be 'law' or 'table', got {method!r}")
    function = _AdhesionFunction(roller, defaults, method, int(table_points))
    params = {"roller": _roller_fields(roller), "defaults": defaults, "method": method}
    if method == "table":
        params["table_points"] = int(table_points)
    return VectorModel(function, ADHESION_OUTPUTS, name="headopt.uq.models.adhesion",
                       parameters=params,
                       required=tuple(k for k in names if k not in defaults))


_CUT_NAMES = ("cutting_coefficient_x", "cutting_coefficient_z", "cutting_coefficient_edge",
              "branch_diameter", "insertion_angle", "moisture_ratio")


class _CuttingFunction:
    """Picklable vectorised cutting load of a branch."""

    def __init__(self, knife, defaults: Mapping[str, Any],
                 moisture: Mapping[str, float] | None, peak_points: int,
                 peak_iterations: int) -> None:
        self.knife = knife
        self.defaults = dict(defaults)
        self.moisture = dict(moisture) if moisture else None
        self.peak_points = peak_points
        self.peak_iterations = peak_iterations

    def coefficients(self, inputs, n):
        k = [_column(inputs, self.defaults, name, n) for name in _CUT_NAMES[:3]]
        if "moisture_ratio" in inputs or "moisture_ratio" in self.defaults:
            if self.moisture is None:
                raise ValueError("moisture_ratio is an input but the cutting-load model has no "
                                 "moisture parameters (pass moisture={...})")
            params = dict(self.moisture) | dict(zip(_CUT_NAMES[:3], k, strict=True))
            return cutting_coefficients(_column(inputs, self.defaults, "moisture_ratio", n),
                                        params)
        return CuttingCoefficients(*k)

    def loads(self, inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        n = _length(inputs)
        cols = {k: _column(inputs, self.defaults, k, n) for k in _CUT_NAMES
                if k in inputs or k in self.defaults}
        checks = [(k, cols[k], 0.0, np.inf, True) for k in _CUT_NAMES[:3]]
        checks += [("branch_diameter", cols["branch_diameter"], 0.0, np.inf, False),
                   ("insertion_angle", cols["insertion_angle"], 0.0, np.pi - 1e-12, False)]
        if "moisture_ratio" in cols:
            checks.append(("moisture_ratio", cols["moisture_ratio"], 0.0, np.inf, True))
        valid, reasons = _screen(checks, n)
        return _run_valid(lambda ix: self._loads({k: v[ix] for k, v in cols.items()}),
                          valid, reasons, n, CUTTING_OUTPUTS)

    def _loads(self, inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        n = _length(inputs)
        coeff = self.coefficients(inputs, n)
        a_par, a_perp = branch_section_axes(inputs["branch_diameter"], inputs["insertion_angle"])
        a_par = np.asarray(a_par, dtype=float)
        a_perp = np.asarray(a_perp, dtype=float)
        peak, p_peak = performance.peak_cutting_force(a_par, a_perp, self.knife, coeff,
                                                      points=self.peak_points,
                                                      iterations=self.peak_iterations)
        energy = np.asarray(cut_energy(a_par, a_perp, self.knife, coeff), dtype=float)
        return {"peak_force_N": peak, "peak_penetration_m": p_peak,
                "mean_force_N": energy / a_par, "cut_energy_J": energy}

    def __call__(self, inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        return self.loads(inputs)

    def validate(self, names: set[str]) -> None:
        """Raise if ``moisture_ratio`` is sampled but no moisture parameters were given."""
        if ("moisture_ratio" in names or "moisture_ratio" in self.defaults) and \
                self.moisture is None:
            raise ValueError("the inputs include moisture_ratio but the cutting-load model "
                             "has no moisture parameters: pass moisture= (a mapping with "
                             "reference_moisture_ratio, dry_to_green_ratio, "
                             "fibre_saturation_moisture, e.g. the calibrated parameter set), "
                             "or drop moisture_ratio from the inputs")


def _knife_params(knife) -> dict[str, Any]:
    return asdict(knife) if hasattr(knife, "__dataclass_fields__") else {"knife": repr(knife)}


def cutting_load_model(knife, *, defaults: Mapping[str, float] | None = None,
                       moisture: Mapping[str, float] | None = None,
                       peak_points: int = performance.PEAK_GRID_POINTS,
                       peak_iterations: int = performance.PEAK_ITERATIONS) -> VectorModel:
    """Cutting load of a branch (paper Eq. 3-4) as a vectorised UQ model.

    Inputs (sampled, or fixed in ``defaults``): ``cutting_coefficient_x`` [Pa],
    ``cutting_coefficient_z`` [Pa], ``cutting_coefficient_edge`` [N/m] (the joint k group
    of the calibrated set, at the reference moisture), ``branch_diameter`` [m],
    ``insertion_angle`` [rad], and optionally ``moisture_ratio`` [-] (then the k's are
    scaled by the law's moisture model with the ``moisture`` parameters).

    Parameters
    ----------
    knife : headopt.laws.delimbing.KnifeGeometry
        The knife.
    defaults : mapping, optional
        Fixed values (SI) of inputs that are not sampled.
    moisture : mapping, optional
        ``reference_moisture_ratio``, ``dry_to_green_ratio``,
        ``fibre_saturation_moisture`` for ``headopt.laws.delimbing.cutting_coefficients``.
    peak_points : int
        Grid points (uniform in the ellipse angle) of the peak search [-] (≥ 5).
    peak_iterations : int
        Golden-section steps refining the peak between the grid points around the best
        one [-]. The search is :func:`headopt.head.performance.peak_cutting_force`.

    Returns
    -------
    VectorModel
        Outputs ``peak_force_N`` [N] (the law evaluated at ``peak_penetration_m``),
        ``peak_penetration_m`` [m], ``mean_force_N`` (energy / Φ//) [N],
        ``cut_energy_J`` [J].
    """
    defaults = dict(defaults or {})
    _check_defaults(defaults, _CUT_NAMES, "cutting-load")
    if peak_points < 5:
        raise ValueError(f"peak_points must be >= 5, got {peak_points!r}")
    function = _CuttingFunction(knife, defaults, moisture, int(peak_points),
                                int(peak_iterations))
    required = tuple(k for k in _CUT_NAMES[:5] if k not in defaults)
    return VectorModel(function, CUTTING_OUTPUTS, name="headopt.uq.models.cutting_load",
                       parameters={"knife": _knife_params(knife), "defaults": defaults,
                                   "moisture": dict(moisture or {}),
                                   "peak_points": int(peak_points),
                                   "peak_iterations": int(peak_iterations)},
                       required=required, validate=function.validate)


class _StallFunction:
    """Picklable stall margin: feed capacity of the rollers against the branch's peak load."""

    def __init__(self, adhesion: _AdhesionFunction, cutting: _CuttingFunction, rollers: int,
                 max_torque: float) -> None:
        self.adhesion = adhesion
        self.cutting = cutting
        self.rollers = rollers
        self.max_torque = max_torque

    def drive_radius(self, inputs: Mapping[str, np.ndarray], depth: np.ndarray) -> np.ndarray:
        """Effective roller radius per sample [m] (NaN where the depth is not finite).

        :func:`headopt.head.performance.effective_roller_radius` at the sample's depth.
        """
        n = depth.shape[0]
        roller = _roller_fields(self.adhesion.roller)
        roller |= {k[len(_ROLLER_PREFIX):]: _column(inputs, {}, k, n)
                   for k in inputs if k.startswith(_ROLLER_PREFIX)}
        roller = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,))
                  for k, v in performance.roller_fields(roller).items()}
        ok = np.isfinite(depth) & (depth > 0)
        out = np.full(n, np.nan)
        if ok.any():
            out[ok] = performance.effective_roller_radius(
                np.minimum(depth[ok], roller["spike_height"][ok]),
                {k: v[ok] for k, v in roller.items()})
        return out

    def __call__(self, inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        feed = self.adhesion(inputs)
        cut = self.cutting(inputs)
        radius = self.drive_radius(inputs, np.asarray(feed["reference_depth_m"], dtype=float))
        capacity = self.rollers * performance.feed_capacity(feed["max_feed_force_N"],
                                                            self.max_torque, radius)
        margin = performance.stall_margin(cut["peak_force_N"], feed["max_feed_force_N"],
                                          self.max_torque, radius, self.rollers)
        out = {"c_adh": feed["c_adh"], "peak_force_N": cut["peak_force_N"],
               "feed_capacity_N": capacity, "stall_margin_N": margin,
               "drive_radius_m": radius,
               "stall": np.where(np.isfinite(margin), (margin < 0).astype(float), np.nan)}
        why = [a or b for a, b in zip(feed.get("failure_reason", [None] * len(margin)),
                                      cut.get("failure_reason", [None] * len(margin)),
                                      strict=True)]
        if any(why):
            out["failure_reason"] = np.asarray(why, dtype=object)
        return out


def stall_model(roller, knife, *, max_torque_per_roller: float, rollers: int = 2,
                defaults: Mapping[str, float] | None = None,
                moisture: Mapping[str, float] | None = None, method: str = "law",
                peak_points: int = performance.PEAK_GRID_POINTS) -> VectorModel:
    """Stall of the feed in one branch: roller feed capacity against the peak cutting load.

    Per roller the feed force is limited by traction, ``F_e,max = c_adh·F_s`` (the law),
    and by the motor, ``T_max / r_drive`` with r_drive the effective roller radius at
    the sample's spike depth (:func:`headopt.head.performance.effective_roller_radius`,
    roller axis to the centre of the embedded front surface, the paper's rule); the feed
    stalls when ``rollers`` times that is below the branch's peak cutting force
    (:func:`headopt.head.performance.stall_margin`). Inputs: those of
    :func:`adhesion_model` and :func:`cutting_load_model`.

    Parameters
    ----------
    roller : headopt.laws.feeding.RollerGeometry
        Roller (all rollers alike).
    knife : headopt.laws.delimbing.KnifeGeometry
        Knife meeting the branch.
    max_torque_per_roller : float
        Motor torque limit per roller [N·m].
    rollers : int
        Number of driven rollers [-].
    defaults : mapping, optional
        Fixed inputs (SI).
    moisture : mapping, optional
        Moisture parameters of the k's (see :func:`cutting_load_model`).
    method : {"law", "table"}
        c_adh route (see :func:`adhesion_model`).
    peak_points : int
        Peak search grid [-].

    Returns
    -------
    VectorModel
        Outputs ``c_adh`` [-], ``peak_force_N`` [N], ``feed_capacity_N`` [N],
        ``stall_margin_N`` [N] (negative: stall), ``stall`` (1 or 0), ``drive_radius_m``
        [m].
    """
    defaults = dict(defaults or {})
    ad_names = ("stress_perpendicular", "stress_parallel", "clamp_force", "trunk_diameter")
    _check_defaults(defaults, ad_names + _CUT_NAMES, "stall")
    ad = adhesion_model(roller, defaults={k: v for k, v in defaults.items() if k in ad_names},
                        method=method)
    cut = cutting_load_model(knife, defaults={k: v for k, v in defaults.items()
                                              if k in _CUT_NAMES},
                             moisture=moisture, peak_points=peak_points)
    if not max_torque_per_roller > 0 or rollers < 1:
        raise ValueError("max_torque_per_roller must be > 0 and rollers >= 1, got "
                         f"{max_torque_per_roller!r}, {rollers!r}")
    function = _StallFunction(ad.function, cut.function, int(rollers),
                              float(max_torque_per_roller))
    return VectorModel(function, STALL_OUTPUTS, name="headopt.uq.models.stall",
                       parameters={"adhesion": ad.parameters, "cutting": cut.parameters,
                                   "rollers": int(rollers),
                                   "max_torque_per_roller": float(max_torque_per_roller)},
                       required=ad.required + cut.required, validate=cut.validate)


_TREE_INPUTS = ("species", "sweep_class", "tree_seed")
_PRESSURE_PREFIX = "clamp_pressure."
_HARVEST_PREFIX = "harvest."
#: the harvest rule's fields an input ``harvest.<name>`` [m] may set, per sample
#: (:class:`headopt.trees.HarvestRule`: where the operator tops the stem, how long its logs)
HARVEST_INPUTS = {"top_diameter": "top_diameter_m",
                  "crown_break_branch_diameter": "crown_break_branch_diameter_m",
                  "log_length": "log_length_m"}


def _harvest_changes(values: Mapping[str, Any]) -> dict[str, float]:
    """``harvest.<name>`` inputs as changes of the rule's fields (SI)."""
    changes = {}
    for key in [k for k in values if k.startswith(_HARVEST_PREFIX)]:
        name = key[len(_HARVEST_PREFIX):]
        if name not in HARVEST_INPUTS:
            raise UnknownNameError("harvest-rule input", key,
                                   [_HARVEST_PREFIX + n for n in HARVEST_INPUTS])
        changes[HARVEST_INPUTS[name]] = float(values[key])
    return changes


class _SimulatorFunction:
    """Picklable per-sample simulation: tree from the sample's inputs, then simulate."""

    def __init__(self, head, fidelity: str, drive: str, defaults: Mapping[str, Any],
                 outputs: tuple[str, ...], simulate: Callable | None,
                 make_tree: Callable | None, params: Any, tree_options: Mapping[str, Any],
                 options: Mapping[str, Any]) -> None:
        self.head = head
        self.fidelity = fidelity
        self.drive = drive
        self.defaults = dict(defaults)
        self.outputs = outputs
        self.simulate = simulate
        self.make_tree = make_tree
        self.params = params
        self.tree_options = dict(tree_options)
        self.options = dict(options)
        self._cache: dict[str, Any] = {}

    def _resolved(self):
        if "head" not in self._cache:
            head = self.head
            if isinstance(head, str):
                head = load_head(head)
            params = self.params
            if isinstance(params, str):
                params = load_parameter_set(params)
            self._cache["head"] = head
            self._cache["params"] = dict(params) if params is not None else {}
        return self._cache["head"], self._cache["params"]

    def validate(self, names: set[str]) -> None:
        """Raise if ``harvest.<name>`` inputs are misspelt or the trees have no rule."""
        harvest = sorted(n for n in set(names) | set(self.defaults)
                         if n.startswith(_HARVEST_PREFIX))
        _harvest_changes(dict.fromkeys(harvest, 0.0))
        if harvest and not isinstance(self.tree_options.get("harvest"), HarvestRule):
            raise ValueError(f"inputs {harvest} change the harvest rule per sample, but the "
                             "trees are not harvested (tree_options['harvest'] must be a "
                             "HarvestRule)")

    def _sample(self, inputs: Mapping[str, Any]) -> tuple[Any, Any, dict[str, Any], float]:
        """A sample's head, tree, parameters and feed speed [m/s]."""
        values = self.defaults | dict(inputs)
        make_tree = self.make_tree if self.make_tree is not None else generate_tree
        head, base = self._resolved()
        tree_kwargs = dict(self.tree_options)
        if "sweep_class" in values:
            tree_kwargs["sweep_class"] = values["sweep_class"]
        harvest = _harvest_changes(values)
        if harvest:
            tree_kwargs["harvest"] = dataclasses.replace(tree_kwargs["harvest"], **harvest)
        tree = make_tree(values.get("species", "oak"), int(values["tree_seed"]), **tree_kwargs)
        for key in [k for k in values if k.startswith(_PRESSURE_PREFIX)]:
            head = head.with_cylinder_pressure(key[len(_PRESSURE_PREFIX):], float(values[key]))
        params = base | {k: float(v) for k, v in values.items()
                         if k not in _TREE_INPUTS and k != "feed_speed"
                         and not k.startswith((_PRESSURE_PREFIX, _HARVEST_PREFIX))}
        return head, tree, params, float(values["feed_speed"])

    def _kpis(self, result) -> dict[str, float]:
        """The outputs of a sample's simulation (raises :class:`EvaluationFailure`)."""
        if not getattr(result, "ok", False):
            raise EvaluationFailure(f"simulation failed: {getattr(result, 'failure_reason', '')}")
        kpis = result.kpis
        missing = [k for k in self.outputs if k not in kpis]
        if missing:
            raise EvaluationFailure(f"simulation returned no KPI(s) {missing}")
        return {k: float(kpis[k]) for k in self.outputs}

    def __call__(self, inputs: Mapping[str, Any]) -> dict[str, float]:
        simulate = self.simulate
        if simulate is None:
            # the simulator (pymunk, numba kernels: ~0.4 s to import) loads on the first
            # simulated sample, not with every analytic UQ model
            from headopt.sim import simulate
        head, tree, params, speed = self._sample(inputs)
        result = simulate(head, tree, feed_speed=speed, fidelity=self.fidelity,
                          drive=self.drive, params=params, **self.options)
        return self._kpis(result)


class _SimulatorBatch:
    """Picklable chunk of simulations: its samples' trees, then the reduced model on all.

    All of them at once (:func:`headopt.sim.batch.simulate_many`); per sample the outputs
    of :class:`_SimulatorFunction`, a failed sample's reason under :data:`FAILURE_KEY`.
    """

    def __init__(self, one: _SimulatorFunction) -> None:
        self.one = one

    def __call__(self, inputs: Mapping[str, np.ndarray]) -> dict[str, Any]:
        from headopt.sim.batch import simulate_many  # the simulator loads on first use

        one = self.one
        n = len(next(iter(inputs.values()))) if inputs else 0
        reasons: list[str | None] = [None] * n
        out = {k: np.full(n, np.nan) for k in one.outputs}
        samples, rows = [], []
        for i in range(n):
            try:
                samples.append(one._sample({k: _item(v[i]) for k, v in inputs.items()}))
                rows.append(i)
            except Exception as exc:  # noqa: BLE001 - a failed sample, not a failed chunk
                reasons[i] = failure_reason(exc)
        results = simulate_many([s[0] for s in samples], [s[1] for s in samples],
                                feed_speed=[s[3] for s in samples], drive=one.drive,
                                params=[s[2] for s in samples], **one.options)
        for i, result in zip(rows, results, strict=True):
            try:
                for k, v in one._kpis(result).items():
                    out[k][i] = v
            except EvaluationFailure as exc:
                reasons[i] = str(exc)
        out[FAILURE_KEY] = reasons
        return out


def _item(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def simulator_outputs(drive: str) -> tuple[str, ...]:
    """The KPIs a simulation with this roller drive reports.

    The default outputs of :func:`simulator_model`: :data:`SIMULATOR_OUTPUTS`, and for
    ``"hydraulic"`` also :data:`HYDRAULIC_SIMULATOR_OUTPUTS`.
    """
    if drive == "hydraulic":
        return SIMULATOR_OUTPUTS + HYDRAULIC_SIMULATOR_OUTPUTS
    return SIMULATOR_OUTPUTS


def simulator_model(head, *, fidelity: str = "reduced", drive: str = "torque_limited",
                    outputs: tuple[str, ...] | None = None,
                    defaults: Mapping[str, Any] | None = None,
                    params: Any = "paper_reference",
                    tree_options: Mapping[str, Any] | None = None,
                    simulate: Callable | None = None, make_tree: Callable | None = None,
                    batch: bool = True, **options: Any) -> PointModel | VectorModel:
    """The reduced or planar simulator as a per-sample UQ model.

    Each sample's inputs give the tree (``species``, ``sweep_class``, ``tree_seed`` — see
    :func:`headopt.uq.tree_population`), the operating conditions ``feed_speed`` [m/s]
    and ``clamp_pressure.<arm kind>`` [Pa] (``clamp_pressure.roller``,
    ``clamp_pressure.knife``: the cylinder pressure of every arm of that kind, through
    ``HarvesterHead.with_cylinder_pressure``), the harvest rule's ``harvest.<name>`` [m]
    (:data:`HARVEST_INPUTS`: ``harvest.crown_break_branch_diameter`` ... replace that
    field of ``tree_options["harvest"]`` for that sample), and material values that replace those of
    ``params`` for that sample (``stress_perpendicular`` [Pa], ``stress_parallel`` [Pa],
    the k's [Pa, Pa, N/m] ...).

    Parameters
    ----------
    head : HarvesterHead or str
        The head or its name (``headopt.sim.load_head``; loaded once per worker).
    fidelity : {"reduced", "planar"}
        Simulator level.
    drive : {"torque_limited", "ideal", "hydraulic"}
        Roller drive model (``headopt.sim.names.DRIVES``).
    outputs : tuple of str, optional
        KPIs to return; by default those of the drive (:func:`simulator_outputs`: the
        hydraulic KPIs with ``drive="hydraulic"`` only). Asking for a hydraulic KPI with
        another drive is an error.
    defaults : mapping, optional
        Fixed inputs (SI), e.g. ``{"feed_speed": 4.0, "species": "oak"}``.
    params : str or mapping
        Base wood and cutting parameters (a parameter-set name or a mapping, SI).
    tree_options : mapping, optional
        Keyword arguments of the tree generator (e.g. ``{"levels": 2}``, the simulator's
        fast path).
    simulate, make_tree : callable, optional
        Replacements of ``headopt.sim.simulate`` and ``headopt.trees.generate_tree``
        (same signatures), e.g. a faster surrogate.
    batch : bool
        The reduced model with the default ``simulate``: run each chunk of samples at once
        (:func:`headopt.sim.batch.simulate_many`, a :class:`~headopt.uq.VectorModel`;
        each sample's outputs those of its own simulation). False, another fidelity or a
        replaced ``simulate``: one simulation per sample (a
        :class:`~headopt.uq.PointModel`).
    **options
        Passed to ``simulate`` (``dt``, ``settings``, ``stall_policy``).

    Returns
    -------
    PointModel or VectorModel
        One simulation per sample; a raised error or ``ok = False`` fails the sample
        with its reason.
    """
    outputs = simulator_outputs(drive) if outputs is None else tuple(outputs)
    hydraulic_only = sorted(set(outputs) & set(HYDRAULIC_SIMULATOR_OUTPUTS))
    if drive != "hydraulic" and hydraulic_only:
        raise ValueError(f"simulator outputs {hydraulic_only} exist for drive 'hydraulic' "
                         f"only, not for drive {drive!r}")
    defaults = dict(defaults or {})
    tree_options = dict(tree_options or {})
    function = _SimulatorFunction(head, fidelity, drive, defaults, outputs, simulate,
                                  make_tree, params, tree_options, options)
    required = tuple(k for k in ("tree_seed", "feed_speed") if k not in defaults)
    described = {"head": head if isinstance(head, str) else getattr(head, "name", repr(head)),
                 "head_source": getattr(head, "source", ""), "fidelity": fidelity,
                 "drive": drive, "defaults": defaults,
                 "params": params if isinstance(params, str) else dict(params),
                 "tree_options": tree_options,
                 "options": {k: repr(v) for k, v in options.items()},
                 "simulate": getattr(simulate, "__qualname__", "headopt.sim.simulate"),
                 "make_tree": getattr(make_tree, "__qualname__", "headopt.trees.generate_tree")}
    # a stem the head fed none of leaves its per-metre KPIs undefined
    undefined = tuple(k for k in outputs if k in PER_METRE_KPI_NAMES)
    if batch and fidelity == "reduced" and simulate is None:
        return VectorModel(_SimulatorBatch(function), outputs, name=f"headopt.sim.{fidelity}",
                           parameters=described, required=required,
                           validate=function.validate, undefined=undefined)
    return PointModel(function, outputs, name=f"headopt.sim.{fidelity}",
                      parameters=described, required=required, validate=function.validate,
                      undefined=undefined)
