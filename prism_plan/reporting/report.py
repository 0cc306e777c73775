"""``write_report(run_dir)``: RUN_DIR/index.html, its figures, and ompl-benchmark.log.

Everything comes from the run folder: the results database (metrics are
recomputed from its episodes), config.toml, run.json and the optional
worldmodel-eval.json, plus the sidecars of the checkpoints used.  The page is
rendered by Jinja2 with autoescaping, so names coming from plug-ins are text.

The page is a function of the folder: two reports of one folder differ only in
the line that says when the page was generated (``GENERATED_MARK``), and it
names no absolute path of the machine (paths are relative to the run folder,
or package-relative).
"""

from __future__ import annotations

import re
import shlex
import time
from pathlib import Path
from typing import Any

import jinja2

from prism_plan.runs import worlds as world_source
from prism_plan.reporting import checkpoints, episodes, figures, protocol, tables
from prism_plan.reporting import paper_values as paper
from prism_plan.reporting.benchmark_log import LOG_NAME, write_benchmark_log
from prism_plan.reporting.data import RunData, load_run
from prism_plan.runs.folder import atomic_write_text
from prism_plan.errors import UserError

REPORT_NAME = "index.html"
#: The one line of the page that changes between reports of one folder carries this class.
GENERATED_MARK = 'id="generated"'
FIGURES_DIR = "figures"
OWN_FIGURES = ("fig*.png", "matrix-*.png", "episodes-*.png", "training-*.png")


def _environment() -> jinja2.Environment:
    return jinja2.Environment(loader=jinja2.PackageLoader("prism_plan", "templates"),
                              autoescape=True, undefined=jinja2.StrictUndefined,
                              trim_blocks=True, lstrip_blocks=True)


def reproduce_command(run: RunData) -> str:
    """A compare command that reruns exactly this matrix with the stored configuration."""
    planners = [c for c in run.conditions if c["kind"] == "planner"]
    policies = [c["condition"] for c in run.conditions if c["kind"] == "policy"]
    parts = ["prism-plan", "compare", "--config", "RUN_DIR/config.toml"]
    if planners:
        parts += ["--world-models", ",".join(dict.fromkeys(c["world_model"] for c in planners)),
                  "--planners", ",".join(dict.fromkeys(c["decision"] for c in planners))]
    parts += ["--policies", ",".join(policies)] if policies else ["--no-dqn"]
    parts += ["--out", "NEW_RUN_DIR"]
    return " ".join(shlex.quote(p) for p in parts)


def shown_command(command: str | None) -> str | None:
    """run.json's command with the machine's paths taken out: --out's folder is RUN_DIR
    (this folder, wherever it now is); other absolute paths keep their last part."""
    if not command:
        return command
    try:
        parts = shlex.split(command)
    except ValueError:
        return command
    shown = []
    for i, part in enumerate(parts):
        if i and parts[i - 1] == "--out":
            part = "RUN_DIR"
        elif part.startswith("--out="):
            part = "--out=RUN_DIR"
        elif part.startswith("/"):
            part = f".../{Path(part).name}"
        shown.append(part)
    return " ".join(shlex.quote(p) for p in shown)


_QUOTED_ABSOLUTE = re.compile(r'"(/[^"]*)"')


def shown_config(text: str, run_dir: Path) -> str:
    """config.toml as the page shows it: each quoted absolute path (a checkpoint folder, a
    MovingAI map) written as :func:`~prism_plan.reporting.checkpoints.shown_path` shows it."""
    return _QUOTED_ABSOLUTE.sub(lambda m: '"' + checkpoints.shown_path(m.group(1), run_dir) + '"', text)


