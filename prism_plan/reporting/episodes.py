"""Example episodes drawn as pictures: true map, memory, hypothesis, path taken.

The database keeps the path; the final memory and world-model hypothesis are
recomputed along it (:func:`prism_plan.reporting.retrace.retrace`: sensing and
the world model re-run cell by cell, on one torch thread).  No planner is
called, so a planner that never returns cannot hang the report, and which
panels appear never depends on the machine's load: one run folder always gives
the same pictures.  An episode whose world model is no longer installed (or
fails) is still drawn from its stored path on the regenerated true world, with
a note.  The drawn episodes are written to examples.json, so a published folder
without its database draws the same ones.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import LinearSegmentedColormap, Normalize, to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from prism_plan.runs.harness import Condition
from prism_plan.runs import worlds as world_source
from prism_plan.reporting.data import EXAMPLES_NAME, RunData, episode_path
from prism_plan.reporting.figures import DPI, save
from prism_plan.reporting.retrace import retrace
from prism_plan.runs.folder import atomic_write_text
from prism_plan.core.seeds import rng
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL
from prism_plan.core.worlds import generate_world

PER_CONDITION = 2
#: At most this many episodes are drawn in one report (keeps generation fast).
MAX_EPISODES = 16
#: What examples.json keeps of each drawn episode's row (and its "path").
EXAMPLE_FIELDS = ("condition", "estimate", "randomness", "episode", "success", "steps", "shortest",
                  "terminated", "bumps", "world_seed")

_TILES = ((UNKNOWN, "unknown", "#c4c4c4"), (EMPTY, "empty", "#ffffff"), (WALL, "wall", "#2f2f2f"),
          (SLIPPERY, "slippery", "#8fc1e3"), (GOAL, "goal", "#f2b705"))
_PATH_CMAP = LinearSegmentedColormap.from_list("path", ["#ff9a8a", "#7f0000"])
#: RGB of each tile code, indexed by code - UNKNOWN.
_RGB = np.asarray([to_rgb(c) for _, _, c in _TILES])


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


def _rgb(tiles: np.ndarray) -> np.ndarray:
    return _RGB[np.clip(tiles, UNKNOWN, GOAL) - UNKNOWN]


def _condition(row: dict[str, Any]) -> Condition:
    return Condition(row["condition"], row["world_model"], row["decision"], row["kind"],
                     row["world_model_estimate"])


@contextmanager
def one_torch_thread() -> Iterator[None]:
    """Run the block on one torch thread, as compare's workers do (restored afterwards).

    The learned models are small; on the default thread count intra-op threads
    made two replayed episodes take 9.7 s on a busy 2-core machine.
    """
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def _replay(run: RunData, cond: dict[str, Any], row: dict[str, Any], path: list) -> tuple[Any, Any, Any, str]:
    """(world, memory, hypothesis, note): the end state recomputed along the stored path, else the world alone."""
    world, memory, hypothesis, note = None, None, None, "" if path else "no stored path"
    try:
        if path:
            got = retrace(run.config, _condition(cond), row["estimate"], row["randomness"], row["episode"],
                          path)
            world, memory, hypothesis, note = got.world, got.memory, got.hypothesis, got.note
    except Exception as exc:  # noqa: BLE001 - a plug-in may be gone or broken; still draw
        first = str(exc).splitlines()[0] if str(exc) else ""
        note = f"not recomputed ({type(exc).__name__}: {first})"
    if world is None and run.config.world.source != "generated":  # a map, a family: the source's own world
        world = world_source.world_source(run.config).world(row["randomness"], row["episode"])
    if world is None:
        world = generate_world(run.config.world.size, row["randomness"], rng(row["world_seed"]),
                               run.config.world)
    return world, memory, hypothesis, note


def draw_condition(run: RunData, cond: dict[str, Any], rows: list[dict[str, Any]], out_dir: Path,
                   name: str) -> dict[str, Any]:
    """One figure per condition, a row of four panels per episode, all in one axes.

    One axes in cell units (panels placed with imshow extents) draws several times
    faster than sixteen small axes, and these pictures are most of a report's work.
    """
    h, w = world_source.world_source(run.config).shape  # a MovingAI map need not be square
    from prism_plan.reporting.tables import source_labels

    labels = world_source.level_labels(run.config) or source_labels(run.config)  # bucket ranges, a family's values
    generated = run.config.world.source == "generated"
    gap, head = 0.18 * w, 0.30 * h  # between panels; above each row (episode and panel titles)
    block = h + head
    width_cells, height_cells = 4 * w + 3 * gap, block * len(rows)
    cell_in = 2.0 / max(h, w)
    legend_in, margin = 0.4, 0.2
    fig = Figure(figsize=(width_cells * cell_in + 2 * margin, height_cells * cell_in + legend_in + 0.05),
                 dpi=DPI)
    FigureCanvasAgg(fig)
    fw, fh = fig.get_size_inches()
    ax = fig.add_axes((margin / fw, legend_in / fh, width_cells * cell_in / fw, height_cells * cell_in / fh))
    ax.set_xlim(-0.5, width_cells - 0.5)
    ax.set_ylim(height_cells - 0.5, -0.5)
    ax.set_axis_off()
    grid_segments, starts, goals = [], [], []
    notes = []
    for i, row in enumerate(rows):
        path = episode_path(run, row)
        world, memory, hypothesis, note = _replay(run, cond, row, path)
        row["path"] = path
        top = i * block + head
        outcome = (f"reached the goal in {row['steps']} steps (shortest {row['shortest']})" if row["success"]
                   else f"failed after {row['steps']} steps "
                        f"({(row['terminated'] or 'step cap').replace('-', ' ')})")
        if row.get("bumps"):
            outcome += f", {row['bumps']} bump{'s' if row['bumps'] != 1 else ''} into walls"
        level = labels.get(float(row["randomness"])) or f"{'randomness' if generated else 'level'} {row['randomness']:.2f}"
        ax.text(-0.5, i * block + 0.1, f"{level}, estimate "
                f"{row['estimate'] + 1}, episode {row['episode']}: {outcome}", fontsize=9, weight="bold",
                va="top", ha="left")
        panels = ((world.tiles, "true map"), (memory, "memory at the end"),
                  (hypothesis, "world model's hypothesis, overlaid"), (world.tiles, "path taken"))
        for j, (tiles, title) in enumerate(panels):
            left = j * (w + gap)
            extent = (left - 0.5, left + w - 0.5, top + h - 0.5, top - 0.5)
            ax.text(left + w / 2 - 0.5, top - 0.7, title, fontsize=8, ha="center", va="bottom")
            if tiles is None:
                ax.imshow(np.full((1, 1, 3), 0.955), extent=extent, interpolation="nearest")
                ax.text(left + w / 2 - 0.5, top + h / 2 - 0.5, "not available", fontsize=8,
                        ha="center", va="center")
            else:
                ax.imshow(_rgb(tiles), extent=extent, interpolation="nearest")
                for k in range(h + 1):
                    grid_segments.append(((left - 0.5, top + k - 0.5), (left + w - 0.5, top + k - 0.5)))
                for k in range(w + 1):
                    grid_segments.append(((left + k - 0.5, top - 0.5), (left + k - 0.5, top + h - 0.5)))
            starts.append((left + world.start[1], top + world.start[0]))
            goals.append((left + world.goal[1], top + world.goal[0]))
            if j == 3 and path:
                # Colour runs from light (first moves) to dark (last moves), so revisits stay readable.
                pts = np.asarray([(left + c, top + r) for r, c in path], dtype=float)
                if len(pts) > 1:
                    segs = np.stack([pts[:-1], pts[1:]], axis=1)
                    ax.add_collection(LineCollection(
                        segs, cmap=_PATH_CMAP, norm=Normalize(0, len(segs)), array=np.arange(len(segs)),
                        linewidths=2.0, capstyle="round", zorder=3))
                ax.plot(pts[-1, 0], pts[-1, 1], "X", color="#7f0000", markersize=7, zorder=4)
        notes.append({"episode": row["episode"], "randomness": f"{row['randomness']:.2f}",
                      "estimate": row["estimate"] + 1, "success": row["success"], "note": note})
    ax.add_collection(LineCollection(grid_segments, colors="#999999", linewidths=0.3, zorder=2))
    starts_a, goals_a = np.asarray(starts), np.asarray(goals)
    ax.plot(starts_a[:, 0], starts_a[:, 1], "o", color="#2ca02c", markersize=7, markeredgecolor="black",
            linestyle="none", zorder=5)
    ax.plot(goals_a[:, 0], goals_a[:, 1], "*", color="black", markersize=9, markerfacecolor="none",
            linestyle="none", zorder=5)
    fig.legend(handles=[Patch(facecolor=c, edgecolor="#777", label=n) for _, n, c in _TILES],
               loc="lower center", ncol=5, fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.0))
    return {"label": run.label(cond["condition"]), "file": save(fig, out_dir, name, tight=False), "episodes": notes}


def chosen(run: RunData) -> list[tuple[dict[str, Any], list[dict[str, Any]]]]:
    """(condition, its drawn rows) in table order, at most MAX_EPISODES rows in all.

    From the database's rows (:func:`pick`), or examples.json's for a folder without one.
    """
    by_cond: dict[str, list[dict[str, Any]]] = {}
    if run.has_database:
        for r in run.rows:
            by_cond.setdefault(r["condition"], []).append(r)
        picks = {c: pick(rows) for c, rows in by_cond.items()}
    else:
        picks = {}
        for r in run.examples or []:
            picks.setdefault(r["condition"], []).append(dict(r))
    out, drawn = [], 0
    for cond in run.conditions:
        rows = picks.get(cond["condition"], [])
        if rows and drawn + len(rows) <= MAX_EPISODES:
            out.append((cond, rows))
            drawn += len(rows)
    return out


def example_episodes(run: RunData, out_dir: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """Figures per condition (at most MAX_EPISODES episodes) and the conditions left out.

    Writes examples.json beside the figures' folder when the run has a database.
    """
    selection = chosen(run)
    drawn_ids = {c["condition"] for c, _ in selection}
    figures, stored = [], []
    with one_torch_thread():
        for cond, rows in selection:
            k = run.ids.index(cond["condition"])
            rows = [dict(r) for r in rows]
            figures.append(draw_condition(run, cond, rows, out_dir, f"episodes-{k + 1:02d}.png"))
            stored += [{f: r.get(f) for f in EXAMPLE_FIELDS} | {"path": r["path"]} for r in rows]
    if run.has_database:
        atomic_write_text(run.run_dir / EXAMPLES_NAME, json.dumps({"episodes": stored}, indent=1) + "\n")
    has_rows = {r["condition"] for r in run.rows} if run.has_database else set(run.summary)
    skipped = [run.label(c["condition"]) for c in run.conditions
               if c["condition"] not in drawn_ids and c["condition"] in has_rows]
    return figures, skipped
