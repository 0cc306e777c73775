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
``se_worlds``, a cluster bootstrap over worlds (:mod:`prism_plan.stats`), the
Wilcoxon signed-rank p-value of the per-world mean differences (``wilcoxon_p``),
and its Holm adjustment across the whole matrix, per metric (``holm_p``);
``distinguishable`` marks a difference whose adjusted p is below 0.05 and whose
interval excludes zero.

    python -m prism_plan.reporting.paired RUN_DIR [RUN_DIR ...] --baseline memory+astar

Several folders of one protocol (the same world seeds) are pooled, e.g. a second
folder that ran some conditions with fewer estimates.
"""

from __future__ import annotations

import math
import sys
from collections import defaultdict
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from prism_plan.intervals import adjust_family, paired_stats
from prism_plan.metrics import level_key, mean_sd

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
    """Add each metric's world-clustered interval and Wilcoxon p (prism_plan.intervals.paired_stats)."""
    if keyed:
        for m, extra in paired_stats(keyed, PAIRED_METRICS).items():
            summary[m] |= {k: v for k, v in extra.items() if k != "mean"}
    return summary


def choose_baseline(conditions: Iterable[str]) -> str | None:
    """The default baseline of a run: the first of :data:`DEFAULT_BASELINES` it has, else None."""
    present = set(conditions)
    return next((b for b in DEFAULT_BASELINES if b in present), None)


def _cell(d: dict[str, Any], digits: int) -> str:
    if d["mean"] is None:
        return "—"
    sd = "" if d["sd"] is None else f" ± {d['sd']:.{digits}f}"
    return f"{d['mean']:+.{digits}f}{sd}"


def _ci(d: dict[str, Any], digits: int) -> str:
    ci = d.get("ci95")
    return "—" if not ci else f"[{ci[0]:+.{digits}f}, {ci[1]:+.{digits}f}]"


def _p(d: dict[str, Any]) -> str:
    p = d.get("holm_p")
    return "—" if p is None else f"{p:.3f}{'*' if d.get('distinguishable') else ''}"


def format_tables(diffs: dict[str, dict[str, Any]], baseline: str) -> str:
    """Plain-text tables: overall, then one per metric with a column per randomness level."""
    names = list(diffs)
    width = max([len(n) for n in names] + [9])
    levels = sorted({lv for d in diffs.values() for lv in d["by_randomness"]}, key=float)
    title = (f"Paired differences to {baseline} (condition − baseline; mean ± SD across estimates; "
             "success in percentage points; 95 % CI and SE over worlds; Holm: Wilcoxon p adjusted "
             "across the matrix; * distinguishable from zero)")
    header = (f"{'condition':<{width}}  {'pairs':>6}  {'est.':>4}  {'Δ steps (all)':>16}  "
              f"{'± SE pairs':>10}  {'SE worlds':>9}  {'95 % CI':>17}  {'Holm p':>7}  {'Δ success (pp)':>16}  "
              f"{'95 % CI':>17}  {'Holm p':>7}")
    lines = [title, "", header]
    for n in names:
        o = diffs[n]["overall"]
        se, sw = o["steps_all"]["se_pairs"], o["steps_all"].get("se_worlds")
        lines.append(f"{n:<{width}}  {o['pairs']:>6}  {o['steps_all']['n']:>4}  {_cell(o['steps_all'], 3):>16}  "
                     f"{'' if se is None else f'{se:.3f}':>10}  {'' if sw is None else f'{sw:.3f}':>9}  "
                     f"{_ci(o['steps_all'], 2):>17}  {_p(o['steps_all']):>7}  {_cell(o['success'], 2):>16}  "
                     f"{_ci(o['success'], 1):>17}  {_p(o['success']):>7}")
    for metric, title, digits in (("steps_all", "Δ all-episode steps", 3), ("success", "Δ success (pp)", 2)):
        lines += ["", f"{title} by randomness level",
                  f"{'condition':<{width}}  " + "  ".join(f"{'r=' + lv:>16}" for lv in levels)]
        for n in names:
            by = diffs[n]["by_randomness"]
            lines.append(f"{n:<{width}}  " + "  ".join(
                f"{_cell(by[lv][metric], digits) if lv in by else '—':>16}" for lv in levels))
    return "\n".join(lines)


def read_rows(run_dirs: Sequence[Path]) -> list[dict[str, Any]]:
    """The episode rows of one or more run folders of one protocol (e.g. a second folder with fewer estimates).

    An episode stored in two folders must agree in success and all-episode steps, else
    :class:`PairingError`; it is kept once.
    """
    from prism_plan.store import DB_NAME, ResultsStore

    seen: dict[tuple, dict[str, Any]] = {}
    for run_dir in run_dirs:
        db = Path(run_dir) / DB_NAME
        if not db.is_file():
            raise PairingError(f"no results database at {str(db)!r}; give run folders written by prism-plan compare")
        with ResultsStore.open_existing(db) as store:
            for r in store.episode_summaries():
                key = (r["condition"], r["estimate"], r["randomness"], r["episode"])
                old = seen.setdefault(key, r)
                if old is not r and (old["success"], old["steps_all"]) != (r["success"], r["steps_all"]):
                    raise PairingError(f"{key[0]} estimate {key[1]}, randomness {key[2]}, episode {key[3]} is "
                                       f"stored in two folders with different outcomes; they are not one protocol")
    return list(seen.values())


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m prism_plan.reporting.paired RUN_DIR [RUN_DIR...] --baseline COND``: print the tables."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m prism_plan.reporting.paired",
                                     description="Paired differences of every condition of a run to a baseline.")
    parser.add_argument("run_dirs", type=Path, nargs="+", metavar="RUN_DIR",
                        help="run folder(s) with results.sqlite; several folders of one protocol are pooled")
    parser.add_argument("--baseline", default=None,
                        help=f"baseline condition (default: the first present of {', '.join(DEFAULT_BASELINES)})")
    parser.add_argument("--complete-only", action="store_true",
                        help="leave out estimates that have fewer pairs than the baseline (a run stopped part-way)")
    args = parser.parse_args(argv)
    try:
        rows = read_rows(args.run_dirs)
        baseline = args.baseline or choose_baseline(r["condition"] for r in rows)
        if baseline is None:
            raise PairingError(f"no default baseline ({', '.join(DEFAULT_BASELINES)}) in these runs; "
                               "name one with --baseline")
        diffs = paired_differences(rows, baseline, complete_only=args.complete_only)
        print(format_tables(diffs, baseline))
        partial = {c: d["partial_estimates"] for c, d in diffs.items() if d["partial_estimates"]}
        if partial:
            print("\nleft out (incomplete estimates): "
                  + "; ".join(f"{c} estimate(s) {', '.join(map(str, e))}" for c, e in partial.items()))
    except ValueError as exc:  # PairingError, or a database this prism-plan cannot read (UserError)
        print(f"error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