def _figures(run: RunData, out: Path) -> dict[str, Any]:
    cap = world_source.largest_cap(run.config)
    sd = ("World model + planner conditions and learned policies have a panel each, on their own scale. "
          "Error bars: sample SD across the estimate-level values, stopped at the quantity's bounds")
    paper_world = world_source.compares_to_paper(run.config)
    levels = ("levels (scenario-bucket ranges)" if world_source.is_fixed_map(run.config) else "goal-randomness levels"
              if run.config.world.source == "generated" else f"the {run.config.world.source} source's levels")
    dashed = {"fig2": " Dashed lines with hollow markers: the paper's Table 1 values (shifted slightly right so both "
                      "stay visible).", "fig4": " Dashed, hollow: the paper's Table 1.",
              "fig6": " Dashed, hollow: the paper's Table 1."} if paper_world else {}
    if len(figures.figure_ids(run)) < len(run.ids):
        sd += (". With this many conditions the line plots show the A* pairings and the learned "
               "policies; every condition is in the tables and the heat map")
    return {
        "fig2": {"file": figures.level_plot(run, "steps_all", "all-episode steps", out, "fig2-steps.png"),
                 "title": f"Figure 2. All-episode steps across {levels}",
                 "caption": f"Mean across estimates of each estimate's mean steps at that level; failed "
                            f"episodes count the {cap}-step cap. {sd}.{dashed.get('fig2', '')}"},
        "fig3": figures.difference_plot(run, out, "fig3-difference.png"),
        "fig4": {"file": figures.level_plot(run, "success_rate", "success rate (%)", out, "fig4-success.png"),
                 "title": f"Figure 4. Success rate across {levels}",
                 "caption": f"Percentage of episodes reaching the goal within {cap} steps, mean across "
                            f"estimates. {sd}.{dashed.get('fig4', '')}"},
        "fig5": {"file": figures.solve_curve_plot(run, out, "fig5-solve-curve.png"),
                 "title": "Figure 5. Cumulative solve rate",
                 "caption": "For each step budget t, the share of episodes solved in t or fewer steps, "
                            "computed within each estimate over all levels pooled; the line is the mean of "
                            "the estimate-level curves and the shaded band ± their sample SD (within 0–100 %). The paper "
                            "publishes no numbers for this figure."},
        "fig6": {"file": figures.level_plot(run, "excess_path", "excess path (moves)", out, "fig6-excess.png"),
                 "title": f"Figure 6. Successful-episode excess path across {levels}",
                 "caption": "Executed moves beyond the breadth-first shortest path on the true map, over "
                            f"successful episodes only (failures excluded). {sd}.{dashed.get('fig6', '')} "
                            "Few successes (e.g. weak policies) make this an easy subset."},
        "heatmap": figures.heatmap(run, out, "matrix-heatmap.png"),
        "reliability": figures.reliability_plot(run, out, "fig-reliability.png"),
    }


def _read_summary(path: Path) -> dict[str, Any] | None:
    import json

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def paired_baseline(run: RunData) -> str | None:
    """The paired table's baseline: the run's default (memory+astar first); a folder without its
    database: the one its summary.json was paired with."""
    from prism_plan.reporting.paired import choose_baseline
    from prism_plan.runs.folder import SUMMARY_NAME

    if run.rows:
        return choose_baseline(run.ids)
    stored = (_read_summary(run.run_dir / SUMMARY_NAME) or {}).get("paired") or {}
    return stored.get("baseline") or choose_baseline(run.ids)


def paired_rows(run: RunData) -> list[dict[str, Any]]:
    """Paired differences to the baseline per condition, overall and per level (best first), each
    with its world-clustered 95 % interval and Holm-adjusted Wilcoxon p.

    Read from summary.json (``compare`` stores them) when it holds the intervals, else computed
    from the rows.
    """
    from prism_plan.metrics.summary import level_key
    from prism_plan.reporting.paired import paired_differences
    from prism_plan.runs.folder import SUMMARY_NAME

    baseline = paired_baseline(run)
    stored = (_read_summary(run.run_dir / SUMMARY_NAME) or {}).get("paired") or {}
    current = all("holm_p" in d["overall"]["steps_all"] for d in (stored.get("conditions") or {}).values())
    if stored.get("baseline") == baseline and stored.get("conditions") and (current or not run.rows):
        diffs = stored["conditions"]
    elif run.rows and baseline in run.ids:
        diffs = paired_differences(run.rows, baseline)
    else:
        return []

    def cell(d: dict[str, Any], digits: int = 2) -> dict[str, Any]:
        if d.get("mean") is None:
            return {"text": "–", "ci": None, "p": None, "mark": False}
        sd = "" if d.get("sd") is None else f" ± {d['sd']:.2f}"
        ci = d.get("ci95")
        p = d.get("holm_p")
        return {"text": f"{d['mean']:+.2f}{sd}",
                "ci": None if not ci else f"[{ci[0]:+.{digits}f}, {ci[1]:+.{digits}f}]",
                "p": None if p is None else (f"{p:.3f}" if p >= 0.001 else "< 0.001"),
                "mark": bool(d.get("distinguishable"))}

    out = []
    for cond, d in diffs.items():
        steps = d["overall"]["steps_all"]
        if steps.get("mean") is None:
            continue
        out.append({"condition": cond, "steps": cell(steps), "success": cell(d["overall"]["success"], 1),
                    "pairs": d["overall"]["pairs"], "order": steps["mean"],
                    "identical": bool(steps.get("identical") and d["overall"]["success"].get("identical")),
                    "levels": [cell(d["by_randomness"].get(level_key(lv), {}).get("steps_all", {}))
                               for lv in run.levels]})
    return sorted(out, key=lambda r: r["order"])


def world_note(config: Any) -> dict[str, Any] | None:
    """What a run on another generator than the paper's plays (a world family, a plug-in source), for the
    report's opening; None for the paper's generator and for fixed maps (their own paragraph)."""
    world = config.world
    if world.source == "generated" or world_source.is_fixed_map(config):
        return None
    try:
        source = world_source.world_source(config)
        labels, goal_known = source.level_labels() or {}, bool(source.goal_known)
    except UserError:  # a report of a run whose source is no longer installed
        labels, goal_known = {}, False
    return {"source": world.source, "split": config.protocol.split, "connectivity": world.connectivity,
            "goal_known": goal_known,
            "labels": [{"value": f"{v:.2f}", "label": lab} for v, lab in sorted(labels.items())]}


