"""The scaling page of a study folder: STUDY/index.html, STUDY/scaling.json, STUDY/figures/scaling.png.

The page lists the study's run folders (each keeps its own full report) and, when
they hold two or more grid sizes, the scaling section: a table of every condition
at every size and a figure of success, steps and per-step times against size
(log axes for size, steps and times).  Like the run report it is a function of
the folders: two pages of one study differ only in the generated line.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator

from prism_plan.reporting.figures import DPI, text
from prism_plan.reporting.report import FIGURES_DIR, GENERATED_MARK, REPORT_NAME, _environment
from prism_plan.runs.folder import atomic_write_text, require_run
from prism_plan.runs.scaling import collect, metric, world_readings

SCALING_JSON = "scaling.json"
SCALING_FIGURE = "scaling.png"
__all__ = ["GENERATED_MARK", "SCALING_FIGURE", "SCALING_JSON", "write_scaling_report"]

#: Line styles and markers by planner, colours by world model (both in first-seen order).
_STYLES = (("-", "o"), ("--", "s"), (":", "^"), ("-.", "D"), ((0, (5, 1)), "v"), ((0, (1, 1)), "P"))
#: The figure's panels: (metric, y label, log y, error key).
PANELS = (("success", "success (%)", False, "success_se"),
          ("steps_all", "all-episode steps", True, "steps_all_se"),
          ("model_ms_per_step", "world model, ms per step", True, None),
          ("plan_ms_per_step", "planner, ms per step", True, None))


def _styles(data: dict[str, Any]) -> dict[str, tuple[Any, Any, str]]:
    import matplotlib

    info = data["info"]
    wms = list(dict.fromkeys(info[c]["world_model"] for c in data["conditions"]))
    decisions = list(dict.fromkeys(info[c]["decision"] for c in data["conditions"]))
    cmap = matplotlib.colormaps["tab10"]
    palette = [cmap(i) for i in range(cmap.N) if i != 7]
    out = {}
    for c in data["conditions"]:
        line, marker = _STYLES[decisions.index(info[c]["decision"]) % len(_STYLES)]
        out[c] = (palette[wms.index(info[c]["world_model"]) % len(palette)], line, marker)
    return out


def scaling_figure(data: dict[str, Any], path: Path) -> None:
    """Four panels against grid size: success, all-episode steps, world-model and planner ms per step."""
    styles = _styles(data)
    sizes = data["sizes"]
    fig = Figure(figsize=(12, 9.2), dpi=DPI, layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    for ax, (key, ylabel, logy, err) in zip(axes, PANELS):
        for c in data["conditions"]:
            points = metric(data, c, key)
            if not points:
                continue
            xs, ys = zip(*points)
            colour, line, marker = styles[c]
            yerr = None
            if err is not None:
                errs = dict(metric(data, c, err))
                yerr = [errs.get(x, 0.0) for x in xs]
            ax.errorbar(xs, ys, yerr=yerr, color=colour, linestyle=line, marker=marker, markersize=5,
                        linewidth=1.4, capsize=2, label=text(c))
        ax.set_xscale("log")
        ax.set_xticks(sizes, [f"{s}×{s}" for s in sizes])
        ax.xaxis.set_minor_locator(NullLocator())
        if logy:
            ax.set_yscale("log")
            ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
            ax.yaxis.set_minor_locator(NullLocator())
        else:
            ax.set_ylim(min(0.0, ax.get_ylim()[0]), 102)
        ax.set_xlabel("grid size (cells a side, log scale)")
        ax.set_ylabel(ylabel + (" (log scale)" if logy else ""))
        ax.grid(True, which="major", alpha=0.3)
    caps = data["caps"]
    axes[1].plot(sizes, [caps[s] for s in sizes], color="#808087", linewidth=1, linestyle=(0, (2, 2)))
    handles = [Line2D([], [], color=styles[c][0], linestyle=styles[c][1], marker=styles[c][2], label=text(c))
               for c in data["conditions"]]
    handles.append(Line2D([], [], color="#808087", linestyle=(0, (2, 2)), label="step cap"))
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 5), fontsize=9, frameon=False)
    FigureCanvasAgg(fig).print_png(str(path))


def _fmt(value: float | None, digits: int, se: float | None = None) -> str:
    if value is None:
        return "–"
    out = f"{value:.{digits}f}"
    return out if se is None else f"{out} ± {se:.{digits}f}"


def _ms(value: float | None) -> str:
    if value is None:
        return "–"
    return f"{value:.3f}" if value < 1 else f"{value:.2f}" if value < 100 else f"{value:.0f}"


def table_rows(data: dict[str, Any]) -> list[dict[str, Any]]:
    """The scaling table: one row per condition and size, grouped by condition."""
    rows = []
    for c in data["conditions"]:
        for r in (r for r in data["rows"] if r["condition"] == c):
            rows.append({"condition": c, "size": r["size"], "cap": data["caps"][r["size"]],
                         "episodes": r["episodes"], "success": _fmt(r["success"], 1, r["success_se"]),
                         "steps_all": _fmt(r["steps_all"], 1, r["steps_all_se"]),
                         "steps_solved": _fmt(r["steps_solved"], 1),
                         "model": _ms(r["model_ms_per_step"]), "plan": _ms(r["plan_ms_per_step"]),
                         "plan_call": _ms(r["plan_ms_per_call"]), "wall": _ms(r["wall_ms_per_step"]),
                         "fallback": _fmt(None if r["fallback_share"] is None else 100 * r["fallback_share"], 0)})
    return rows


def world_rows(worlds: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The generator's readings table: one row per size and randomness level."""
    rows = []
    for w in worlds:
        for i, lv in enumerate(w["levels"]):
            half = lv["goal_half_width"]
            rows.append({"size": w["size"], "first": i == 0, "worlds": w["worlds_per_level"],
                         "randomness": f"{lv['randomness']:g}",
                         "half": "anywhere" if half is None else f"{half} ({2 * half + 1}×{2 * half + 1})",
                         "free": _fmt(100 * lv["free"], 1), "component": _fmt(100 * lv["start_component"], 1),
                         "shortest": _fmt(lv["shortest"], 1), "manhattan": _fmt(lv["manhattan"], 1)})
    return rows


