"""The planner budget: CPU seconds of the calling thread, so a loaded machine cannot flip a row.

``navigation.planner_time_limit_s`` (default 2.0) is measured in **CPU time of the
thread that calls the planner** (:func:`time.thread_time`), not in wall-clock time.
A call that uses more CPU than that is recorded as ``over-time-budget`` and the agent
explores, as before.  Why CPU time, and not the alternatives:

- Wall-clock time made rows depend on the machine: at load 8 on 2 cores a call takes
  about 4x its idle wall time, so a call near the limit flipped between runs, and a
  numba compilation inside a timed call (3 s under load) flipped every large-map run.
  A thread's CPU time does not grow while the scheduler runs other processes.
- A node or iteration budget would be exact, but only for planners that count nodes:
  the budget guards every plug-in, including third-party ones that expose nothing.
  (OMPL's planners, which stopped on wall-clock time *inside* the call, get such a
  count: ``[ompl] termination = "iterations"``, :mod:`planners.ompl.termination`.)
- No budget at all would lose the guard against a plug-in that never returns.

What CPU time does not see: time a planner spends asleep, waiting on I/O or a GPU,
or in threads of its own.  Those are caught by the **hang guard**, a wall-clock
alarm at :data:`HANG_FACTOR` times the limit (40 s by default) that interrupts the
call (:func:`prism_plan.episodes.watchdog.time_limit`) and records it as over budget too.
It flips a row only where a call that needs at most ``limit`` CPU seconds takes more
than ``HANG_FACTOR`` x ``limit`` on the wall: a machine slowed 20-fold.

The CPU time of a call still varies a little with the machine (caches, frequency),
so the budget separates calls that are far apart (the paper's A* takes microseconds
against the 2 s): it is a guard, not a measure of planning effort.  Compilation is
kept out of it by warming kernels before the run (:mod:`prism_plan.runs.prewarm`).
"""

from __future__ import annotations

import math
import time

#: The hang guard's wall-clock limit, as a multiple of the CPU budget.
HANG_FACTOR = 20.0


def thread_cpu() -> float:
    """CPU seconds used so far by the calling thread (user + system)."""
    return time.thread_time()


def limited(limit_s: float) -> bool:
    """Whether ``limit_s`` is a budget at all (``inf``: none; 0 fails every call, as before)."""
    return math.isfinite(limit_s)


def hang_limit_s(limit_s: float) -> float:
    """The wall-clock seconds after which a call is interrupted (0: never, as for a limit of 0 or inf)."""
    return limit_s * HANG_FACTOR if limited(limit_s) and limit_s > 0 else 0.0


def over(cpu_s: float, limit_s: float) -> bool:
    """A call that used ``cpu_s`` CPU seconds is over the budget ``limit_s``."""
    return limited(limit_s) and cpu_s > limit_s


def summary_line(conditions: dict, limit_s: float) -> str:
    """The terminal summary's budget line: how many planner calls went over it, and where.

    ``conditions`` is ``summary.json``'s ``conditions`` (each with ``diagnostics``).
    """
    from prism_plan.episodes import outcomes

    if not limited(limit_s):
        return "planner budget: none (navigation.planner_time_limit_s = inf)"
    total, hit = 0, []
    for cond, s in conditions.items():
        d = s.get("diagnostics") or {}
        total += int(d.get("planner_calls") or 0)
        n = outcomes.tally(d.get("failure_reasons") or {})["counts"][outcomes.OVER_BUDGET]
        if n:
            hit.append((cond, n))
    over_n = sum(n for _, n in hit)
    where = ": " + ", ".join(f"{c} {n:,}" for c, n in hit) if hit else ""
    return (f"planner budget: {limit_s:g} CPU s per call; {over_n:,} of {total:,} calls over it{where}")