def context(run: RunData, out: Path) -> dict[str, Any]:
    info = run.run_info or {}
    figs = _figures(run, out)
    wms, pls, _ = figures.matrix(run)
    proto = run.config.protocol
    ep_figs, ep_skipped = episodes.example_episodes(run, out)
    missing_fig3 = [c for c in figures.FIG3_CONDITIONS if c not in run.summary]
    return {
        "run_name": run.run_dir.resolve().name,
        "generated": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "has_database": run.has_database,
        "n_conditions": len(run.ids), "n_episodes": run.n_episodes,
        "estimates": proto.estimates, "episodes_per_level": proto.episodes_per_level,
        "levels": ", ".join(f"{x:.2f}" for x in run.levels), "cap": world_source.largest_cap(run.config),
        "size": run.config.world.size,
        "fixed_map": world_source.describe(run.config),  # [world] source = "movingai": what the run plays
        "paper_world": world_source.compares_to_paper(run.config),  # the paper's values apply only then
        "world_note": world_note(run.config),
        "level_noun": "randomness level" if run.config.world.source == "generated" else "level",
        "protocol": protocol.describe(run),
        "paper_protocol": (proto.estimates == 5 and proto.episodes_per_level == 200
                           and run.config.navigation.max_steps == 100),
        "conditions": [{"id": c["condition"], "label": run.label(c["condition"]), "world_model": c["world_model"],
                        "decision": c["decision"], "kind": c["kind"],
                        "fixed": c["world_model_estimate"], "in_paper": c["condition"] in paper.PAPER_NAMES}
                       for c in run.conditions],
        "table3": tables.table3(run), "table3_headings": tables.TABLE3_HEADINGS,
        "table1": tables.table1(run, tables.table1_primary(run)), "table1_headings": tables.TABLE1_HEADINGS,
        "table1_rest": tables.table1(run, [c for c in run.ids if c not in tables.table1_primary(run)]),
        "table2": tables.table2(run),
        "comparisons": tables.comparisons(run) if world_source.compares_to_paper(run.config) else [],
        "paired": (paired := paired_rows(run)), "paired_baseline": paired_baseline(run),
        "paired_intervals": any(r["steps"]["ci"] for r in paired),
        "figs": figs, "fig3_paper": paper.FIGURE3, "fig3_missing": [run.label(c) for c in missing_fig3],
        "matrix_world_models": wms, "matrix_planners": pls,
        "policies": [run.label(c["condition"]) for c in run.conditions if c["kind"] == "policy"],
        "episode_figs": ep_figs, "episodes_skipped": ep_skipped,
        "training": checkpoints.curves(run, out),
        "made_from": checkpoints.made_from(run),
        "diagnostics": tables.diagnostics(run), "outcome_headings": tables.OUTCOME_HEADINGS,
        "command": shown_command(info.get("command")), "reproduce": reproduce_command(run),
        "run_info": info, "environment": info.get("environment") or {},
        "wall_time": info.get("wall_time_s"),
        "started": _utc(info.get("started")), "finished": _utc(info.get("finished")),
        "config_text": shown_config(run.config_text, out), "log_name": LOG_NAME,
        "has_worldmodel_eval": run.worldmodel_eval is not None,
        "paper_names": paper.PAPER_NAMES,
    }


def _utc(t: float | None) -> str | None:
    return None if t is None else time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(t))


def write_report(run_dir: Path, compress_log: bool = False) -> Path:
    """Write RUN_DIR/index.html, RUN_DIR/figures/*.png and RUN_DIR/ompl-benchmark.log (.log.gz if compress_log).

    Raises RunFolderError (a ValueError) if RUN_DIR is not a run folder.
    """
    t0 = time.perf_counter()
    run = load_run(Path(run_dir))
    out = run.run_dir / FIGURES_DIR
    # Figures of a previous report (e.g. of conditions since removed) must not linger.
    for pattern in OWN_FIGURES:
        for old in out.glob(pattern):
            old.unlink()
    ctx = context(run, out)
    if run.has_database:
        ctx["log_name"] = write_benchmark_log(run, compress=compress_log).name
    else:  # a published folder keeps the log it was made with
        ctx["log_name"] = next((n for n in (LOG_NAME + ".gz", LOG_NAME) if (run.run_dir / n).is_file()), None)
    ctx["generation_s"] = f"{time.perf_counter() - t0:.1f}"
    html = _environment().get_template("report.html.j2").render(**ctx)
    path = run.run_dir / REPORT_NAME
    atomic_write_text(path, html)
    return path