def write_scaling_report(study: Path) -> Path:
    """Write the study page, its data and (with two or more sizes) its figure; returns the page's path."""
    started = time.perf_counter()
    data = collect(study)
    configs = {size: require_run(study / data["folders"][size]) for size in data["sizes"]}
    for store, _config in configs.values():
        store.close()
    configs = {size: config for size, (_store, config) in configs.items()}
    several = len(data["sizes"]) >= 2
    figure = None
    if several:
        (study / FIGURES_DIR).mkdir(exist_ok=True)
        scaling_figure(data, study / FIGURES_DIR / SCALING_FIGURE)
        figure = f"{FIGURES_DIR}/{SCALING_FIGURE}"
    data["worlds"] = [world_readings(configs[size]) for size in data["sizes"]]
    atomic_write_text(study / SCALING_JSON, json.dumps(data, indent=1, sort_keys=True))
    episodes = {p["episodes_per_level"] for p in data["protocol"].values()}
    estimates = {p["estimates"] for p in data["protocol"].values()}
    levels = {tuple(p["randomness_levels"]) for p in data["protocol"].values()}
    html = _environment().get_template("scaling.html.j2").render(
        study_name=study.resolve().name, sizes=data["sizes"], several=several, figure=figure,
        folders=[{"size": s, "folder": data["folders"][s], "cap": data["caps"][s],
                  "report": (study / data["folders"][s] / REPORT_NAME).is_file()} for s in data["sizes"]],
        rows=table_rows(data), worlds=world_rows(data["worlds"]), n_conditions=len(data["conditions"]),
        episodes=", ".join(str(e) for e in sorted(episodes)), estimates=", ".join(str(e) for e in sorted(estimates)),
        levels="; ".join(", ".join(f"{x:g}" for x in lv) for lv in sorted(levels)),
        generated=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        generation_s=f"{time.perf_counter() - started:.1f}",
        caps_auto=all(data["caps"][s] == s * s for s in data["sizes"]))
    path = study / REPORT_NAME
    atomic_write_text(path, html)
    return path
