"""Example episodes drawn as pictures: true map, memory, hypothesis, path taken.

Episodes are re-run from their stored seeds with :func:`prism_plan.harness.replay`
to recover the final memory and world-model hypothesis (the database keeps only
the path).  Replays are budgeted by the episode's stored wall time, so a slow
planner cannot make the report slow; an episode that is not replayed (budget,
or a plug-in that is no longer installed) is still drawn from its stored path
on the regenerated true world.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import BoundaryNorm, LinearSegmentedColormap, ListedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from prism_plan.harness import Condition, replay
from prism_plan.reporting.data import RunData, label
from prism_plan.reporting.figures import DPI, save
from prism_plan.seeds import rng
from prism_plan.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL
from prism_plan.worlds import generate_world

PER_CONDITION = 2
#: At most this many episodes are drawn in one report (keeps generation fast).
MAX_EPISODES = 24
#: Seconds of replay allowed per report, and per episode (judged by its stored wall time).
REPLAY_BUDGET_S = 8.0
REPLAY_EPISODE_MAX_S = 1.0

_TILES = ((UNKNOWN, "unknown", "#c4c4c4"), (EMPTY, "empty", "#ffffff"), (WALL, "wall", "#2f2f2f"),
          (SLIPPERY, "slippery", "#8fc1e3"), (GOAL, "goal", "#f2b705"))
_CMAP = ListedColormap([c for _, _, c in _TILES])
_PATH_CMAP = LinearSegmentedColormap.from_list("path", ["#ff9a8a", "#7f0000"])
_NORM = BoundaryNorm([t - 0.5 for t, _, _ in _TILES] + [_TILES[-1][0] + 0.5], _CMAP.N)


def pick(rows: list[dict[str, Any]], n: int = PER_CONDITION) -> list[dict[str, Any]]:
    """A failure (if any) and a success at the highest level, from the first estimate; deterministic."""
    if not rows:
        return []
    first = min(r["estimate"] for r in rows)
    mine = sorted((r for r in rows if r["estimate"] == first),
                  key=lambda r: (-r["randomness"], r["episode"]))
    chosen: list[dict[str, Any]] = []
    failures = [r for r in mine if not r["success"]]
    successes = [r for r in mine if r["success"]]
    if failures:
        chosen.append(failures[0])
    if successes:
        # The longest success at the highest level shows the most exploration.
        top = successes[0]["randomness"]
        chosen.append(max((r for r in successes if r["randomness"] == top), key=lambda r: r["steps"]))
    for r in mine:
        if len(chosen) >= n:
            break
        if r not in chosen:
            chosen.append(r)
    return chosen[:n]


def _draw(ax: Any, tiles: np.ndarray | None, title: str, world: Any, path: list | None = None) -> None:
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=8)
    if tiles is None:
        ax.set_facecolor("#f4f4f4")
        ax.text(0.5, 0.5, "not available", ha="center", va="center", fontsize=8, transform=ax.transAxes)
        return
    h, w = tiles.shape
    ax.imshow(tiles, cmap=_CMAP, norm=_NORM, interpolation="nearest")
    # Cell borders as two line collections: far cheaper to draw than minor-tick grids.
    ax.hlines(np.arange(-0.5, h, 1), -0.5, w - 0.5, color="#999999", linewidth=0.3)
    ax.vlines(np.arange(-0.5, w, 1), -0.5, h - 0.5, color="#999999", linewidth=0.3)
    if path:
        # Colour runs from light (first moves) to dark (last moves), so revisits stay readable.
        pts = np.asarray([(c, r) for r, c in path], dtype=float)
        if len(pts) > 1:
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            ax.add_collection(LineCollection(segs, cmap=_PATH_CMAP, norm=Normalize(0, len(segs)),
                                             array=np.arange(len(segs)), linewidths=2.0, capstyle="round"))
        ax.plot(pts[-1, 0], pts[-1, 1], "X", color="#7f0000", markersize=7)
    ax.plot(world.start[1], world.start[0], "o", color="#2ca02c", markersize=7, markeredgecolor="black")
    ax.plot(world.goal[1], world.goal[0], "*", color="black", markersize=9, markerfacecolor="none")


def _condition(row: dict[str, Any]) -> Condition:
    return Condition(row["condition"], row["world_model"], row["decision"], row["kind"],
                     row["world_model_estimate"])


def draw_condition(run: RunData, cond: dict[str, Any], rows: list[dict[str, Any]], out_dir: Path,
                   name: str, budget: dict[str, float]) -> dict[str, Any]:
    """One figure for one condition: a row of four panels per chosen episode."""
    # A fixed layout (no tight/constrained layout pass): these figures are the report's bulk.
    row_h, legend_h, width = 2.75, 0.35, 9.2
    height = row_h * len(rows) + legend_h
    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    notes = []
    for i, row in enumerate(rows):
        world, memory, hypothesis = None, None, None
        note = ""
        if row["wall_time_s"] <= REPLAY_EPISODE_MAX_S and budget["left"] > 0:
            t0 = time.perf_counter()
            try:
                world, result = replay(run.config, _condition(cond), row["estimate"], row["randomness"],
                                       row["episode"])
                memory, hypothesis = result.last_memory, result.last_hypothesis
                if [list(p) for p in result.path] != [list(p) for p in row["path"]]:
                    note = "the replay's path differs from the stored one (stored path drawn)"
            except Exception as exc:  # noqa: BLE001 - a plug-in may be gone or broken; still draw
                first = str(exc).splitlines()[0] if str(exc) else ""
                note = f"not replayed ({type(exc).__name__}: {first})"
            budget["left"] -= time.perf_counter() - t0
        else:
            note = "not replayed (episode too slow for the report's time budget)"
        if world is None:
            world = generate_world(run.config.world.size, row["randomness"], rng(row["world_seed"]),
                                   run.config.world)
        outcome = (f"reached the goal in {row['steps']} steps (shortest {row['shortest']})" if row["success"]
                   else f"failed after {row['steps']} steps ({(row['terminated'] or 'step cap').replace('-', ' ')})")
        top = height - i * row_h  # inches from the bottom
        fig.text(0.012, (top - 0.12) / height, f"randomness {row['randomness']:.2f}, estimate "
                 f"{row['estimate'] + 1}, episode {row['episode']}: {outcome}", fontsize=9, weight="bold",
                 va="top")
        panels = ((world.tiles, "true map"), (memory, "memory at the end"),
                  (hypothesis, "world model's hypothesis, overlaid"), (world.tiles, "path taken"))
        size = 2.0  # panel side, inches
        for j, (tiles, title) in enumerate(panels):
            ax = fig.add_axes(((0.12 + j * (size + 0.3)) / width, (top - 0.55 - size) / height,
                               size / width, size / height))
            _draw(ax, tiles, title, world, row["path"] if j == 3 else None)
        notes.append({"episode": row["episode"], "randomness": f"{row['randomness']:.2f}",
                      "estimate": row["estimate"] + 1, "success": row["success"], "note": note})
    fig.legend(handles=[Patch(facecolor=c, edgecolor="#777", label=n) for _, n, c in _TILES],
               loc="lower center", ncol=5, fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.0))
    return {"label": label(cond["condition"]), "file": save(fig, out_dir, name, tight=False), "episodes": notes}


def example_episodes(run: RunData, out_dir: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """Figures per condition (at most MAX_EPISODES episodes) and the conditions left out."""
    by_cond: dict[str, list[dict[str, Any]]] = {}
    for r in run.rows:
        by_cond.setdefault(r["condition"], []).append(r)
    budget = {"left": REPLAY_BUDGET_S}
    figures, skipped, drawn = [], [], 0
    for k, cond in enumerate(run.conditions):
        chosen = pick(by_cond.get(cond["condition"], []))
        if not chosen:
            continue
        if drawn + len(chosen) > MAX_EPISODES:
            skipped.append(label(cond["condition"]))
            continue
        figures.append(draw_condition(run, cond, chosen, out_dir, f"episodes-{k + 1:02d}.png", budget))
        drawn += len(chosen)
    return figures, skipped
