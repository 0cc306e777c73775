"""Tables 1-3 as rows of formatted cells, ours beside the paper's where it has a number."""

from __future__ import annotations

from typing import Any

from prism_plan.episodes import outcomes
from prism_plan.errors import UserError
from prism_plan.runs import worlds as world_source
from prism_plan.metrics.summary import METRICS, format_mean_sd
from prism_plan.reporting import paper_values as paper
from prism_plan.reporting.data import RunData, label


def fmt(mean: float | None, sd: float | None = None, digits: int = 2) -> str:
    """'mean ± sd' (just the mean when there is no SD, '–' when there is no value)."""
    return format_mean_sd(mean, sd, digits)


def cell(ours: dict[str, Any] | None, published: tuple[float, float] | None,
         digits: int = 2) -> dict[str, Any]:
    """One table cell: our mean ± SD across estimates, its 95 % interval over worlds, the paper's,
    and ours minus the paper's mean."""
    mean = None if ours is None else ours.get("mean")
    ci = None if ours is None else ours.get("ci95")
    out: dict[str, Any] = {"ours": fmt(mean, None if ours is None else ours.get("sd"), digits),
                           "ci": None if not ci or mean is None else f"[{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]",
                           "paper": None, "delta": None}
    if published is not None:
        out["paper"] = fmt(published[0], published[1], digits)
        if mean is not None:
            out["delta"] = f"{mean - published[0]:+.{digits}f}"
    return out


def _range(rng: list[float] | None, published: tuple[float, float] | None) -> dict[str, Any]:
    out: dict[str, Any] = {"ours": "–" if not rng else f"{rng[0]:.1f} to {rng[1]:.1f}",
                           "paper": None, "delta": None}
    if published is not None:
        out["paper"] = f"{published[0]:.1f} to {published[1]:.1f}"
    return out


def _percent(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}"


def planner_outcomes(run: RunData, cond: str) -> dict[str, Any]:
    """outcomes.rates of a condition's stored diagnostics (empty diagnostics: no calls)."""
    kind = next((c["kind"] for c in run.conditions if c["condition"] == cond), "planner")
    return outcomes.rates(run.summary.get(cond, {}).get("diagnostics") or {}, kind)


def table3(run: RunData) -> list[dict[str, Any]]:
    """Overall performance per condition (Table 3, plus the two successful-episode columns
    and the planner-failure and fallback rates of prism_plan.episodes.outcomes)."""
    rows = []
    for cond in run.ids:
        r = planner_outcomes(run, cond)
        overall = run.overall(cond)
        paper_world = world_source.compares_to_paper(run.config)  # other worlds: no paper values
        published = paper.TABLE3.get(cond, {}) if paper_world else {}
        excess_paper = paper.OVERALL_EXCESS.get(cond) if paper_world else None
        estimates = run.summary.get(cond, {}).get("estimates", [])
        rows.append({
            "condition": cond, "label": label(cond),
            "estimates": len(estimates),
            "episodes": sum(e["episodes"] for e in estimates),
            "in_paper": paper_world and cond in paper.TABLE3,
            "identical": bool(run.summary.get(cond, {}).get("identical_estimates")),
            "failure_rate": _percent(r["failure_rate"]), "fallback_rate": _percent(r["fallback_rate"]),
            "mostly_fallback": r["mostly_fallback"], "outcomes": outcomes.describe(r),
            "exploration": f"{100 * r['exploration_share']:.1f}",
            "cells": [
                cell(overall and overall["success_rate"], published.get("success_rate")),
                cell(overall and overall["steps_all"], published.get("steps_all")),
                cell(overall and overall["steps_success"], None),
                cell(overall and overall["excess_path"], excess_paper),
                _range(overall and overall["success_range"], published.get("success_range")),
            ],
        })
    return rows


TABLE3_HEADINGS = ("Success rate (%)", "All-episode steps", "Successful-episode steps",
                   "Successful-episode excess path", "Estimate-level success range (%)")


