"""The scaling study's data: one run folder per grid size, and its metrics against size.

A study folder holds one ordinary run folder per generated-world size,
``size-<N>/`` (``prism-plan scaling`` makes them with ``compare``; any run folders
of different ``world.size`` placed under one folder will do).  For every
condition and size :func:`collect` computes, from the stored episodes:

* success rate and all-episode steps (failures count the cap), mean and standard
  error over the episodes (the study runs one estimate: this is episode noise,
  not the spread across estimates of the paper's tables);
* steps of the successful episodes;
* per-step times: world model (``model_time_s``), planner (``plan_time_s``) and
  the whole loop (``wall_time_s``: sensing, world model, planning, moving), each
  the sum over the episodes divided by their steps; and the planner's time per
  call (memory-only plans only once the goal has been seen).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from prism_plan.errors import UserError

#: The study's defaults: the paper's size and three larger ones.
SIZES = (10, 16, 32, 64)
#: World models that run on every size: no learning, memory, and the size-agnostic U-Net.
WORLD_MODELS = ("memory", "centre-prior", "unet")
#: A* (replanning from scratch), D* Lite (incremental) and a sampling planner.
PLANNERS = ("astar", "dstar-lite", "ompl-rrtconnect")
SIZE_DIR_PREFIX = "size-"


class StudyFolderError(UserError):
    """A folder is neither a run folder nor a folder of run folders."""


def size_dir(study: Path, size: int) -> Path:
    """The run folder of grid size ``size`` in a study folder."""
    return study / f"{SIZE_DIR_PREFIX}{int(size)}"


def run_folders(study: Path) -> list[tuple[int, Path]]:
    """The run folders directly under ``study``, as (world.size, folder), by size."""
    from prism_plan.runs.folder import require_run
    from prism_plan.runs.store import DB_NAME

    if not study.is_dir():
        raise StudyFolderError(f"study folder {str(study)!r} does not exist")
    found = []
    for sub in sorted(p for p in study.iterdir() if p.is_dir() and (p / DB_NAME).is_file()):
        store, config = require_run(sub)
        store.close()
        found.append((config.world.size, sub))
    sizes = [s for s, _ in found]
    twice = sorted({s for s in sizes if sizes.count(s) > 1})
    if twice:
        raise StudyFolderError(f"{str(study)!r} holds several run folders of size {twice[0]}; keep one per size")
    return sorted(found)


def _mean_se(values: list[float]) -> tuple[float | None, float | None]:
    n = len(values)
    if not n:
        return None, None
    mean = sum(values) / n
    if n < 2:
        return mean, None
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, math.sqrt(var / n)


def condition_metrics(rows: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """The scaling metrics of one condition's episode rows (see the module docstring)."""
    rows = list(rows)
    steps = sum(r["steps"] for r in rows)
    calls = sum(r["planner_calls"] for r in rows)
    success, success_se = _mean_se([100.0 * bool(r["success"]) for r in rows])
    steps_all, steps_all_se = _mean_se([float(r["steps_all"]) for r in rows])
    solved, _ = _mean_se([float(r["steps"]) for r in rows if r["success"]])

    def per_step(key: str) -> float | None:
        return 1e3 * sum(r[key] for r in rows) / steps if steps else None

    return {
        "episodes": len(rows), "success": success, "success_se": success_se,
        "steps_all": steps_all, "steps_all_se": steps_all_se, "steps_solved": solved,
        "model_ms_per_step": per_step("model_time_s"), "plan_ms_per_step": per_step("plan_time_s"),
        "wall_ms_per_step": per_step("wall_time_s"),
        "plan_ms_per_call": 1e3 * sum(r["plan_time_s"] for r in rows) / calls if calls else None,
        "fallback_share": (sum(r["fallback_steps"] for r in rows) / steps) if steps else None,
        "steps": steps,
    }


def collect(study: Path) -> dict[str, Any]:
    """Every condition's metrics at every size of a study folder.

    Returns ``{"sizes": [...], "caps": {size: cap}, "conditions": [ids in first-seen order],
    "info": {id: {"world_model", "decision", "kind"}}, "rows": [{"size", "condition", ...metrics}],
    "folders": {size: folder name}, "protocol": {size: protocol section}}``.
    """
    from prism_plan.runs.config import to_dict
    from prism_plan.runs.folder import require_run

    out: dict[str, Any] = {"sizes": [], "caps": {}, "conditions": [], "info": {}, "rows": [],
                           "folders": {}, "protocol": {}}
    for size, folder in run_folders(study):
        store, config = require_run(folder)
        try:
            episodes = store.episode_summaries()
            conditions = store.conditions()
        finally:
            store.close()
        out["sizes"].append(size)
        out["caps"][size] = config.navigation.max_steps
        out["folders"][size] = folder.name
        out["protocol"][size] = to_dict(config)["protocol"]
        by_condition: dict[str, list[dict[str, Any]]] = {}
        for row in episodes:
            by_condition.setdefault(row["condition"], []).append(row)
        for c in conditions:
            cid = c["condition"]
            if cid not in by_condition:
                continue
            if cid not in out["info"]:
                out["conditions"].append(cid)
                out["info"][cid] = {"world_model": c["world_model"], "decision": c["decision"], "kind": c["kind"]}
            out["rows"].append({"size": size, "condition": cid, **condition_metrics(by_condition[cid])})
    return out


def metric(data: dict[str, Any], condition: str, key: str) -> list[tuple[int, float]]:
    """(size, value) pairs of one condition's metric, by size, where it has a value."""
    return [(r["size"], r[key]) for r in data["rows"] if r["condition"] == condition and r[key] is not None]


def world_readings(config: Any) -> dict[str, Any]:
    """What the generator makes at ``config.world.size``: the worlds a run of ``config`` plays.

    Per randomness level: the goal square's half-width (``None``: anywhere), and over
    the level's protocol worlds the share of passable cells, the share of them in the
    start's 4-connected component, the BFS shortest start-goal path and the
    start-goal Manhattan distance (means).
    """
    from scipy.ndimage import label

    from prism_plan.episodes.navigation import bfs_distance
    from prism_plan.core.tiles import WALL
    from prism_plan.core.worlds import goal_offset, protocol_world

    cfg, proto = config.world, config.protocol
    levels = []
    for level in proto.randomness_levels:
        free, reach, shortest, manhattan = [], [], [], []
        for episode in range(proto.episodes_per_level):
            world = protocol_world(level, episode, proto.seed, cfg)
            passable = world.tiles != WALL
            free.append(float(passable.mean()))
            labels, _count = label(passable)  # 4-connected components of the passable cells
            reach.append(float((labels == labels[world.start]).sum() / passable.sum()))
            shortest.append(bfs_distance(world.tiles, world.start, world.goal))
            manhattan.append(abs(world.start[0] - world.goal[0]) + abs(world.start[1] - world.goal[1]))
        levels.append({"randomness": level, "goal_half_width": goal_offset(cfg.size, level,
                                                                           cfg.goal_anywhere_at_full_randomness),
                       "free": _mean_se(free)[0], "start_component": _mean_se(reach)[0],
                       "shortest": _mean_se([float(s) for s in shortest])[0],
                       "manhattan": _mean_se([float(m) for m in manhattan])[0]})
    return {"size": cfg.size, "worlds_per_level": proto.episodes_per_level, "levels": levels}
