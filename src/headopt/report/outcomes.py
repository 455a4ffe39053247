"""A population's stall outcomes with the head's re-attack, stated with binomial intervals.

:func:`stall_outcomes` reads a case's per-stem outcome KPIs
(:data:`headopt.sim.names.OUTCOME_KPI_NAMES`): the share of stems whose first attack of a
branch stalled, the share the head cannot process after its re-attacks (each with its
:func:`headopt.report.simulation.stall_probability` interval), the attempts per stem and
the time lost to re-attacks; :func:`outcome_note` says it in a sentence and
:func:`case_outcomes` does both for every case of a simulation study.
:func:`event_warnings` counts the detector events (stall, locking, biting, a branch a
knife pushed off the stem let pass uncut) over every
stem of a case, one warning line per kind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from headopt.report.numbers import counted, share_of
from headopt.report.numbers import significant as sig
from headopt.report.simulation import STALL_INTERVAL_METHOD, stall_probability

__all__ = ["stall_outcomes", "outcome_note", "case_outcomes", "event_warnings", "WARNED_EVENTS"]


def stall_outcomes(runs: pd.DataFrame, conf_level: float = 0.95,
                   method: str = STALL_INTERVAL_METHOD) -> dict[str, Any]:
    """A population's stall outcomes, the operator's re-attacks and the time they cost.

    Parameters
    ----------
    runs : pandas.DataFrame
        The successful runs of one case, with the KPI columns ``first_attack_stall``,
        ``cannot_process``, ``attempts``, ``reattack_time_s``
        (:data:`headopt.sim.names.OUTCOME_KPI_NAMES`).
    conf_level : float
        Confidence level of the binomial intervals [-].
    method : {"wilson", "clopper-pearson"}
        Binomial interval (:func:`stall_probability`).

    Returns
    -------
    dict
        ``first_attack`` and ``cannot_process``: :func:`stall_probability` records of the shares of
        stems whose first attack stalled (at a branch, or a stem the rollers cannot move) and of
        stems the head cannot process; ``attempts_per_stem`` (mean new attacks), ``reattack_time_s``
        (mean time lost per stem [s]), ``reattack_time_stalled_s`` (per stem that stalled [s], None
        where none stalled: it is not defined), ``n``.
    """
    fa = runs["first_attack_stall"].to_numpy(dtype=float) if len(runs) else np.zeros(0)
    lost = runs["reattack_time_s"].to_numpy(dtype=float) if len(runs) else np.zeros(0)
    stalled = fa > 0.5
    return {"first_attack": stall_probability(fa, conf_level, method),
            "cannot_process": stall_probability(
                runs["cannot_process"].to_numpy(dtype=float) if len(runs) else np.zeros(0),
                conf_level, method),
            "attempts_per_stem": float(runs["attempts"].mean()) if len(runs) else math.nan,
            "reattack_time_s": float(lost.mean()) if len(lost) else math.nan,
            "reattack_time_stalled_s": float(lost[stalled].mean()) if stalled.any()
            else None, "n": int(len(runs))}


def outcome_note(name: str, rec: Mapping[str, Any], method: str) -> str:
    """One sentence on a case's :func:`stall_outcomes` record."""
    fa, cp = rec["first_attack"], rec["cannot_process"]
    level = f"{100 * fa['conf_level']:.0f} % {method.capitalize()} intervals"
    return (f"Case {name}, with the head's re-attack (back off and attack again): the first "
            f"attack of a branch stalls on {share_of(fa['stalled'], fa['n'])} "
            f"({fa['probability']:.3f} [{fa['lower']:.3f}, {fa['upper']:.3f}]); the head "
            f"cannot process {share_of(cp['stalled'], cp['n'])} "
            f"({cp['probability']:.3f} [{cp['lower']:.3f}, {cp['upper']:.3f}]), {level}; "
            f"{sig(rec['attempts_per_stem'])} new attacks per stem, "
            f"{sig(rec['reattack_time_s'])} s lost to re-attacks per stem.")


def case_outcomes(table: pd.DataFrame, population: Mapping[str, bool],
                  method: str = STALL_INTERVAL_METHOD
                  ) -> tuple[dict[str, Any], list[str], pd.DataFrame]:
    """Each case's stall outcomes: records, notes, a table.

    ``table``: the study's KPI table (columns ``case``, ``ok`` and the outcome KPIs);
    ``population``: case -> whether it runs on the tree population (a note is written
    for those with more than one stem). Returns the :func:`stall_outcomes` record of
    each case, the notes and one table row per case.
    """
    outcomes = {name: stall_outcomes(table[(table["case"] == name) & table["ok"]], 0.95,
                                     method) for name in population}
    notes = [outcome_note(name, rec, method) for name, rec in outcomes.items()
             if population[name] and rec["n"] > 1]
    frame = pd.DataFrame([
        {"case": name, "n": rec["n"],
         **{f"{which}_{k}": rec[which][k] for which in ("first_attack", "cannot_process")
            for k in ("stalled", "probability", "lower", "upper")},
         "attempts_per_stem": rec["attempts_per_stem"],
         "reattack_time_s": rec["reattack_time_s"]} for name, rec in outcomes.items()])
    return outcomes, notes, frame


#: the detector events a run's warnings count, in the order they are said
WARNED_EVENTS = ("stall", "locking", "biting", "branch_passed")

#: how a warning names the events of a kind (default: "<kind> events"), and where to look
_EVENT_WORDS = {"branch_passed": ("branches left uncut (a knife pushed off the stem let "
                                  "them pass)", "see the events tables")}
_LOOK = "see the events tables and the shaded spans of the figure"


def event_warnings(case: str, runs, plotted: int | None = None) -> list[str]:
    """One warning line per detector event kind over every stem of a case, with counts.

    Parameters
    ----------
    case : str
        The case's name.
    runs : sequence of (int, SimulationResult)
        Every stem's run of the case (tree index, result).
    plotted : int, optional
        The tree whose time histories the report draws (named in the line).

    Returns
    -------
    list of str
        For each kind of :data:`WARNED_EVENTS` that occurred: on how many of the stems,
        how many events in all.
    """
    lines = []
    for kind in WARNED_EVENTS:
        counts = [int((r.events["kind"] == kind).sum())
                  for _, r in runs if r.events is not None and len(r.events)]
        stems = sum(c > 0 for c in counts)
        if not stems:
            continue
        where = (f"; the figure draws tree {plotted}" if plotted is not None
                 and len(runs) > 1 else "")
        words, look = _EVENT_WORDS.get(kind, (f"{kind} events", _LOOK))
        on = (f"on the one stem ({counted(sum(counts), 'event')}" if len(runs) == 1 else
              f"on {share_of(stems, len(runs))} ({sum(counts)} in all")
        lines.append(f"case {case}: {words} {on}{where}; {look})")
    return lines