def table1_primary(run: RunData) -> list[str]:
    """The conditions Table 1 shows first: the paper's that this run has (all, if it has none or its
    worlds are not the paper's)."""
    if not world_source.compares_to_paper(run.config):
        return list(run.ids)
    return [c for c in run.ids if c in paper.TABLE1] or list(run.ids)


def source_labels(config: Any) -> dict[float, str]:
    """What the levels of another source than the paper's generator stand for ("rooms per side 2"); {} otherwise."""
    if config.world.source == "generated":
        return {}
    try:
        return world_source.world_source(config).level_labels() or {}
    except UserError:  # a report of a run whose source is no longer installed
        return {}


def table1(run: RunData, conditions: list[str] | None = None) -> list[dict[str, Any]]:
    """Per-level outcomes: one group per randomness level, one row per condition (Table 1)."""
    groups = []
    paper_world = world_source.compares_to_paper(run.config)
    labels = world_source.level_labels(run.config) or source_labels(run.config)  # bucket ranges, a family's values
    for level in run.levels:
        rows = []
        for cond in run.ids if conditions is None else conditions:
            ours = run.by_level(cond, level)
            published = (paper.table1(cond, level) or {}) if paper_world else {}
            rows.append({"condition": cond, "label": label(cond),
                         "identical": bool(run.summary.get(cond, {}).get("identical_estimates")),
                         "cells": [cell(ours and ours[m], published.get(m)) for m in METRICS]})
        groups.append({"level": f"{level:.2f}", "label": labels.get(float(level)), "rows": rows})
    return groups


TABLE1_HEADINGS = tuple(paper.METRIC_NAMES[m] for m in METRICS)


def _percent_file(data: dict[str, Any]) -> bool:
    """Whether a worldmodel-eval.json holds percentages: its "units" hint, else any value above 1."""
    units = data.get("units")
    if isinstance(units, str):
        return not units.lower().startswith("frac")
    if isinstance(units, dict) and units:
        return not any(str(u).lower().startswith("frac") for u in units.values())
    for section in ("checkpoints", "baselines"):
        for metrics in (data.get(section) or {}).values():
            for key, (_, is_percent) in paper.TABLE2_METRICS.items():
                v = metrics.get(key) if isinstance(metrics, dict) else None
                if is_percent and isinstance(v, (int, float)) and v > 1.0:
                    return True
    for key, (_, is_percent) in paper.TABLE2_METRICS.items():
        v = (data.get("mean") or {}).get(key)
        if is_percent and isinstance(v, (int, float)) and v > 1.0:
            return True
    return False


def _as_percent(key: str, value: Any, percent_file: bool) -> float | None:
    """Accuracy-like values in percent, whichever unit the evaluation file used."""
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if not paper.TABLE2_METRICS[key][1] or percent_file:
        return float(value)
    return 100.0 * float(value)


_T2_DIGITS = {"macro_iou": 3, "brier": 3, "ece": 3, "cross_entropy": 3}
#: Table 2's columns: the paper's eight, then cross-entropy per unknown cell (not in the paper).
T2_KEYS = (*paper.TABLE2_METRICS, "cross_entropy")
_T2_EXTRA_HEADINGS = {"cross_entropy": "CE per unknown cell (nats)"}


