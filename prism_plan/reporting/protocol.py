"""What a run's protocol measures, and how noisy its numbers are, for the report's opening.

The noise is measured, not assumed: for each condition the standard error of
its overall mean with the world as the unit (the cluster bootstrap's
``se_worlds`` in the summary), and beside it the standard error across
estimates alone (sample SD / sqrt(estimates)), which leaves out the variance
between worlds because every estimate replays the same worlds; the report gives
the median and the largest over the run's conditions.
"""

from __future__ import annotations

import math
import statistics
from typing import Any

from prism_plan.reporting.data import RunData

#: What each shipped profile is for, in a reader's words.
PROFILE_NOTES = {
    "paper": "the paper's protocol",
    "quick": ("the quick profile: every condition of the matrix on the paper's levels, step cap and five "
              "estimates, with fewer episodes per estimate and level. It ranks conditions that differ by more "
              "than its noise (below); it does not reproduce the paper's decimals"),
    "smoke": "the smoke profile: a check that everything runs; its numbers mean nothing",
}


def _standard_errors(run: RunData, metric: str) -> list[float]:
    out = []
    for cond in run.ids:
        m = (run.overall(cond) or {}).get(metric) or {}
        if m.get("sd") is not None and m.get("n"):
            out.append(m["sd"] / math.sqrt(m["n"]))
    return out


def _clustered(run: RunData, metric: str) -> list[float]:
    return [se for cond in run.ids
            if (se := ((run.overall(cond) or {}).get(metric) or {}).get("se_worlds")) is not None]


def noise(run: RunData) -> dict[str, Any] | None:
    """Median and largest standard error across conditions of overall success (points) and steps:
    over worlds (``clustered_*``) and across estimates alone.

    None when no condition has two or more estimates; ``clustered`` is False when the summary has no
    world-clustered errors (a published folder whose summary.json was written before them).
    """
    success, steps = _standard_errors(run, "success_rate"), _standard_errors(run, "steps_all")
    c_success, c_steps = _clustered(run, "success_rate"), _clustered(run, "steps_all")
    if not success or not steps:
        return None
    if not c_success or not c_steps:
        return {"success_median": f"{statistics.median(success):.1f}", "success_max": f"{max(success):.1f}",
                "steps_median": f"{statistics.median(steps):.1f}", "steps_max": f"{max(steps):.1f}",
                "conditions": len(success), "clustered": False}
    return {"clustered": True, "success_median": f"{statistics.median(success):.1f}", "success_max": f"{max(success):.1f}",
            "steps_median": f"{statistics.median(steps):.1f}", "steps_max": f"{max(steps):.1f}",
            "clustered_success_median": f"{statistics.median(c_success):.1f}",
            "clustered_success_max": f"{max(c_success):.1f}",
            "clustered_steps_median": f"{statistics.median(c_steps):.1f}",
            "clustered_steps_max": f"{max(c_steps):.1f}",
            "conditions": len(success)}


def describe(run: RunData) -> dict[str, Any]:
    """The profile (from run.json), what it measures, and the run's measured noise."""
    profile = (run.run_info or {}).get("profile")
    return {"profile": profile, "profile_note": PROFILE_NOTES.get(profile or ""), "noise": noise(run)}
