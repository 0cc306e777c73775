"""Paired differences between conditions of one run: the same cases, the same estimate.

Every condition of a run plays the same protocol cases: the world of case
(randomness, episode) is drawn from the protocol seed alone, so the episode of a
condition and the episode of a baseline with the same (estimate, randomness,
episode) key share their world.  Differences taken pair by pair remove the
between-world variance that dominates a comparison of two separately averaged
conditions.

Per estimate, the difference is the mean over its pairs of (condition − baseline)
for all-episode steps (failures count the step cap, as the paper's metric) and for
success (in percentage points); it is then summarised like every other metric of
the project: the unweighted mean and the sample SD across estimates, overall and
per randomness level.  ``se_pairs`` is the standard error of the pooled pair
differences (all estimates together); it counts each world once per estimate, so it
understates the uncertainty.  The honest measure is beside it: ``ci95`` and
``se_worlds``, a cluster bootstrap over worlds (:mod:`prism_plan.metrics.stats`), the
Wilcoxon signed-rank p-value of the per-world mean differences (``wilcoxon_p``),
and its Holm adjustment across the whole matrix, per metric (``holm_p``);
``distinguishable`` marks a difference whose adjusted p is below 0.05 and whose
interval excludes zero.

(plain-text tables of a run folder: ``python -m prism_plan.reporting.paired RUN_DIR``)

Several folders of one protocol (the same world seeds) are pooled, e.g. a second
folder that ran some conditions with fewer estimates.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from prism_plan.metrics.intervals import adjust_family, paired_stats
from prism_plan.metrics.summary import level_key, mean_sd

#: The two paired quantities: all-episode steps and success (0/1, shown in percentage points).
PAIRED_METRICS = ("steps_all", "success")

Key = tuple[int, float, int]

#: The control every condition is paired with in summaries and reports, the first a run has:
#: the memory map alone (what every world model adds to), else the rule with no learning.
DEFAULT_BASELINES = ("memory+astar", "centre-prior+astar")
PAIRED_BASELINE = DEFAULT_BASELINES[0]


class PairingError(ValueError):
    """The rows cannot be paired as asked (unknown baseline, or pairs on different worlds)."""


def _value(row: dict[str, Any], metric: str) -> float:
    return 100.0 * float(bool(row["success"])) if metric == "success" else float(row[metric])


def _by_key(rows: Iterable[dict[str, Any]]) -> dict[str, dict[Key, dict[str, Any]]]:
    out: dict[str, dict[Key, dict[str, Any]]] = defaultdict(dict)
    for r in rows:
        out[r["condition"]][(int(r["estimate"]), float(r["randomness"]), int(r["episode"]))] = r
    return out


def _summary(diffs: dict[int, list[dict[str, float]]]) -> dict[str, Any]:
    """{metric: {mean, sd, n, per_estimate, se_pairs}, "pairs": n} from per-estimate lists of pair differences."""
    estimates = sorted(diffs)
    out: dict[str, Any] = {"pairs": sum(len(diffs[e]) for e in estimates)}
    for m in PAIRED_METRICS:
        per_estimate = {e: float(np.mean([d[m] for d in diffs[e]])) for e in estimates if diffs[e]}
        pooled = [d[m] for e in estimates for d in diffs[e]]
        se = float(np.std(pooled, ddof=1) / math.sqrt(len(pooled))) if len(pooled) > 1 else None
        out[m] = mean_sd(per_estimate.values()) | {"per_estimate": per_estimate, "se_pairs": se}
    return out


def paired_differences(rows: Iterable[dict[str, Any]], baseline: str,
                       conditions: Sequence[str] | None = None,
                       complete_only: bool = False) -> dict[str, dict[str, Any]]:
    """Paired differences (condition − baseline) for every condition of ``rows`` but the baseline.

    ``rows`` are stored episode rows (``ResultsStore.episodes()`` or ``episode_summaries()``;
    only condition, estimate, randomness, episode, world_seed, success and steps_all are read).
    Returns ``{condition: {"overall": S, "by_randomness": {level_key: S}, "unpaired": n}}`` where
    ``S = {"pairs": n, "steps_all": D, "success": D}`` and ``D`` holds the mean and SD across
    estimates of the per-estimate mean difference, the per-estimate values and ``se_pairs``.
    Success differences are in percentage points.  Episodes without a partner are left out and
    counted in ``unpaired``.  With ``complete_only``, an estimate with fewer pairs than the
    baseline has episodes in it (a run stopped part-way: its levels would be unevenly
    represented) is left out whole (counted in ``unpaired``) and listed in
    ``partial_estimates``.  Raises :class:`PairingError` for an unknown baseline or a pair whose
    world seeds differ (rows from different protocols).
    """
    grouped = _by_key(rows)
    if baseline not in grouped:
        known = ", ".join(sorted(grouped)) or "none"
        raise PairingError(f"baseline {baseline!r} has no episodes here; conditions with episodes: {known}")
    base = grouped[baseline]
    wanted = [c for c in (conditions if conditions is not None else sorted(grouped)) if c != baseline]
    out: dict[str, dict[str, Any]] = {}
    for cond in wanted:
        mine = grouped.get(cond, {})
        overall: dict[int, list[dict[str, float]]] = defaultdict(list)
        levels: dict[float, dict[int, list[dict[str, float]]]] = defaultdict(lambda: defaultdict(list))
        keyed: dict[Key, dict[str, float]] = {}
        shared = sorted(set(mine) & set(base))
        partial: list[int] = []
        if complete_only:
            per_base: dict[int, int] = defaultdict(int)
            per_mine: dict[int, int] = defaultdict(int)
            for key in base:
                per_base[key[0]] += 1
            for key in shared:
                per_mine[key[0]] += 1
            partial = sorted(e for e in per_mine if per_mine[e] < per_base[e])
            shared = [k for k in shared if k[0] not in partial]
        for key in shared:
            a, b = mine[key], base[key]
            if "world_seed" in a and "world_seed" in b and a["world_seed"] != b["world_seed"]:
                raise PairingError(f"{cond} and {baseline} played different worlds at estimate {key[0]}, "
                                   f"randomness {key[1]}, episode {key[2]} (world seeds {a['world_seed']} and "
                                   f"{b['world_seed']}); pair only conditions of one run")
            d = {m: _value(a, m) - _value(b, m) for m in PAIRED_METRICS}
            overall[key[0]].append(d)
            levels[key[1]][key[0]].append(d)
            keyed[key] = d
        out[cond] = {"overall": _with_stats(_summary(overall), keyed),
                     "by_randomness": {level_key(lv): _with_stats(_summary(levels[lv]),
                                                                  {k: d for k, d in keyed.items() if k[1] == lv})
                                       for lv in sorted(levels)},
                     "unpaired": len(mine) - len(shared), "partial_estimates": partial}
    adjust_family(out, PAIRED_METRICS)
    return out


def _with_stats(summary: dict[str, Any], keyed: dict[Key, dict[str, float]]) -> dict[str, Any]:
    """Add each metric's world-clustered interval and Wilcoxon p (prism_plan.metrics.intervals.paired_stats)."""
    if keyed:
        for m, extra in paired_stats(keyed, PAIRED_METRICS).items():
            summary[m] |= {k: v for k, v in extra.items() if k != "mean"}
    return summary


def choose_baseline(conditions: Iterable[str]) -> str | None:
    """The default baseline of a run: the first of :data:`DEFAULT_BASELINES` it has, else None."""
    present = set(conditions)
    return next((b for b in DEFAULT_BASELINES if b in present), None)