def _t2_models(data: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """{model: {"estimates", "mean", "sd", "oracle"}}; an older file's top-level rows are the GAN's."""
    models = data.get("models")
    if isinstance(models, dict) and models:
        return {k: v for k, v in models.items() if isinstance(v, dict)}
    if data.get("checkpoints") or data.get("mean"):
        return {"gan": {"estimates": data.get("checkpoints") or {}, "mean": data.get("mean") or {},
                        "sd": data.get("sd") or {}, "oracle": False}}
    return {}


def _gap_text(name: str, gap: dict[str, float]) -> str:
    parts = []
    for key, what in (("cross_entropy_pct", "cross-entropy"), ("brier_pct", "Brier")):
        if key in gap:
            parts.append(f"{what} {gap[key]:+.1f} % of the oracle's")
    for key, what in (("unknown_cell_accuracy_points", "unknown-cell accuracy"), ("goal_top1_points", "goal top-1")):
        if key in gap:
            parts.append(f"{what} {gap[key]:+.2f} points")
    return f"{name}: " + ", ".join(parts)


def table2(run: RunData) -> dict[str, Any] | None:
    """The direct world-model evaluation (Table 2) when worldmodel-eval.json is present.

    One group of rows per evaluated world model (its estimates, then mean ± SD; an oracle is
    labelled as the oracle), the trivial guesses, the paper's rows, and how far each learned
    model is from the oracle.
    """
    data = run.worldmodel_eval
    if not data:
        return None
    units = _percent_file(data)
    paper_world = world_source.compares_to_paper(run.config)  # other worlds: no paper rows or values

    def pct(k: str, v: Any) -> float | None:
        return _as_percent(k, v, units) if k in paper.TABLE2_METRICS else (
            float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None)

    def values(metrics: dict[str, Any]) -> list[str]:
        return [fmt(pct(k, metrics.get(k)), None, _T2_DIGITS.get(k, 2)) for k in T2_KEYS]

    groups = []
    for name, m in _t2_models(data).items():
        mean, sd = m.get("mean") or {}, m.get("sd") or {}
        mean_row = []
        for k in T2_KEYS:
            mv, sv = pct(k, mean.get(k)), pct(k, sd.get(k))
            published = paper.TABLE2_MEAN.get(k) if name == "gan" and paper_world else None
            mean_row.append(cell({"mean": mv, "sd": sv if len(m.get("estimates") or {}) > 1 else None}
                                 if mv is not None else None, published, _T2_DIGITS.get(k, 2)))
        groups.append({"name": name, "oracle": bool(m.get("oracle")),
                       "label": f"{name} (oracle: knows the generator; a Monte Carlo estimate of its posterior)" if m.get("oracle") else name,
                       "rows": [{"name": k, "cells": values(v)} for k, v in (m.get("estimates") or {}).items()
                                if isinstance(v, dict)],
                       "mean": mean_row})
    baselines = [{"name": name, "cells": values(m)} for name, m in (data.get("baselines") or {}).items()
                 if isinstance(m, dict)]
    published = [{"name": f"GAN Checkpoint {i + 1}", "cells": [
        fmt(m.get(k), None, _T2_DIGITS.get(k, 2)) for k in T2_KEYS]}
        for i, m in enumerate(paper.TABLE2_CHECKPOINTS.values())] if paper_world else []
    cfg = data.get("config") if isinstance(data.get("config"), dict) else {}
    info = ", ".join(f"{k} {cfg[k]}" for k in ("worlds", "snapshots", "budgets", "samples") if k in cfg)
    gaps = [_gap_text(name, g) for name, g in (data.get("gaps") or {}).items() if isinstance(g, dict)]
    gan = next((g for g in groups if g["name"] == "gan"), None)
    return {"headings": [paper.TABLE2_METRICS[k][0] if k in paper.TABLE2_METRICS else _T2_EXTRA_HEADINGS[k]
                         for k in T2_KEYS],
            "groups": groups, "info": info, "gaps": gaps,
            "oracle": next((g["name"] for g in groups if g["oracle"]), None),
            # The GAN's rows under the names older templates read.
            "checkpoints": gan["rows"] if gan else [], "mean": gan["mean"] if gan else [],
            "baselines": baselines, "paper": published}


def diagnostics(run: RunData) -> list[dict[str, Any]]:
    """Where the steps came from and where the time went, per condition: planner calls by outcome."""
    out = []
    for cond in run.ids:
        d = run.summary.get(cond, {}).get("diagnostics")
        if not d:
            continue
        r = planner_outcomes(run, cond)
        exceptions = ", ".join(f"{k}: {v:,}" for k, v in r["exception_types"].items())
        out.append({
            "condition": cond, "label": label(cond), "episodes": d["episodes"], "planner_calls": r["calls"],
            "outcomes": [{"n": r["counts"][o], "detail": exceptions if o == outcomes.EXCEPTION else ""}
                         for o in outcomes.OUTCOMES],
            # Reason keys this version does not know (a newer navigation loop's), shown as stored.
            "other": ", ".join(f"{k}: {v:,}" for k, v in r["counts"].items() if k not in outcomes.OUTCOMES and v),
            "failure_rate": _percent(r["failure_rate"]), "fallback_rate": _percent(r["fallback_rate"]),
            "mostly_fallback": r["mostly_fallback"],
            "exploration": f"{100 * d['fallback_step_share']:.1f}",
            "resamples": d["resamples_adopted"],
            "plan_ms": f"{1000 * d['plan_time_s'] / max(d['episodes'], 1):.2f}",
            "model_ms": f"{1000 * d['model_time_s'] / max(d['episodes'], 1):.2f}",
            "wall_ms": f"{1000 * d['wall_time_s'] / max(d['episodes'], 1):.2f}",
        })
    return out


OUTCOME_HEADINGS = tuple(o.capitalize() for o in outcomes.OUTCOMES)


_SHORT = {"success_rate": "success (percentage points)", "steps_all": "all-episode steps"}


def _paired_ci(run: RunData, a: str, b: str, metric: str) -> str | None:
    """The 95 % interval over worlds of a − b, paired on the same worlds (None without the rows)."""
    from prism_plan.reporting.paired import PairingError, paired_differences

    if not run.rows:
        return None
    try:
        d = paired_differences(run.rows, b, [a])[a]["overall"]["success" if metric == "success_rate" else metric]
    except PairingError:
        return None
    ci = d.get("ci95")
    return None if not ci else f"[{ci[0]:+.2f}, {ci[1]:+.2f}]"


def comparisons(run: RunData) -> list[dict[str, Any]]:
    """The paper's quoted differences between conditions, ours beside them."""
    out = []
    for a, b, metric, published, where in paper.DIFFERENCES:
        oa, ob = run.overall(a), run.overall(b)
        what = f"{label(a)} − {label(b)}: {_SHORT[metric]}, overall"
        if oa and ob and oa[metric]["mean"] is not None and ob[metric]["mean"] is not None:
            ours = oa[metric]["mean"] - ob[metric]["mean"]
            out.append({"what": what, "ours": f"{ours:+.2f}", "paper": f"{published:+.2f}",
                        "delta": f"{ours - published:+.2f}", "where": where, "ci": _paired_ci(run, a, b, metric)})
        else:
            out.append({"what": what, "ours": None, "paper": f"{published:+.2f}", "delta": None, "where": where,
                        "missing": [label(c) for c in (a, b) if not run.overall(c)]})
    for a, b, metric, below, tied, above in paper.MATCHED:
        what = f"{label(a)} vs {label(b)}: {_SHORT[metric].split(' (')[0]}, estimate by estimate"
        pub = f"lower in {below}, tied in {tied}, higher in {above}"
        ea = {e["estimate"]: e[metric] for e in run.summary.get(a, {}).get("estimates", [])}
        eb = {e["estimate"]: e[metric] for e in run.summary.get(b, {}).get("estimates", [])}
        pairs = [(ea[k], eb[k]) for k in sorted(set(ea) & set(eb)) if ea[k] is not None and eb[k] is not None]
        if pairs:
            counts = (sum(x < y for x, y in pairs), sum(x == y for x, y in pairs), sum(x > y for x, y in pairs))
            ours = f"lower in {counts[0]}, tied in {counts[1]}, higher in {counts[2]}"
            out.append({"what": what, "ours": ours, "paper": pub, "delta": None, "where": "Results"})
        else:
            out.append({"what": what, "ours": None, "paper": pub, "delta": None, "where": "Results",
                        "missing": [label(c) for c in (a, b) if not run.overall(c)]})
    return out
