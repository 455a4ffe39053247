"""The explorer's Panel app: controls for a design, live views, save and verify.

Why Panel (https://panel.holoviz.org): one layout object serves as a web app on
127.0.0.1 (``pn.serve``, a Bokeh/Tornado server, no outside service) and shows, as is,
in a Jupyter notebook cell; its widgets (sliders, selects, buttons, progress) and its
matplotlib pane let the views be the library's own figures. Voilà with ipywidgets
would need a Jupyter server behind the page.

Each session (browser tab, notebook cell) gets its own :class:`Explorer`; the trees
(:func:`headopt.explore.model.population`) and the reference head's runs are cached in
the process and shared. A change of a design value redraws the laws' views at once
(milliseconds) and starts the population's reduced-model runs in a background thread;
the views of the runs are redrawn when they end (a newer change restarts them).
"""

from __future__ import annotations

import functools
import math
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd
import panel as pn

from headopt.errors import UnknownNameError
from headopt.explore import design as ds
from headopt.explore import figures as fg
from headopt.explore import model as md
from headopt.head.model import available_heads, load_head
from headopt.report.numbers import counted
from headopt.sim.names import DRIVES
from headopt.trees.species import available_species

__all__ = ["Explorer", "explorer", "serve", "DEFAULT_STEMS", "DEFAULT_SEED"]

#: stems of the population by default, and its root seed
DEFAULT_STEMS = 48
DEFAULT_SEED = 20261213
#: stems of the planar check by default (each runs twice, ~0.5 s a stem)
DEFAULT_PLANAR_STEMS = 4
_POLL_MS = 250

_REFERENCE_RUNS: dict[tuple, md.PopulationRun] = {}
_REFERENCE_LOCK = threading.Lock()


def _reference_run(key: tuple, compute: Callable[[], md.PopulationRun]) -> md.PopulationRun:
    """The reference head's runs for ``key`` (computed once per process)."""
    with _REFERENCE_LOCK:
        if key not in _REFERENCE_RUNS:
            _REFERENCE_RUNS[key] = compute()
        return _REFERENCE_RUNS[key]


@functools.lru_cache(maxsize=64)
def _reference_view(head_name: str, drive: str, branch_diameter: float,
                    branch_angle: float) -> md.LawsView:
    """The laws' view of a shipped head (computed once per process)."""
    return md.laws_view(load_head(head_name), drive=drive, branch_diameter=branch_diameter,
                        branch_angle=branch_angle)


class _Background:
    """One job at a time in a thread; its result handed back on the session's loop.

    ``start(job, done)`` runs ``job(progress)`` in a thread; a periodic callback of the
    session polls it and calls ``done(result)`` (or ``failed(exc)``) there. In a plain
    Python session (no server, no notebook comm) ``wait()`` joins it.
    """

    def __init__(self, on_progress: Callable[[int, int], None] | None = None) -> None:
        self.thread: threading.Thread | None = None
        self.result: Any = None
        self.error: BaseException | None = None
        self.progress = (0, 0)
        self._poll = None
        self._done: Callable[[Any], None] | None = None
        self._failed: Callable[[BaseException], None] | None = None
        self._on_progress = on_progress

    @property
    def busy(self) -> bool:
        """A job is running or its result is not yet handed back."""
        return self.thread is not None

    def start(self, job, done, failed) -> None:
        def work():
            try:
                self.result = job(self._step)
            except Exception as exc:  # handed to ``failed`` on the session's loop
                self.error = exc
        self.result, self.error, self.progress = None, None, (0, 0)
        self._done, self._failed = done, failed
        self.thread = threading.Thread(target=work, daemon=True)
        self.thread.start()
        if self._poll is None:
            try:
                self._poll = pn.state.add_periodic_callback(self.poll, period=_POLL_MS)
            except Exception:  # no session to poll from: the caller waits
                self._poll = None

    def _step(self, done: int, total: int) -> None:
        self.progress = (done, total)

    def poll(self) -> None:
        """Hand a finished job's result back (called by the periodic callback)."""
        if self.thread is None:
            return
        if self._on_progress is not None:
            self._on_progress(*self.progress)
        if self.thread.is_alive():
            return
        self.thread = None
        if self._poll is not None:
            self._poll.stop()
            self._poll = None
        if self.error is not None:
            self._failed(self.error)
        else:
            self._done(self.result)

    def wait(self) -> None:
        """Join the job and hand its result back (no periodic callback needed)."""
        if self.thread is not None:
            self.thread.join()
            self.poll()


