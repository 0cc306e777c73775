"""Per-estimate metrics and the paper's five-estimate aggregation.

Experimental Protocols: metrics are computed within each estimate (overall:
all cases of the estimate pooled; by level: that level's cases), then
summarised as the unweighted mean and the sample SD across estimates (the
variability across checkpoints or realisations), each with a 95 % interval
that treats the world as the unit (:mod:`prism_plan.metrics.intervals`).
Failures count the step cap in all-episode steps; successful-episode steps
and excess path use successes only.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from prism_plan.metrics.intervals import condition_intervals

METRICS = ("success_rate", "steps_all", "steps_success", "excess_path")


def estimate_metrics(rows: Sequence[dict[str, Any]]) -> dict[str, float | None]:
    """One estimate's metrics over the given episodes (success in percent)."""
    if not rows:
        return {m: None for m in METRICS} | {"episodes": 0}
    success = [r for r in rows if r["success"]]
    return {
        "success_rate": 100.0 * len(success) / len(rows),
        "steps_all": float(np.mean([r["steps_all"] for r in rows])),
        "steps_success": float(np.mean([r["steps"] for r in success])) if success else None,
        "excess_path": float(np.mean([r["excess"] for r in success])) if success else None,
        "episodes": len(rows),
    }


def mean_sd(values: Iterable[float | None]) -> dict[str, float | None]:
    """Unweighted mean and sample SD (ddof 1) of the non-missing values."""
    vals = [v for v in values if v is not None and not math.isnan(v)]
    if not vals:
        return {"mean": None, "sd": None, "n": 0}
    return {"mean": float(np.mean(vals)),
            "sd": float(np.std(vals, ddof=1)) if len(vals) > 1 else None,
            "n": len(vals)}


def format_mean_sd(mean: float | None, sd: float | None = None, digits: int = 2, *, missing: str = "–",
                   sep: str = " ± ", fmt: str | None = None) -> str:
    """'mean ± sd'; just the mean when there is no SD; ``missing`` when there is no value.

    ``fmt`` (a format spec such as ``".3f"``) overrides ``digits``.
    """
    spec = fmt or f".{digits}f"
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return missing
    if sd is None or (isinstance(sd, float) and math.isnan(sd)):
        return format(mean, spec)
    return f"{format(mean, spec)}{sep}{format(sd, spec)}"


def aggregate(per_estimate: Sequence[dict[str, float | None]]) -> dict[str, Any]:
    out: dict[str, Any] = {m: mean_sd(e[m] for e in per_estimate) for m in METRICS}
    rates = [e["success_rate"] for e in per_estimate if e["success_rate"] is not None]
    out["success_range"] = [min(rates), max(rates)] if rates else None
    return out


def solve_curve(rows: Sequence[dict[str, Any]], cap: int) -> list[float]:
    """Fraction of episodes solved in t or fewer steps, t = 0..cap."""
    counts = np.zeros(cap + 1)
    for r in rows:
        if r["success"] and r["steps"] <= cap:
            counts[r["steps"]] += 1
    return (np.cumsum(counts) / max(len(rows), 1)).tolist()


def level_key(randomness: float) -> str:
    return repr(float(randomness))


def summarise(rows: Iterable[dict[str, Any]], cap: int) -> dict[str, Any]:
    """``summary.json``'s "conditions" mapping from episode rows."""
    grouped: dict[str, dict[int, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        grouped[row["condition"]][row["estimate"]].append(row)
    conditions: dict[str, Any] = {}
    for condition, by_estimate in grouped.items():
        estimates = sorted(by_estimate)
        overall = [estimate_metrics(by_estimate[e]) for e in estimates]
        levels = sorted({r["randomness"] for e in estimates for r in by_estimate[e]})
        per_level = {level_key(level): [estimate_metrics([r for r in by_estimate[e] if r["randomness"] == level])
                                        for e in estimates] for level in levels}
        curves = np.array([solve_curve(by_estimate[e], cap) for e in estimates])
        # Beside each mean and SD across estimates: its 95 % interval with the world as the unit.
        ci = condition_intervals([r for e in estimates for r in by_estimate[e]], METRICS)
        conditions[condition] = {
            "overall": _with_intervals(aggregate(overall), ci["overall"]),
            "by_randomness": {key: _with_intervals(aggregate(per), ci["by_level"][level])
                              for level, (key, per) in zip(levels, per_level.items())},
            "identical_estimates": ci["identical_estimates"],
            "estimates": [dict(m, estimate=e) for e, m in zip(estimates, overall)],
            "estimates_by_randomness": per_level,
            "solve_curve": {"mean": curves.mean(axis=0).tolist(),
                            "sd": (curves.std(axis=0, ddof=1) if len(estimates) > 1
                                   else np.zeros(cap + 1)).tolist()},
            "diagnostics": _diagnostics([r for e in estimates for r in by_estimate[e]]),
        }
    return conditions


def _with_intervals(agg: dict[str, Any], intervals: dict[str, Any]) -> dict[str, Any]:
    """``aggregate``'s {metric: {mean, sd, n}} with each interval's ci95, se_worlds and worlds added."""
    for m, interval in intervals.items():
        agg[m] |= interval.as_dict()
    return agg


def _diagnostics(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    reasons: dict[str, int] = defaultdict(int)
    for r in rows:
        for k, v in r["failure_reasons"].items():
            reasons[k] += v
    steps = max(sum(r["steps"] for r in rows), 1)
    return {
        "episodes": len(rows),
        "planner_calls": int(sum(r["planner_calls"] for r in rows)),
        "planner_failures": int(sum(r["planner_failures"] for r in rows)),
        "failure_reasons": dict(reasons),
        "fallback_step_share": sum(r["fallback_steps"] for r in rows) / steps,
        "resamples_adopted": int(sum(r["resamples_adopted"] for r in rows)),
        "plan_time_s": float(sum(r["plan_time_s"] for r in rows)),
        "model_time_s": float(sum(r["model_time_s"] for r in rows)),
        "wall_time_s": float(sum(r["wall_time_s"] for r in rows)),
    }
