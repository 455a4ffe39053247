"""Run a validated study into ``reports/<study>/``, atomically and resumably.

The whole file is validated before anything is created. The run writes into a hidden
work folder beside the target (``.<study>.partial``); the UQ layer's results store lives
there, so a run that is interrupted (even killed) and started again resumes from what
was stored. Only a finished report is renamed to ``reports/<study>/``: a failed run
never leaves a half-written report folder.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import platform
import shutil
import sys
import time
import uuid
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from headopt.report.build import rebuild_report, write_report
from headopt.study.errors import StudyRunError
from headopt.study.interrupt import (
    StudyInterrupted,
    StudyTerminated,
    stored_units,
    terminate_as_interrupt,
)
from headopt.study.kinds import RunContext, run_kind
from headopt.study.validate import ValidatedStudy, validate_study

__all__ = ["run_study", "default_output_folder", "work_folder_of", "package_versions",
           "RunOutcome"]

_PACKAGES = ("headopt", "numpy", "scipy", "casadi", "pandas", "SALib", "joblib", "pymunk",
             "pydantic", "matplotlib", "pyarrow", "pint", "PyYAML", "dask", "distributed",
             "manifold3d")


class RunOutcome:
    """The result of :func:`run_study`.

    Attributes
    ----------
    folder : Path
        The finished report folder.
    summary : dict
        The headline numbers (as in ``summary.json``).
    warnings : list of str
        Warnings shown in the report.
    resumed : bool
        Whether a stored partial run was found and resumed.
    """

    def __init__(self, folder: Path, summary: dict, warnings: list[str], resumed: bool):
        self.folder = folder
        self.summary = summary
        self.warnings = warnings
        self.resumed = resumed

    @property
    def report(self) -> Path:
        """Path of ``report.html``."""
        return self.folder / "report.html"


def package_versions() -> dict[str, str]:
    """Installed versions of headopt and the packages its results depend on."""
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def default_output_folder(name: str, reports_dir: str | Path = "reports") -> Path:
    """``reports/<name>``; the name was validated to be a plain folder name."""
    folder = (Path(reports_dir) / name).resolve()
    root = Path(reports_dir).resolve()
    if folder.parent != root:
        raise StudyRunError(f"study name {name!r} would write outside {root}")
    return folder


def work_folder_of(out: Path) -> Path:
    """The hidden work folder of a report folder (kept when a run is interrupted)."""
    return out.parent / f".{out.name}.partial"


def _fingerprint(vs: ValidatedStudy) -> str:
    text = vs.document.text + "\n#overrides " + json.dumps(vs.overrides, sort_keys=True,
                                                           default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _stderr_progress(message: str) -> None:
    print(f"[headopt] {message}", file=sys.stderr, flush=True)


def run_study(path: str | Path, out: str | Path | None = None, *,
              overrides: dict[str, Any] | None = None,
              reports_dir: str | Path = "reports",
              progress: Callable[[str], None] | None = _stderr_progress) -> RunOutcome:
    """Validate and run a study, writing its report folder.

    Parameters
    ----------
    path : str or Path
        The study YAML file.
    out : str or Path, optional
        Report folder; default ``<reports_dir>/<study name>``.
    overrides : dict, optional
        Dotted-path overrides (``{"sampler.n": 16}``), e.g. for reduced sizes.
    reports_dir : str or Path
        Parent of the default report folder.
    progress : callable or None
        Receives progress messages (default: printed to stderr); None for silence.

    Returns
    -------
    RunOutcome

    Raises
    ------
    StudyValidationError
        If the study file has problems (nothing is created).
    StudyRunError
        If the study fails while running (no report folder is written; the work folder
        keeps what was stored so a new run resumes).
    StudyInterrupted
        On SIGINT (Ctrl-C) or SIGTERM while the study runs: every unit of work that
        finished is stored in the work folder; the exception says how many and where.
    """
    t0 = time.perf_counter()
    started = datetime.now(UTC).isoformat(timespec="seconds")
    vs = validate_study(path, overrides)
    t_valid = time.perf_counter()
    study = vs.study
    say = progress or (lambda message: None)
    out_path = Path(out).resolve() if out is not None else default_output_folder(
        study.name, reports_dir)
    work = work_folder_of(out_path)
    fingerprint = _fingerprint(vs)
    state_file = work / "state.json"
    resumed = False
    if work.exists():
        try:
            state = json.loads(state_file.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            state = {}
        if state.get("fingerprint") == fingerprint:
            resumed = True
            say(f"resuming the interrupted run in {work}")
        else:
            shutil.rmtree(work)
    store = work / "store"
    store.mkdir(parents=True, exist_ok=True)
    state_file.write_text(json.dumps({"fingerprint": fingerprint, "started": started}),
                          encoding="utf-8")
    # a previous attempt's report files are rewritten; only the store carries over
    for leftover in ("figures", "results"):
        if (work / leftover).exists():
            shutil.rmtree(work / leftover)
    say(f"running study {study.name!r} ({study.kind})")
    ctx = RunContext(workdir=work, store_dir=store, progress=say)
    try:
        with terminate_as_interrupt():
            result = run_kind(study, ctx)
    except KeyboardInterrupt as exc:
        # what finished is in the store already: say how much, where, and how to resume
        name = "SIGTERM" if isinstance(exc, StudyTerminated) else "SIGINT"
        raise StudyInterrupted(stored_units(store), work, name) from None
    except SystemExit:
        raise
    except Exception as exc:
        raise StudyRunError(f"study {study.name!r} failed: {type(exc).__name__}: {exc} "
                            f"(stored evaluations are kept in {work}; run again to "
                            "resume)") from exc
    t_run = time.perf_counter()
    file_hash = hashlib.sha256(vs.document.text.encode("utf-8")).hexdigest()
    manifest = {
        "study": study.name,
        "kind": study.kind,
        "study_file": str(Path(path)),
        "study_file_sha256": file_hash,
        "overrides": vs.overrides,
        "seed": study.seed,
        "resumed": resumed,
        "started_utc": started,
        "timings_s": {"validate": round(t_valid - t0, 4), "run": round(t_run - t_valid, 4)},
        "versions": package_versions(),
        "host": {"node": platform.node(), "platform": platform.platform(),
                 "machine": platform.machine(), "cpu_count": os.cpu_count(),
                 "python": sys.version.split()[0]},
        "execution": study.execution.model_dump(),
    }
    say("writing the report")
    t_rep = time.perf_counter()
    manifest["timings_s"]["report"] = None
    write_report(work, title=study.name, description=study.description, kind=study.kind,
                 study_text=vs.document.text, tables=result.tables, figures=result.figures,
                 summary=result.summary, warnings=result.warnings,
                 references=result.references, notes=result.notes, manifest=manifest)
    manifest["timings_s"]["report"] = round(time.perf_counter() - t_rep, 4)
    manifest["timings_s"]["total"] = round(time.perf_counter() - t0, 4)
    (work / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str) + "\n",
                                        encoding="utf-8")
    rebuild_report(work)
    state_file.unlink()
    _swap_into_place(work, out_path)
    summary = json.loads((out_path / "summary.json").read_text(encoding="utf-8"))
    warnings = json.loads((out_path / "report.json").read_text(encoding="utf-8"))["warnings"]
    say(f"report written to {out_path / 'report.html'}")
    return RunOutcome(out_path, summary, warnings, resumed)


def _swap_into_place(work: Path, out: Path) -> None:
    """Rename the finished work folder to ``out``, replacing an older report."""
    out.parent.mkdir(parents=True, exist_ok=True)
    old = None
    if out.exists():
        old = out.parent / f".{out.name}.old-{uuid.uuid4().hex[:8]}"
        out.rename(old)
    work.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