def _slider(control: ds.Control, value: float):
    shown = control.display(control.low * control.scale if math.isnan(value) else value)
    lo, hi = min(control.low, shown), max(control.high, shown)
    kind = pn.widgets.IntSlider if control.integer else pn.widgets.FloatSlider
    label = f"{control.label} [{control.unit}]" if control.unit else control.label
    return kind(name=label, start=type(shown)(lo), end=type(shown)(hi),
                step=int(control.step) if control.integer else control.step, value=shown,
                sizing_mode="stretch_width", css_classes=[f"ho-{control.name}"])


class Explorer:
    """One session of the explorer: its widgets, its design and its views.

    Parameters
    ----------
    head : str
        The shipped head the design starts from (also the reference).
    species : str
        Species preset of the population.
    stems : int
        Stems of the population.
    seed : int
        Root seed of the population.
    save_dir : path
        Folder "save as study" writes into.
    planar_stems : int
        Stems of "verify in planar".
    background : bool
        Run the population in a thread (a server or a notebook); False runs it in the
        call (scripts, tests).
    workers : int
        Processes feeding the population's stems (the numbers do not depend on it).
    """

    def __init__(self, *, head: str = "kesla25rh_like", species: str = "oak",
                 stems: int = DEFAULT_STEMS, seed: int = DEFAULT_SEED,
                 save_dir: str | Path = ".", planar_stems: int = DEFAULT_PLANAR_STEMS,
                 background: bool = True, workers: int = 1) -> None:
        self.head_name = head
        self.workers = int(workers)
        self.save_dir = Path(save_dir)
        self.background = background
        self.base = ds.base_values(head)
        self.runs: dict[str, md.PopulationRun | None] = {"design": None, "reference": None}
        self.views: dict[str, md.LawsView] = {}
        self.timings: dict[str, float] = {}
        #: designs run in this session, per population and feed (:meth:`_run_key`):
        #: the design's changed values -> (cannot-process share, energy per metre
        #: [kJ/m]), for the Pareto view
        self.visited: dict[tuple, dict[tuple, tuple[float, float]]] = {}
        self._stale = False
        self._sim_job = _Background(self._sim_progress)
        self._check_job = _Background(self._check_progress)
        self._build_widgets(species, stems, seed, planar_stems)
        self._build_views()
        self.layout = self._layout()
        self.update_laws()
        self.update_runs()

    # -- widgets -----------------------------------------------------------------------
    def _build_widgets(self, species, stems, seed, planar_stems) -> None:
        w = pn.widgets
        self.controls = {c.name: _slider(c, self.base[c.name]) for c in ds.CONTROLS}
        # what sizes the motors: the other of torque and displacement follows, shown
        self.motor_sizing = w.RadioButtonGroup(name="motors sized by", options=list(ds.SIZINGS),
                                               value="torque", css_classes=["ho-sizing"])
        self.motor_text = pn.pane.Markdown("", css_classes=["ho-motor"])
        self._enable_controls()
        self.head_select = w.Select(name="head (design's start and reference)",
                                    options=available_heads(), value=self.head_name)
        self.species = w.Select(name="species", options=available_species(), value=species)
        self.stems = w.IntInput(name="stems", value=int(stems), start=2, end=2000)
        self.seed = w.IntInput(name="seed of the trees", value=int(seed), start=0)
        self.feed_speed = w.FloatSlider(name="feed speed [m/s]", start=2.0, end=7.0, step=0.5,
                                        value=4.0, css_classes=["ho-feed_speed"])
        self.drive = w.Select(name="drive", options=list(DRIVES), value="torque_limited")
        self.policy_text = pn.pane.Markdown(self._policy_note(), css_classes=["ho-policy"])
        bd, ba = md.design_branch(species)
        self.branch_diameter = w.FloatSlider(name="design branch diameter [mm]", start=10,
                                             end=120, step=1, value=round(bd * 1e3))
        self.branch_angle = w.FloatSlider(name="design branch insertion angle [deg]",
                                          start=20, end=90, step=1,
                                          value=round(math.degrees(ba)))
        self.stem = w.IntSlider(name="stem shown", start=0, end=max(int(stems) - 1, 1), value=0)
        self.reset = w.Button(name="reset to the reference", button_type="default")
        self.study_name = w.TextInput(name="study name", value="explored_design")
        self.save = w.Button(name="save as study", button_type="primary",
                             css_classes=["ho-save"])
        self.save_status = pn.pane.Markdown("", css_classes=["ho-save-status"])
        self.planar_stems = w.IntInput(name="planar stems", value=int(planar_stems), start=2,
                                       end=200)
        self.verify = w.Button(name="verify in planar", button_type="warning",
                               css_classes=["ho-verify"])
        self.progress = w.Progress(name="planar check", value=0, max=100, visible=False,
                                   sizing_mode="stretch_width")
        self.sim_progress = w.Progress(name="runs", value=0, max=100, visible=False,
                                       sizing_mode="stretch_width")
        laws = [*self.controls.values(), self.branch_diameter, self.branch_angle, self.drive,
                self.motor_sizing]
        for widget in laws:
            widget.param.watch(self._on_laws, "value_throttled" if hasattr(
                widget.param, "value_throttled") else "value")
        runs = [*self.controls.values(), self.feed_speed, self.drive, self.species,
                self.stems, self.seed, self.motor_sizing]
        for widget in runs:
            widget.param.watch(self._on_runs, "value_throttled" if hasattr(
                widget.param, "value_throttled") else "value")
        self.stem.param.watch(lambda _e: self._draw_history(), "value_throttled")
        self.reset.on_click(lambda _e: self.reset_design())
        self.save.on_click(lambda _e: self.save_study())
        self.verify.on_click(lambda _e: self.start_planar_check())
        self.head_select.param.watch(lambda e: self.set_head(e.new), "value")

    def _build_views(self) -> None:
        self.figures = fg.LiveFigures()
        opts = {"sizing_mode": "stretch_width"}
        self.cadh_pane = pn.Column(pn.pane.Bokeh(self.figures.cadh, **opts),
                                   css_classes=["ho-cadh-figure"], **opts)
        self.cut_pane = pn.pane.Bokeh(self.figures.cut, **opts)
        self.capacity_pane = pn.pane.Bokeh(self.figures.capacity, **opts)
        self.shares_pane = pn.Column(pn.pane.Bokeh(self.figures.shares, **opts),
                                     css_classes=["ho-shares-figure"], **opts)
        self.pareto_pane = pn.Column(pn.pane.Bokeh(self.figures.pareto, **opts),
                                     css_classes=["ho-pareto-figure"], **opts)
        self.history_pane = pn.pane.Matplotlib(None, dpi=80, tight=True, format="png",
                                               **opts)
        self.cadh_text = pn.pane.Markdown("", css_classes=["ho-cadh"])
        self.shares_text = pn.pane.Markdown("computing the runs ...",
                                            css_classes=["ho-shares"])
        self.summary = pn.pane.DataFrame(pd.DataFrame(), index=False, sizing_mode="stretch_width")
        self.check_text = pn.pane.Markdown("", css_classes=["ho-check"])
        self.check_table = pn.pane.DataFrame(pd.DataFrame(), index=False,
                                             sizing_mode="stretch_width")

    def _layout(self):
        groups = {"roller": "Roller and spikes", "clamp": "Clamp", "knife": "Knife",
                  "drive": "Motors", "hydraulic": "Oil circuit (drive: hydraulic)"}
        def card(g: str) -> list:
            shown = [self.controls[c.name] for c in ds.CONTROLS if c.group == g]
            return ([pn.pane.Markdown("motors sized by:"), self.motor_sizing, *shown,
                     self.motor_text] if g == "drive" else shown)

        cards = [pn.Card(*card(g), title=title, collapsed=g == "hydraulic",
                         sizing_mode="stretch_width") for g, title in groups.items()]
        cards.append(pn.Card(self.species, self.stems, self.seed, self.feed_speed, self.drive,
                             self.policy_text, title="Population and feed",
                             sizing_mode="stretch_width"))
        cards.append(pn.Card(self.branch_diameter, self.branch_angle, title="Design branch",
                             collapsed=True, sizing_mode="stretch_width"))
        side = pn.Column(pn.pane.Markdown("## headopt explore"), self.head_select, self.reset,
                         *cards,
                         pn.Card(self.study_name, self.save, self.save_status,
                                 title="Save as study", sizing_mode="stretch_width"),
                         pn.Card(self.planar_stems, self.verify, self.progress,
                                 title="Verify in planar", sizing_mode="stretch_width"),
                         width=340, scroll=True)
        main = pn.Column(
            pn.Row(self.cadh_text, self.shares_text, sizing_mode="stretch_width"),
            self.sim_progress,
            pn.GridBox(self.cadh_pane, self.cut_pane, self.capacity_pane, self.shares_pane,
                       self.pareto_pane, ncols=2, sizing_mode="stretch_width"),
            pn.Row(pn.Column(pn.pane.Markdown("### One stem's time history (design)"),
                             self.stem, self.history_pane, sizing_mode="stretch_width"),
                   pn.Column(pn.pane.Markdown("### The design beside the reference"),
                             self.summary, pn.pane.Markdown("### Planar check"),
                             self.check_text, self.check_table, sizing_mode="stretch_width"),
                   sizing_mode="stretch_width"),
            sizing_mode="stretch_width")
        return pn.Row(side, main, sizing_mode="stretch_width")

    # -- the design --------------------------------------------------------------------
    def values(self) -> dict[str, float]:
        """The design shown [SI]."""
        return {name: ds.CONTROL[name].si(w.value) for name, w in self.controls.items()}

    @property
    def sizing(self) -> str:
        """What sizes the motors (:data:`headopt.explore.design.SIZINGS`)."""
        return self.motor_sizing.value

    def head(self):
        """The designed head."""
        return ds.designed_head(self.head_name, self.values(), self.sizing)

    def _enable_controls(self) -> None:
        """No oil circuit: its controls and the displacement off; the follower off."""
        hydraulic = not math.isnan(self.base["pump_flow"])
        for c in ds.CONTROLS:
            if c.group == "hydraulic":
                self.controls[c.name].disabled = not hydraulic
        if not hydraulic:
            self.motor_sizing.value = "torque"
        self.motor_sizing.disabled = not hydraulic
        self.controls["motor_max_torque"].disabled = self.motor_sizing.value != "torque"
        self.controls["motor_displacement"].disabled = (not hydraulic
                                                        or self.motor_sizing.value == "torque")

    def _sync_motor(self) -> None:
        """Show the motor value that follows (disabled) and the relation it follows by.

        Setting a slider's ``value`` from here does not fire the throttled watchers: the
        follower is a view of the design, not a change of it.
        """
        self._enable_controls()
        motor = ds.motor_sizing(self.head_name, self.values(), self.sizing)
        follower = "motor_displacement" if self.sizing == "torque" else "motor_max_torque"
        value = motor.displacement if follower == "motor_displacement" else motor.torque
        if not math.isnan(value):
            control, widget = ds.CONTROL[follower], self.controls[follower]
            shown = control.display(value)
            widget.start, widget.end = min(widget.start, shown), max(widget.end, shown)
            widget.value = shown
        self.motor_text.object = motor.relation

    def population(self) -> md.Population:
        """The population shown (grown once per species, stems, seed)."""
        return md.population(self.species.value, int(self.stems.value), int(self.seed.value))

    def set_values(self, **values: float) -> None:
        """Set design values [SI] (names of :data:`headopt.explore.design.CONTROLS`)."""
        for name, value in values.items():
            if name not in ds.CONTROL:
                raise UnknownNameError("explorer design value", name, list(ds.CONTROL))
            self.controls[name].value = ds.CONTROL[name].display(value)
        self.update_laws()
        self.update_runs()

    def reset_design(self) -> None:
        """Every design value back to the reference head's."""
        self.set_values(**{k: v for k, v in self.base.items() if not math.isnan(v)})

    def set_head(self, name: str) -> None:
        """Start from (and compare with) another shipped head."""
        self.head_name = name
        self.base = ds.base_values(name)
        self.visited = {}
        self.policy_text.object = self._policy_note()
        self._enable_controls()
        self.reset_design()

    # -- laws' views -------------------------------------------------------------------
    def _on_laws(self, _event=None) -> None:
        self.update_laws()

    def update_laws(self) -> None:
        """Redraw the laws' views (c_adh, F(p), feed capacity) of the design."""
        self._sync_motor()
        branch = {"branch_diameter": self.branch_diameter.value * 1e-3,
                  "branch_angle": math.radians(self.branch_angle.value)}
        t0 = time.perf_counter()
        head = self.head()
        self.views = {"design": md.laws_view(head, drive=self.drive.value, **branch),
                      "reference": _reference_view(self.head_name, self.drive.value,
                                                   branch["branch_diameter"],
                                                   branch["branch_angle"])}
        d, r = self.views["design"], self.views["reference"]
        peaks = md.branch_peaks(self.population(), head)
        self.figures.update_laws(d, r, peaks, **branch)
        self.cadh_text.object = (f"**c_adh = {d.c_adh_ref:.3f}** at "
                                 f"{d.reference_diameter * 1e3:.0f} mm (reference "
                                 f"{r.c_adh_ref:.3f}); feed capacity "
                                 f"{d.capacity / 1e3:.1f} kN (reference "
                                 f"{r.capacity / 1e3:.1f} kN)")
        self._draw_summary()
        self.timings["laws_s"] = time.perf_counter() - t0

    # -- the population's runs ---------------------------------------------------------
    def _on_runs(self, _event=None) -> None:
        self.stem.end = max(int(self.stems.value) - 1, 1)
        self.update_runs()

    def _run_key(self) -> tuple:
        return (self.head_name, self.species.value, int(self.stems.value), int(self.seed.value),
                float(self.feed_speed.value), self.drive.value)

    def _runs_job(self, progress):
        key = self._run_key()
        head, pop = self.head(), self.population()
        kw = {"feed_speed": key[4], "drive": key[5], "workers": self.workers}
        ref = _reference_run(key, lambda: md.run_population(load_head(self.head_name), pop,
                                                            **kw))
        return {"design": md.run_population(head, pop, progress=progress, **kw),
                "reference": ref, "key": key, "design_values": self._design_key()}

    def update_runs(self) -> None:
        """Run the design on the population (reduced model) and redraw the shares."""
        if self._sim_job.busy:
            self._stale = True
            return
        self._stale = False
        self.sim_progress.visible = True
        self.shares_text.object = "running the reduced model ..."
        self._sim_job.start(self._runs_job, self._runs_done, self._runs_failed)
        if not self.background or self._sim_job._poll is None:
            self._sim_job.wait()

    def _sim_progress(self, done: int, total: int) -> None:
        self.sim_progress.value = int(100 * done / total) if total else 0

    def _runs_failed(self, exc: BaseException) -> None:
        self.sim_progress.visible = False
        self.shares_text.object = f"the runs failed: {type(exc).__name__}: {exc}"
        self._restart_if_stale()

    def _runs_done(self, out: dict[str, Any]) -> None:
        self.sim_progress.visible = False
        runs = {"design": out["design"], "reference": out["reference"]}
        self.runs = runs
        d, r = runs["design"], runs["reference"]
        self.timings["runs_s"] = d.wall_time_s
        lo, hi = d.cannot_process_interval
        flo, fhi = d.first_attack_interval
        failed = (f"; {counted(len(d.failed), 'run')} failed numerically" if d.failed
                  else "")
        self.shares_text.object = (
            f"**cannot process: {d.cannot_process_share:.3f}** [{lo:.2f}, {hi:.2f}] "
            f"(reference {r.cannot_process_share:.3f}); first attack stalls "
            f"{d.first_attack_share:.3f} [{flo:.2f}, {fhi:.2f}] (reference "
            f"{r.first_attack_share:.3f}), {d.n} stems, {d.wall_time_s:.1f} s{failed}")
        self.figures.update_runs(runs)
        self._record_visit(out["key"], out["design_values"], runs)
        self._draw_summary()
        self._draw_history()
        self._restart_if_stale()

    def _design_key(self) -> tuple:
        """The design shown, as the changed design values (hashable)."""
        return tuple(sorted(ds.design_of_controls(self.head_name, self.values(),
                                                  self.sizing).items()))

    def _record_visit(self, key: tuple, design: tuple,
                      runs: dict[str, md.PopulationRun]) -> None:
        """Add the design's point to the session's designs and redraw the Pareto view."""
        seen = self.visited.setdefault(key, {})
        for name, values in (("reference", ()), ("design", design)):
            run = runs[name]
            seen[values] = (run.cannot_process_share, run.energy_per_metre)
        self.figures.update_pareto(seen, current=design)

    def _policy_note(self) -> str:
        from headopt.sim.result import StallPolicy

        p = StallPolicy.of_head(load_head(self.head_name))
        return (f"Re-attack after a stall (the head's own): back off "
                f"{p.back_distance:g} m, up to {p.max_attempts} new attacks.")

    def _restart_if_stale(self) -> None:
        if self._stale:
            self.update_runs()

    def _draw_summary(self) -> None:
        if self.views:
            self.summary.object = pd.DataFrame(md.summary_rows(
                self.views["design"], self.views["reference"], self.runs))

    def _draw_history(self) -> None:
        run = self.runs.get("design")
        if run is None or not run.results:
            return
        from headopt.report.simulation import time_history_figure

        i = min(int(self.stem.value), len(run.results) - 1)
        res = run.results[i]
        if not res.ok:
            self.history_pane.object = None
            return
        head = self.head()
        fig = time_history_figure(res, title=f"stem {i}: {res.meta.get('trunk', '')}",
                                  torque_limit=md.motor_torque_limit(head, self.drive.value),
                                  paper=False)
        fig.set_size_inches(7.5, 5.0)
        self.history_pane.object = fig

    # -- save and verify ---------------------------------------------------------------
    def study_text(self) -> str:
        """The study file of the design shown (:func:`headopt.explore.design.study_document`)."""
        return ds.study_document(head_name=self.head_name, values=self.values(),
                                 species=self.species.value, count=int(self.stems.value),
                                 seed=int(self.seed.value),
                                 feed_speed=float(self.feed_speed.value),
                                 drive=self.drive.value, name=self.study_name.value.strip(),
                                 sizing=self.sizing)

    def save_study(self) -> Path | None:
        """Write the study file into ``save_dir`` and validate it; returns its path."""
        from headopt.study import StudyValidationError, validate_study

        try:
            text = self.study_text()
            path = self.save_dir / f"{self.study_name.value.strip()}.yaml"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            validate_study(path)
        except (StudyValidationError, OSError, ValueError) as exc:
            self.save_status.object = f"not saved: {exc}"
            return None
        what = ds.describe(self.head_name, self.values(), self.sizing)
        self.save_status.object = (f"saved **{path}** (validated): {what}. Run it "
                                   f"with `headopt run {path}`.")
        return path

    def start_planar_check(self) -> None:
        """Run the planar check of the design against the reference in the background."""
        if self._check_job.busy:
            return
        head, ref, pop = self.head(), load_head(self.head_name), self.population()
        stems = int(self.planar_stems.value)
        kw = {"feed_speed": float(self.feed_speed.value), "drive": self.drive.value}
        self.progress.visible, self.progress.value = True, 0
        self.check_text.object = f"planar model on {stems} stems, both heads ..."
        self._check_job.start(
            lambda progress: md.planar_check(head, ref, pop, stems=stems, progress=progress,
                                             **kw),
            self._check_done, self._check_failed)
        if not self.background or self._check_job._poll is None:
            self._check_job.wait()

    def _check_progress(self, done: int, total: int) -> None:
        self.progress.value = int(100 * done / total) if total else 0

    def _check_failed(self, exc: BaseException) -> None:
        self.progress.visible = False
        self.check_text.object = f"the planar check failed: {type(exc).__name__}: {exc}"

    def _check_done(self, check: md.PlanarCheck) -> None:
        self.progress.visible = False
        self.last_check = check
        verdict = "confirmed" if check.confirmed else "not confirmed"
        self.check_text.object = (f"**{verdict}**: {check.reason} ({check.stems} stems, "
                                  f"planar model at {md.PLANAR_DT * 1e3:g} ms, "
                                  f"{check.wall_time_s:.0f} s)")
        cols = ["kpi", "optimised_mean", "reference_mean", "difference_mean", "ci_low",
                "ci_high", "verdict"]
        frame = pd.DataFrame(check.table)[cols].rename(columns={"optimised_mean":
                                                                "design_mean"})
        self.check_table.object = frame.round(4)

    def servable(self):
        """The layout (what a notebook cell shows, what the server serves)."""
        return self.layout


def explorer(**kwargs: Any):
    """A new explorer session's layout, for a notebook cell (``pn.extension()`` first).

    Keyword arguments are those of :class:`Explorer`; the :class:`Explorer` itself is
    the layout's ``explorer`` attribute.
    """
    ex = Explorer(**kwargs)
    layout = ex.layout
    layout.explorer = ex
    return layout


def serve(port: int = 5006, *, open_browser: bool = True, **kwargs: Any) -> None:
    """Serve the explorer on ``http://127.0.0.1:port`` until interrupted.

    Each browser session gets its own :class:`Explorer` (keyword arguments as there).
    """
    def session():
        return Explorer(**kwargs).layout

    origins = [f"127.0.0.1:{port}", f"localhost:{port}"]
    pn.serve({"/": session}, port=port, address="127.0.0.1", show=open_browser,
             allow_websocket_origin=origins, title="headopt explore", threaded=False,
             start=True, verbose=False)

