"""The paper's Figures 2-6 and the world-model x planner heat maps, as PNG files.

Matplotlib's object API with the Agg canvas (no pyplot, no global backend
state), so reports can be written from any process, headless.  Our values are
solid lines with filled markers; the paper's, where it has a number, are dashed
with hollow markers in the same colour.  Condition colours never include grey
(the page keeps grey for the paper's values), error bars and bands stop at the
bounds of their quantity (a rate is within 0-100 %, steps and excess path are
not negative), and the line plots give world model + planner conditions and
learned policies a panel each, on their own scale.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from prism_plan.runs import worlds as world_source
from prism_plan.reporting import paper_values as paper
from prism_plan.reporting.data import RunData

DPI = 110
FIG3_CONDITIONS = ("dqn-memory", "gan+astar")


def text(s: str) -> str:
    """Plug-in names as literal text: a '$' would start matplotlib mathtext."""
    return s.replace("$", r"\$")


#: Indices of the grey entries of matplotlib's tab10 and tab20, left out of the palette.
_GREYS = {"tab10": (7,), "tab20": (14, 15)}


def colours(ids: list[str]) -> dict[str, Any]:
    """A colour per condition, from tab10 (tab20 for more than nine), greys left out."""
    import matplotlib

    name = "tab10" if len(ids) <= 9 else "tab20"
    cmap = matplotlib.colormaps[name]
    palette = [cmap(i) for i in range(cmap.N) if i not in _GREYS[name]]
    return {c: palette[i % len(palette)] for i, c in enumerate(ids)}


def bounds(metric: str, cap: int) -> tuple[float, float | None]:
    """The range a metric's values can take (None: no upper bound)."""
    return {"success_rate": (0.0, 100.0), "steps_all": (0.0, float(cap)),
            "steps_success": (0.0, float(cap))}.get(metric, (0.0, None))


def clipped_errors(ys: list[float], sds: list[float], lo: float, hi: float | None) -> np.ndarray:
    """Asymmetric error bars of ± SD that stop at the quantity's bounds ([lower, upper] rows)."""
    y, sd = np.asarray(ys, dtype=float), np.asarray(sds, dtype=float)
    lower = np.minimum(sd, np.maximum(y - lo, 0.0))
    upper = sd if hi is None else np.minimum(sd, np.maximum(hi - y, 0.0))
    return np.vstack([lower, upper])


def new_figure(width: float = 8.6, height: float = 4.3) -> tuple[Figure, Any]:
    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def save(fig: Figure, out_dir: Path, name: str, tight: bool = True) -> str:
    out_dir.mkdir(parents=True, exist_ok=True)
    # Light PNG compression: a third of the save time for ~20 % larger files.
    fig.savefig(out_dir / name, dpi=DPI, bbox_inches="tight" if tight else None,
                pil_kwargs={"compress_level": 2})
    return f"{out_dir.name}/{name}"


def _legend(ax: Any, with_paper: bool, below: bool = False) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if with_paper:
        handles += [Line2D([], [], color="black", marker="o", linestyle="-"),
                    Line2D([], [], color="black", marker="o", markerfacecolor="white", linestyle="--")]
        labels += ["ours (mean ± SD across estimates)", "paper (Table 1)"]
    if not handles:
        return
    if below:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(0.0, -0.16), fontsize=8, frameon=False,
                  ncol=1)
    else:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)


#: More lines than this make a line plot unreadable; the full matrix is in the heat map.
MAX_LINES = 10


def figure_ids(run: RunData) -> list[str]:
    """The conditions drawn in line plots: all of them, or for a big matrix the
    reference-A* pairings, the paper's conditions and the policies."""
    if len(run.ids) <= MAX_LINES:
        return list(run.ids)
    keep = [c for c in run.ids if c in paper.TABLE1 or c.endswith("+astar") or "+" not in c]
    return keep or list(run.ids[:MAX_LINES])


def _is_policy(run: RunData, cond: str) -> bool:
    kind = next((c["kind"] for c in run.conditions if c["condition"] == cond), None)
    return kind == "policy" if kind in ("policy", "planner") else "+" not in cond


