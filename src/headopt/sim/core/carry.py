"""A cut in progress carried over a bucking stop: what a run ends with, what the next starts from.

A run that ends with a knife in a branch (a bucked stem's log fed to its mark while the
cut is under way) records that cut in its ``meta["cuts_in_progress"]``
(:data:`CUTS_IN_PROGRESS`): one :func:`cut_in_progress` record per branch, from the
run's own contact state, not from the knives' nominal station (in the planar model a
knife lifted off the stem cuts the branch higher up its axis, so the knife can be in a
branch whose far edge is already behind its station). The next log's piece carries those
branches with the same records under ``TrunkProfile.meta["carried_cuts"]``
(:data:`CARRIED_CUTS`, keyed by the piece's branch index), and both models start the run
with the knife in the branch at that penetration (:func:`carried_cuts` reads them).
"""

from __future__ import annotations

from typing import Any

__all__ = ["CARRIED_CUTS", "CUTS_IN_PROGRESS", "cut_in_progress", "carried_cuts"]

#: ``SimulationResult.meta`` key: the cuts a run ended with a knife in (a list of
#: :func:`cut_in_progress` records; empty when none).
CUTS_IN_PROGRESS = "cuts_in_progress"
#: ``TrunkProfile.meta`` key: the cuts a run of the trunk starts with, by the trunk's
#: branch index (:func:`cut_in_progress` records).
CARRIED_CUTS = "carried_cuts"


def cut_in_progress(branch: int, knife: str, p: float, p_max: float, lift: float,
                    peak: float) -> dict[str, Any]:
    """One cut in progress: the run's branch index and the knife in it (its name).

    ``p``: the penetration at the run's end [m] (where the edge is in the section along
    the stem); ``p_max``: the deepest it reached (the kerf's end, for the re-entry law)
    [m]; ``lift``: the edge's height off the stem surface [m] (the reduced model starts
    its knife at that lift, so the edge's station is ``p`` + lift·cot θ_b into the
    section); ``peak``: the cut's peak force so far [N].
    """
    return {"branch": int(branch), "knife": str(knife), "p_m": float(p),
            "p_max_m": float(p_max), "lift_m": float(lift), "peak_N": float(peak)}


def carried_cuts(trunk: Any) -> dict[int, dict[str, Any]]:
    """The cuts a run of ``trunk`` starts with, by branch index (none: empty)."""
    return dict(trunk.meta.get(CARRIED_CUTS) or {})
