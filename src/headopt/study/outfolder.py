"""The report folder a run writes into: headopt never deletes a file it did not write.

A run works in a hidden folder *inside* the report folder (``<out>/.headopt-run``): the
results store, the state of the run, and the report files as they are written. Nothing
is written beside the report folder, so ``--out .`` touches no file outside ``.``.

Before anything is written, :func:`check_output_folder` decides whether the folder may be
used: a new or empty folder, a folder that holds a headopt report (its ``manifest.json``
says so), or one that holds an interrupted headopt run. Any other folder that is not empty
is refused, with the folder named and what to do.

When the run has finished, :func:`install_report` moves the new report files into place.
Files that the previous report's manifest lists are replaced (or removed, where the new
report no longer has them); every other file in the folder — a user's notes, a thesis, a
folder of their own — is kept as it is. The work folder is removed last. A symbolic link
in the folder is never followed to delete or overwrite what it points to.
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from headopt.report.build import REPORT_FILES

__all__ = ["OutputFolderError", "FolderState", "WORK_NAME", "check_output_folder",
           "install_report", "planned_files", "report_files_of", "work_folder_of"]

WORK_NAME = ".headopt-run"
_STATE = "state.json"


class OutputFolderError(ValueError):
    """The output folder cannot be used (it holds files headopt did not write)."""


@dataclass(frozen=True)
class FolderState:
    """What an output folder holds before a run.

    Attributes
    ----------
    kind : str
        ``"new"`` (does not exist), ``"empty"``, ``"report"`` (holds a headopt report),
        or ``"run"`` (holds an interrupted run and possibly an older report).
    other_entries : int
        Entries that headopt did not write (kept by the run).
    """

    kind: str
    other_entries: int = 0


def work_folder_of(out: Path) -> Path:
    """The hidden work folder of a report folder (kept when a run is interrupted)."""
    return Path(out) / WORK_NAME


def _read_manifest(folder: Path) -> dict | None:
    path = folder / "manifest.json"
    if not path.is_file() or path.is_symlink():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if isinstance(data, dict) and {"study", "kind", "versions"} <= set(data):
        return data
    return None


def _safe_relative(name: object) -> PurePosixPath | None:
    """A manifest entry as a relative path inside the folder, or None if it is not one."""
    if not isinstance(name, str) or not name:
        return None
    rel = PurePosixPath(name)
    if rel.is_absolute() or ".." in rel.parts or rel.parts[0] == WORK_NAME:
        return None
    return rel


def report_files_of(folder: Path) -> list[PurePosixPath]:
    """The files the report in ``folder`` was written with (from its manifest).

    A manifest written before headopt listed its files names none; then only the fixed
    report files (``report.html``, ``summary.json``, ...) count as headopt's.
    """
    manifest = _read_manifest(folder)
    if manifest is None:
        return []
    listed = manifest.get("files")
    if not isinstance(listed, list):
        listed = list(REPORT_FILES)
    return [rel for rel in (_safe_relative(n) for n in listed) if rel is not None]


def check_output_folder(out: Path) -> FolderState:
    """Decide whether a run may write into ``out``; refuse a folder of someone else's files.

    Parameters
    ----------
    out : Path
        The report folder (absolute).

    Returns
    -------
    FolderState

    Raises
    ------
    OutputFolderError
        If ``out`` is a file, or a folder that is not empty and holds neither a headopt
        report nor an interrupted headopt run.
    """
    if not out.exists():
        if out.is_symlink():
            raise OutputFolderError(f"output folder {out} is a broken symbolic link")
        return FolderState("new")
    if not out.is_dir():
        raise OutputFolderError(f"output folder {out} is a file, not a folder; "
                                "give --out a new or empty folder")
    entries = [p for p in out.iterdir() if p.name != WORK_NAME]
    ours = {rel.parts[0] for rel in report_files_of(out)}
    others = [p for p in entries if p.name not in ours]
    if (work_folder_of(out) / _STATE).is_file():
        return FolderState("run", len(others))
    if _read_manifest(out) is not None:
        return FolderState("report", len(others))
    if not entries:
        return FolderState("empty")
    shown = ", ".join(sorted(p.name for p in entries)[:5]) + (" ..." if len(entries) > 5
                                                             else "")
    raise OutputFolderError(
        f"output folder {out} is not empty and holds no headopt report ({len(entries)} "
        f"entr{'y' if len(entries) == 1 else 'ies'}: {shown}); headopt writes only into a "
        f"new or empty folder or one it wrote a report into: give --out a new folder "
        f"(e.g. {out / 'report'}) or empty this one yourself")


def _written_files(work: Path) -> list[PurePosixPath]:
    files = []
    for root, _dirs, names in os.walk(work):
        for name in names:
            rel = PurePosixPath(Path(root, name).relative_to(work).as_posix())
            if rel.parts != (_STATE,):
                files.append(rel)
    return sorted(files)


def _destination(out: Path, rel: PurePosixPath) -> Path:
    """``out / rel``, refusing to write through a symbolic link to a folder."""
    parent = out
    for part in rel.parts[:-1]:
        parent = parent / part
        if parent.is_symlink():
            raise OutputFolderError(
                f"{parent} is a symbolic link; headopt does not write through it (the "
                f"report file {rel} belongs there): remove the link or choose another "
                "--out folder")
        if parent.exists() and not parent.is_dir():
            raise OutputFolderError(f"{parent} is a file where the report needs a folder "
                                    f"for {rel}; move it or choose another --out folder")
    return parent / rel.parts[-1]


def planned_files(work: Path) -> list[str]:
    """The files a report in ``work`` will consist of once ``report.html`` is written.

    The runner records this list as the manifest's ``files`` before the page is built, so
    the page and ``manifest.json`` show the same manifest.
    """
    return sorted({str(r) for r in _written_files(work)} | {"report.html", "manifest.json"})


def install_report(work: Path, out: Path) -> list[str]:
    """Move a finished report from ``work`` into ``out``, keeping every file not headopt's.

    ``manifest.json`` moves last, so a folder whose manifest is in place holds the whole
    report it lists; the previous manifest is removed first, so an interruption in between
    leaves no manifest claiming files the folder does not hold (the state file in the work
    folder makes the next run resume and install again).

    Parameters
    ----------
    work : Path
        The work folder holding the finished report (and the state file).
    out : Path
        The report folder.

    Returns
    -------
    list of str
        The installed files, relative to ``out``.
    """
    old = set(report_files_of(out))
    new = _written_files(work)
    targets = [(rel, _destination(out, rel)) for rel in new]
    if PurePosixPath("manifest.json") in old:
        _unlink_file(out / "manifest.json")
    for rel, dest in targets:
        if rel == PurePosixPath("manifest.json"):
            continue
        dest.parent.mkdir(parents=True, exist_ok=True)
        if dest.is_dir() and not dest.is_symlink():
            raise OutputFolderError(f"{dest} is a folder where the report writes the file "
                                    f"{rel}; move it or choose another --out folder")
        os.replace(work / rel, dest)
    for rel in sorted(old - set(new), key=lambda r: -len(r.parts)):
        _remove_stale(out, rel)
    os.replace(work / "manifest.json", out / "manifest.json")
    shutil.rmtree(work)
    return [str(r) for r in new]


def _unlink_file(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink()


def _remove_stale(out: Path, rel: PurePosixPath) -> None:
    """Remove a file of the previous report that the new one no longer has."""
    parent = out
    for part in rel.parts[:-1]:
        parent = parent / part
        if parent.is_symlink() or not parent.is_dir():
            return  # never reach through a link, nor into what is no longer a folder
    path = parent / rel.parts[-1]
    if path.is_symlink() or not path.is_file():
        return  # a user replaced the file with a link or a folder: theirs now
    path.unlink()
    folder = path.parent
    while folder != out and folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()
        folder = folder.parent
