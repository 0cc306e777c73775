"""Paired differences of a run's conditions to a baseline, as plain-text tables (computed in
:mod:`prism_plan.metrics.paired`).

    python -m prism_plan.reporting.paired RUN_DIR [RUN_DIR ...] --baseline memory+astar

Several folders of one protocol (the same world seeds) are pooled, e.g. a second
folder that ran some conditions with fewer estimates.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from prism_plan.metrics.paired import (
    DEFAULT_BASELINES,
    PAIRED_BASELINE,
    PAIRED_METRICS,
    PairingError,
    choose_baseline,
    paired_differences,
)

__all__ = ["DEFAULT_BASELINES", "PAIRED_BASELINE", "PAIRED_METRICS", "PairingError", "choose_baseline",
           "format_tables", "main", "paired_differences", "read_rows"]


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
    from prism_plan.runs.store import DB_NAME, ResultsStore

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
