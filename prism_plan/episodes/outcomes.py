"""Planner outcomes: one vocabulary for the database, the terminal summary, the report and the README.

At every step of a planner condition the agent either takes the first move of
the planner's path or falls back to one exploration step.  The navigation loop
stores, per episode, why a planner call gave no move (``failure_reasons`` in
results.sqlite, a JSON object of counts).  This module reads those keys as
stored and names them:

==================  ===============  ===============================================
stored key          outcome          planner failure?
==================  ===============  ===============================================
``no-path``         no path          no: the planner's own answer (a belief planner's
                                     "explore")
``invalid-path``    invalid path     yes: the harness rejected the path
``exception:<T>``   exception        yes: the planner raised ``T``
``over-time-budget`` over budget     yes: slower than ``navigation.planner_time_limit_s``
``move-into-wall``  blocked move     no: a valid path on the believed map whose first
                                     move hits a wall of the true map
==================  ===============  ===============================================

The **planner-failure rate** of a condition is its failed calls (invalid path,
exception, over budget) over all its planner calls; its **fallback rate** is the
calls that gave no move (any outcome above) over all calls.  Steps where the
hypothesis has zero or several goal cells explore without a planner call (for
memory-only A*, most steps: the goal is unseen); the **exploration share**
counts every fallback move over all moves, whatever its cause.  A planner
condition *mostly fell back to exploration* when its exploration share is above
one half: one definition for every condition, measured in moves, so a condition
that explores because it never places the goal (no call) and one whose calls
return no path are judged alike (the fallback rate, a share of calls, missed the
first kind: memory+astar explored 85 % of its moves unflagged).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


class Key:
    """The reason keys the navigation loop stores (``failure_reasons``)."""

    NO_PATH = "no-path"
    INVALID_PATH = "invalid-path"
    EXCEPTION = "exception"          # stored as "exception:<ExceptionType>"
    OVER_BUDGET = "over-time-budget"
    MOVE_INTO_WALL = "move-into-wall"


#: Stored keys that count as planner failures (``planner_failures`` in the database).
FAILURE_KEYS = (Key.INVALID_PATH, Key.EXCEPTION, Key.OVER_BUDGET)

#: How an episode ended (``terminated``).
STEP_CAP = "step-cap"
NO_VALID_NEIGHBOUR = "no-valid-neighbour"


def reason_kind(key: str) -> str:
    """The key without its detail (``exception:KeyError`` -> ``exception``)."""
    return key.split(":", 1)[0]


NO_PATH = "no path"
INVALID_PATH = "invalid path"
EXCEPTION = "exception"
OVER_BUDGET = "over budget"
BLOCKED_MOVE = "blocked move"
#: Outcomes in the order tables show them.
OUTCOMES = (NO_PATH, INVALID_PATH, EXCEPTION, OVER_BUDGET, BLOCKED_MOVE)
#: The outcomes that count as planner failures.
FAILURES = (INVALID_PATH, EXCEPTION, OVER_BUDGET)
#: A planner condition whose exploration share (moves) is above this "mostly fell back to exploration".
MOSTLY_FALLBACK = 0.5

_KEYS = {"no-path": NO_PATH, "invalid-path": INVALID_PATH, "over-time-budget": OVER_BUDGET,
         "move-into-wall": BLOCKED_MOVE}


def outcome(key: str) -> str:
    """The outcome a stored reason key names; an unknown key is shown as itself."""
    if key == "exception" or key.startswith("exception:"):
        return EXCEPTION
    return _KEYS.get(key, key.replace("-", " "))


def tally(reasons: Mapping[str, int]) -> dict[str, Any]:
    """Counts per outcome (every outcome present, unknown keys appended) and the exception types.

    ``{"counts": {outcome: n}, "exception_types": {type: n}}``.
    """
    counts = dict.fromkeys(OUTCOMES, 0)
    types: dict[str, int] = {}
    for key, n in reasons.items():
        name = outcome(key)
        counts[name] = counts.get(name, 0) + int(n)
        if name == EXCEPTION:
            kind = key.partition(":")[2] or "unknown"
            types[kind] = types.get(kind, 0) + int(n)
    return {"counts": counts, "exception_types": dict(sorted(types.items()))}


def rates(diagnostics: Mapping[str, Any], kind: str = "planner") -> dict[str, Any]:
    """A condition's planner-failure rate, fallback rate and exploration share from summary diagnostics.

    The rates are None for a condition without planner calls (a learned policy).
    """
    t = tally(diagnostics.get("failure_reasons") or {})
    calls = int(diagnostics.get("planner_calls") or 0)
    failed = sum(t["counts"][o] for o in FAILURES)
    unplanned = sum(t["counts"].values())
    share = float(diagnostics.get("fallback_step_share") or 0.0)
    mostly = kind == "planner" and share > MOSTLY_FALLBACK
    return {"calls": calls, "failed": failed, "unplanned": unplanned,
            "failure_rate": failed / calls if calls else None,
            "fallback_rate": unplanned / calls if calls else None,
            "exploration_share": share, "mostly_fallback": mostly, **t}


def describe(r: Mapping[str, Any]) -> str:
    """What a condition's planner calls returned, e.g. "1,933 of 1,933 calls: exception (RuntimeError)"."""
    moves = f"{100 * r['exploration_share']:.1f} % of moves by the exploration fallback; "
    if not r["calls"]:
        return moves + "no planner calls: the world model never gave a single goal cell"
    parts = []
    for name, n in r["counts"].items():
        if n:
            types = f" ({', '.join(r['exception_types'])})" if name == EXCEPTION and r["exception_types"] else ""
            parts.append(f"{n:,} {name}{types}")
    return moves + f"{r['unplanned']:,} of {r['calls']:,} planner calls gave no move" + (
        f": {', '.join(parts)}" if parts else "")
