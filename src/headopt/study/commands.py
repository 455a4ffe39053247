"""``headopt run``, ``headopt validate`` and ``headopt report``: thin layers over the library."""

from __future__ import annotations

import argparse
import sys

import yaml

from headopt.errors import InputError
from headopt.study.errors import StudyRunError, StudyValidationError

__all__ = ["register", "parse_set_options"]


def parse_set_options(items: list[str] | None) -> dict:
    """Turn ``["sampler.n=16", "trees.count=2"]`` into ``{"sampler.n": 16, ...}``.

    Values are read as YAML scalars (so ``16`` is an int and ``4 m/s`` stays text).

    Raises
    ------
    InputError
        For an item that is not ``KEY=VALUE`` or whose value is not YAML (naming it).
    """
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set {item!r}: expected KEY=VALUE, e.g. sampler.n=16")
        try:
            out[key.strip()] = yaml.safe_load(value) if value.strip() else ""
        except yaml.YAMLError as exc:
            raise InputError(f"--set {key.strip()}: the value {value!r} is not a YAML value "
                             f"({getattr(exc, 'problem', None) or exc})") from None
    return out


def _validate(args: argparse.Namespace) -> int:
    # costly to import (pydantic, pint, the study kinds):
    # loaded when the command runs, so that ``headopt --help`` stays fast
    from headopt.study.validate import validate_study

    try:
        vs = validate_study(args.study, parse_set_options(args.set))
    except StudyValidationError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    print(f"{args.study}: valid {vs.study.kind} study {vs.name!r}")
    return 0


def _run(args: argparse.Namespace) -> int:
    # costly to import (pandas, scipy, the study kinds):
    # loaded when the command runs, so that ``headopt --help`` stays fast
    from headopt.study.interrupt import EXIT_INTERRUPTED, StudyInterrupted
    from headopt.study.outfolder import OutputFolderError
    from headopt.study.runner import run_study

    progress = None if args.quiet else (lambda m: print(f"[headopt] {m}", file=sys.stderr,
                                                         flush=True))
    try:
        outcome = run_study(args.study, out=args.out, overrides=parse_set_options(args.set),
                            reports_dir=args.reports_dir, progress=progress)
    except StudyValidationError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except OutputFolderError as exc:
        print(f"headopt run: error: {exc}", file=sys.stderr)
        return 2
    except StudyRunError as exc:
        print(f"headopt run: error: {exc}", file=sys.stderr)
        return 1
    except StudyInterrupted as exc:
        print(f"headopt run: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    for warning in outcome.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(outcome.report)
    return 0


def _report(args: argparse.Namespace) -> int:
    # costly to import (pandas):
    # loaded when the command runs, so that ``headopt --help`` stays fast
    from headopt.report.build import rebuild_report

    path = rebuild_report(args.folder)
    print(path)
    return 0


def register(subparsers) -> None:
    """Add the ``run``, ``validate`` and ``report`` commands."""
    run = subparsers.add_parser("run", help="run a study file and write reports/<study>/")
    run.add_argument("study", help="the study YAML file (e.g. studies/quickstart.yaml)")
    run.add_argument("--out", default=None, help="report folder (default reports/<study>)")
    run.add_argument("--reports-dir", default="reports",
                     help="parent of the default report folder (default: reports)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a field, e.g. --set sampler.n=16 (repeatable)")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    run.set_defaults(handler=_run)

    val = subparsers.add_parser("validate", help="check a study file without running it")
    val.add_argument("study", help="the study YAML file")
    val.add_argument("--set", action="append", metavar="KEY=VALUE",
                     help="override a field before validating (repeatable)")
    val.set_defaults(handler=_validate)

    rep = subparsers.add_parser("report", help="rebuild report.html from stored results")
    rep.add_argument("folder", help="a report folder written by 'headopt run'")
    rep.set_defaults(handler=_report)