def _level_panel(ax: Any, run: RunData, ids: list[str], col: dict[str, Any], metric: str) -> bool:
    """Draw one panel of a level plot; True if it shows paper values."""
    lo, hi = bounds(metric, world_source.largest_cap(run.config))
    paper_world = world_source.compares_to_paper(run.config)  # other worlds: no paper values
    with_paper = False
    for cond in ids:
        xs, ys, es = [], [], []
        for level in run.levels:
            m = run.by_level(cond, level)
            if m and m[metric]["mean"] is not None:
                xs.append(level)
                ys.append(m[metric]["mean"])
                es.append(m[metric]["sd"] or 0.0)
        if xs:
            ax.errorbar(xs, ys, yerr=clipped_errors(ys, es, lo, hi), marker="o", capsize=3, color=col[cond],
                        label=text(run.label(cond)))
        pub = [(lv, v[metric]) for lv, v in sorted(paper.TABLE1.get(cond, {}).items())] if paper_world else []
        if pub:
            with_paper = True
            py = [p[1][0] for p in pub]
            ax.errorbar([p[0] + 0.012 for p in pub], py, yerr=clipped_errors(py, [p[1][1] for p in pub], lo, hi),
                        marker="o", markerfacecolor="white", linestyle="--", capsize=2, alpha=0.75,
                        color=col[cond])
    labels = world_source.level_labels(run.config)  # a MovingAI run's levels are bucket ranges
    generated = run.config.world.source == "generated"  # a family's levels are its own parameter's
    ax.set_xlabel("scenario buckets" if labels else ("goal randomness" if generated else "level"))
    ax.set_xticks(run.levels)
    if labels:
        ax.set_xticklabels([labels.get(float(lv), f"{lv:g}").replace("buckets ", "") for lv in run.levels])
    ax.grid(alpha=0.3)
    return with_paper


def level_plot(run: RunData, metric: str, ylabel: str, out_dir: Path, name: str) -> str:
    """A Table 1 metric against randomness: mean with SD error bars, the paper's beside it.

    World model + planner conditions and learned policies get a panel each, with its
    own y scale, so that the policies' range does not flatten the planners' differences.
    """
    ids = figure_ids(run)
    col = colours(ids)
    groups = [(title, [c for c in ids if _is_policy(run, c) == policy])
              for title, policy in (("world model + planner", False), ("learned policies", True))]
    groups = [g for g in groups if g[1]]
    if len(groups) < 2:
        fig, ax = new_figure()
        with_paper = _level_panel(ax, run, ids, col, metric)
        ax.set_ylabel(ylabel)
        _legend(ax, with_paper)
        return save(fig, out_dir, name)
    rows = max(len(g[1]) for g in groups) + 2
    fig = Figure(figsize=(10.5, 3.9 + 0.17 * rows), dpi=DPI)
    FigureCanvasAgg(fig)
    bottom = (0.17 * rows + 0.75) / (3.9 + 0.17 * rows)
    fig.subplots_adjust(left=0.07, right=0.98, top=0.93, bottom=bottom, wspace=0.22)
    for i, (title, members) in enumerate(groups):
        ax = fig.add_subplot(1, 2, i + 1)
        with_paper = _level_panel(ax, run, members, col, metric)
        ax.set_title(title, fontsize=10)
        if i == 0:
            ax.set_ylabel(ylabel)
        _legend(ax, with_paper, below=True)
    return save(fig, out_dir, name, tight=False)


def _fit(xs: list[float], ys: list[float]) -> tuple[float, float, float]:
    slope, intercept = np.polyfit(xs, ys, 1)
    pred = slope * np.asarray(xs) + intercept
    ss_tot = float(np.sum((np.asarray(ys) - np.mean(ys)) ** 2))
    r2 = 1.0 - float(np.sum((np.asarray(ys) - pred) ** 2)) / ss_tot if ss_tot > 0 else float("nan")
    return float(slope), float(intercept), r2


