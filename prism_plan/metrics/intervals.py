"""World-clustered intervals for summary.json and the paired tables, from stored episode rows.

:mod:`prism_plan.metrics.stats` works on tables with one row per world (the protocol's
case, (randomness level, episode)) and one column per estimate; this module
builds those tables from episode rows and writes the results into the
dictionaries :mod:`prism_plan.metrics` and :mod:`prism_plan.reporting.paired`
produce, beside the mean and the SD across estimates (which stays: it is the
variability across checkpoints or realisations, a different question).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from prism_plan.metrics import stats

World = tuple[float, int]  # (randomness, episode): the case; its world is drawn from the protocol seed alone


def metric_value(row: Mapping[str, Any], metric: str) -> float:
    """One episode's value of a summary metric; NaN where the metric leaves the episode out."""
    if metric in ("success_rate", "success"):
        return 100.0 * float(bool(row["success"]))
    if metric == "steps_all":
        return float(row["steps_all"])
    if metric == "steps_success":
        return float(row["steps"]) if row["success"] else float("nan")
    if metric == "excess_path":
        return float(row["excess"]) if row["success"] else float("nan")
    raise ValueError(f"unknown metric {metric!r}; known: success_rate, steps_all, steps_success, excess_path")


def table(by_key: Mapping[tuple[int, float, int], float], worlds: Sequence[World],
          estimates: Sequence[int]) -> np.ndarray:
    """worlds × estimates array of the values keyed (estimate, randomness, episode); NaN where absent."""
    w_index = {w: i for i, w in enumerate(worlds)}
    e_index = {e: j for j, e in enumerate(estimates)}
    out = np.full((len(worlds), len(estimates)), np.nan)
    for (e, lv, ep), v in by_key.items():
        out[w_index[(lv, ep)], e_index[e]] = v
    return out


def strata(worlds: Sequence[World]) -> np.ndarray:
    """The level of each world as an integer label (levels are fixed by the design)."""
    levels = sorted({w[0] for w in worlds})
    return np.array([levels.index(w[0]) for w in worlds], dtype=np.int64)


def _keyed(rows: Iterable[Mapping[str, Any]]) -> dict[tuple[int, float, int], Mapping[str, Any]]:
    """Rows keyed (estimate, randomness, episode); a row without an episode number (hand-made rows)
    takes its place among its estimate's rows of that level, the order the protocol plays them."""
    out: dict[tuple[int, float, int], Mapping[str, Any]] = {}
    seen: dict[tuple[int, float], int] = {}
    for r in rows:
        e, lv = int(r["estimate"]), float(r["randomness"])
        ep = int(r["episode"]) if "episode" in r else seen.get((e, lv), 0)
        seen[(e, lv)] = seen.get((e, lv), 0) + 1
        out[(e, lv, ep)] = r
    return out


def condition_intervals(rows: Iterable[Mapping[str, Any]], metrics: Sequence[str]) -> dict[str, Any]:
    """One condition's intervals: ``{"overall": {metric: Interval}, "by_level": {level: {...}},
    "identical_estimates": bool}``.

    The overall interval resamples worlds within each level; a level's resamples its worlds.
    """
    keyed = _keyed(rows)
    worlds = sorted({(k[1], k[2]) for k in keyed})
    estimates = sorted({k[0] for k in keyed})
    labels = strata(worlds)
    tables = {m: table({k: metric_value(r, m) for k, r in keyed.items()}, worlds, estimates) for m in metrics}
    overall = {m: stats.cluster_bootstrap(t, labels) for m, t in tables.items()}
    by_level: dict[float, dict[str, stats.Interval]] = {}
    for code, level in enumerate(sorted({w[0] for w in worlds})):
        mask = labels == code
        by_level[level] = {m: stats.cluster_bootstrap(t[mask]) for m, t in tables.items()}
    identical = all(stats.identical_across_estimates(tables[m]) for m in ("steps_all", "success_rate")
                    if m in tables)
    return {"overall": overall, "by_level": by_level, "identical_estimates": identical}


def paired_stats(pairs: Mapping[tuple[int, float, int], Mapping[str, float]],
                 metrics: Sequence[str]) -> dict[str, dict[str, Any]]:
    """{metric: PairedComparison.as_dict()} of pair differences keyed (estimate, randomness, episode)."""
    worlds = sorted({(k[1], k[2]) for k in pairs})
    estimates = sorted({k[0] for k in pairs})
    labels = strata(worlds)
    out = {}
    for m in metrics:
        diff = table({k: d[m] for k, d in pairs.items()}, worlds, estimates)
        out[m] = stats.paired_comparison(diff, np.zeros_like(diff), labels).as_dict()
    return out


def adjust_family(diffs: dict[str, dict[str, Any]], metrics: Sequence[str], alpha: float = stats.ALPHA) -> None:
    """Holm-adjust, per metric, every comparison of a paired matrix (each condition, overall and
    each level) in place: sets ``holm_p`` and ``distinguishable`` (adjusted p below ``alpha`` and
    the interval excludes zero; the two agree in nearly every case, and requiring both keeps a mark
    honest where they do not)."""
    for m in metrics:
        cells = []
        for d in diffs.values():
            cells.append(d["overall"][m])
            cells.extend(s[m] for s in d["by_randomness"].values())
        adjusted = stats.holm([c.get("wilcoxon_p") for c in cells])
        for c, p in zip(cells, adjusted):
            ci = c.get("ci95")
            c["holm_p"] = p
            c["distinguishable"] = bool(p is not None and p < alpha and ci is not None
                                        and (ci[0] > 0 or ci[1] < 0))