def difference_plot(run: RunData, out_dir: Path, name: str) -> dict[str, Any] | None:
    """Figure 3: DQN+memory minus A*+GAN all-episode steps per level, with a fitted line."""
    a, b = FIG3_CONDITIONS
    if a not in run.summary or b not in run.summary:
        return None
    xs, ys = [], []
    for level in run.levels:
        ma, mb = run.by_level(a, level), run.by_level(b, level)
        if ma and mb and ma["steps_all"]["mean"] is not None and mb["steps_all"]["mean"] is not None:
            xs.append(level)
            ys.append(ma["steps_all"]["mean"] - mb["steps_all"]["mean"])
    if len(xs) < 2:
        return None
    slope, intercept, r2 = _fit(xs, ys)
    fig, ax = new_figure(7.4, 4.0)
    ax.plot(xs, ys, "o", color="tab:blue", label="ours: difference of condition means")
    grid = np.linspace(min(xs), max(xs), 50)
    ax.plot(grid, slope * grid + intercept, "-", color="tab:blue",
            label=f"ours: fit, slope {slope:.2f}, R² {r2:.2f}")
    if world_source.compares_to_paper(run.config):  # other worlds: no paper points
        levels = sorted(set(paper.TABLE1[a]) & set(paper.TABLE1[b]))
        pub = [paper.TABLE1[a][lv]["steps_all"][0] - paper.TABLE1[b][lv]["steps_all"][0] for lv in levels]
        p_slope, p_int, _ = _fit(levels, pub)
        ax.plot(levels, pub, "o", markerfacecolor="white", color="tab:orange", label="paper: Table 1 differences")
        ax.plot(grid, p_slope * grid + p_int, "--", color="tab:orange",
                label=f"paper: fit, slope {paper.FIGURE3['slope']:.2f}, R² {paper.FIGURE3['r2']:.2f}")
    ax.axhline(0, color="0.5", linewidth=0.8)
    ax.set_xlabel("goal randomness" if run.config.world.source == "generated" else "level")
    ax.set_ylabel("steps: DQN+memory − A*+GAN")
    ax.set_xticks(run.levels)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return {"file": save(fig, out_dir, name), "slope": slope, "r2": r2, "points": len(xs)}


def solve_curve_plot(run: RunData, out_dir: Path, name: str) -> str:
    """Figure 5: the cumulative solve rate, mean across estimates with an SD band."""
    fig, ax = new_figure()
    ids = figure_ids(run)
    col = colours(ids)
    for cond in ids:
        curve = run.summary.get(cond, {}).get("solve_curve")
        if not curve:
            continue
        mean, sd = np.asarray(curve["mean"]) * 100, np.asarray(curve["sd"]) * 100
        t = np.arange(len(mean))
        ax.plot(t, mean, color=col[cond], label=text(run.label(cond)))
        ax.fill_between(t, np.clip(mean - sd, 0, 100), np.clip(mean + sd, 0, 100), color=col[cond], alpha=0.2,
                        linewidth=0)
    ax.set_xlabel("step budget t")
    ax.set_ylabel("episodes solved in ≤ t steps (%)")
    ax.set_ylim(-2, 102)
    ax.grid(alpha=0.3)
    _legend(ax, with_paper=False)
    return save(fig, out_dir, name)


def matrix(run: RunData) -> tuple[list[str], list[str], dict[tuple[str, str], str]]:
    """World models (rows) x planners (columns) of the planner conditions."""
    cells = {(c["world_model"], c["decision"]): c["condition"] for c in run.conditions
             if c["kind"] == "planner" and c["condition"] in run.summary}
    wms = list(dict.fromkeys(k[0] for k in cells))
    pls = list(dict.fromkeys(k[1] for k in cells))
    return wms, pls, cells


def _scale(values: np.ndarray, lo: float, hi: float | None) -> tuple[float, float]:
    """A colour range spanning this metric's values (within its bounds), never empty."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return lo, hi if hi is not None else lo + 1.0
    vmin, vmax = float(finite.min()), float(finite.max())
    if vmax - vmin < 1e-9:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    return max(vmin, lo), vmax if hi is None else min(vmax, hi)


def heatmap(run: RunData, out_dir: Path, name: str) -> str | None:
    """Success and all-episode steps for every world model x planner pairing, each on its own colour scale."""
    wms, pls, cells = matrix(run)
    if not cells:
        return None
    panel = min(3.4 + 0.9 * len(pls), 8.0)
    fig = Figure(figsize=(2 * panel, 1.9 + 0.5 * len(wms)), dpi=DPI)
    FigureCanvasAgg(fig)
    specs = (("success_rate", "success rate (%)", "RdYlGn"), ("steps_all", "all-episode steps", "RdYlGn_r"))
    for i, (metric, title, cmap) in enumerate(specs):
        ax = fig.add_subplot(1, 2, i + 1)
        grid = np.full((len(wms), len(pls)), np.nan)
        for (w, p), cond in cells.items():
            m = run.overall(cond)
            if m and m[metric]["mean"] is not None:
                grid[wms.index(w), pls.index(p)] = m[metric]["mean"]
        lo, hi = _scale(grid, *bounds(metric, world_source.largest_cap(run.config)))
        im = ax.imshow(grid, cmap=cmap, vmin=lo, vmax=hi, aspect="auto")
        for r in range(len(wms)):
            for c in range(len(pls)):
                v = grid[r, c]
                rgb = im.cmap(im.norm(v))[:3] if not np.isnan(v) else (1, 1, 1)
                dark = 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2] < 0.45
                ax.text(c, r, "–" if np.isnan(v) else f"{v:.1f}", ha="center", va="center", fontsize=9,
                        color="white" if dark else "black")
        ax.set_xticks(range(len(pls)), [text(p) for p in pls], rotation=30, ha="right", fontsize=8)
        ax.set_yticks(range(len(wms)), [text(w) for w in wms], fontsize=8)
        ax.set_xlabel("planner")
        if i == 0:
            ax.set_ylabel("world model")
        ax.set_title(f"{title}; colour scale {lo:.1f} to {hi:.1f}", fontsize=10)
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    return save(fig, out_dir, name)


def reliability_plot(run: RunData, out_dir: Path, name: str) -> dict[str, Any] | None:
    """Reliability diagram from worldmodel-eval.json: predicted P(wall) of unknown cells against the
    observed wall frequency, one line per world model with probabilities (bins pooled over estimates)."""
    data = (run.worldmodel_eval or {}).get("reliability")
    if not isinstance(data, dict) or not data:
        return None
    models = (run.worldmodel_eval or {}).get("models") or {}
    fig, ax = new_figure(5.6, 4.6)
    ax.plot([0, 1], [0, 1], color="0.6", linestyle=":", linewidth=1, label="perfect calibration")
    col = colours(list(data))
    drawn = []
    for model, bins in data.items():
        if not isinstance(bins, dict):
            continue
        pts = [(p, o, n) for p, o, n in zip(bins.get("predicted") or [], bins.get("observed") or [],
                                            bins.get("count") or []) if p is not None and o is not None and n]
        if not pts:
            continue
        total = sum(n for _, _, n in pts)
        xs, ys, ns = zip(*pts)
        oracle = " (oracle)" if (models.get(model) or {}).get("oracle") else ""
        ax.plot(xs, ys, marker="o", color=col[model], label=text(f"{model}{oracle}"), linewidth=1.5)
        ax.scatter(xs, ys, s=[8 + 400 * n / total for n in ns], color=col[model], alpha=0.35, linewidths=0)
        drawn.append(model)
    if not drawn:
        return None
    ax.set_xlim(0, 1); ax.set_ylim(0, 1)
    ax.set_xlabel("predicted P(wall) of an unknown cell (bin mean)")
    ax.set_ylabel("observed wall frequency")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    return {"file": save(fig, out_dir, name), "title": "Reliability of P(wall)",
            "caption": "Unknown cells of the Table 2 snapshots binned by the predicted wall probability (15 "
                       "equal-width bins, pooled over each model's estimates; the GAN: the mean of its samples); "
                       "marker area is the share of cells in the bin. On the dotted diagonal a model's stated "
                       "probability is the frequency it comes true. Drawn: " + ", ".join(drawn) + "."}
