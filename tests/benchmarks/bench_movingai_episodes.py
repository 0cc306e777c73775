"""Whole-step time of memory+astar and memory+dstar-lite on a partially observed 512x512 MovingAI map.

The map is :func:`prism_plan.core.synthetic.rooms_map` (512, seed 3) written in
the MovingAI format with scenarios far apart in its largest component (optimal
lengths from the 8-connected A*, itself checked against networkx in the
tests); the run goes through the harness exactly as ``compare`` with
``[world] source = "movingai"`` does (sensing, memory, world model, planning,
validation, moves).  Reported per step: wall time and its planner and world
model parts, one process.  Both conditions play the same scenarios (checked).
The ratio is the claim; absolute numbers depend on the machine.

    python tests/benchmarks/bench_movingai_episodes.py [--episodes 6] [--connectivity 8] [--out FILE.json]
    python -m pytest tests/benchmarks/bench_movingai_episodes.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from planners.astar import AStarPlanner
from prism_plan.runs.config import load_config
from prism_plan.runs.harness import WorkUnit, planner_condition, run_unit
from prism_plan.core.movingai import write_map
from prism_plan.core.synthetic import largest_component, rooms_map


def write_files(folder: Path, episodes: int, connectivity: int) -> Path:
    """The map, its scenarios and a config file in ``folder``; returns the config file."""
    tiles = rooms_map(512, seed=3)
    write_map(folder / "rooms512.map", tiles)
    cells = np.argwhere(largest_component(tiles))
    rng, astar, lines = np.random.default_rng(1), AStarPlanner(8), ["version 1"]
    while len(lines) <= episodes:
        s, g = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
        if abs(s - g).sum() < 300:
            continue  # far apart: long episodes over much of the map
        cost = astar.plan(tiles, (int(s[0]), int(s[1])), (int(g[0]), int(g[1]))).cost
        lines.append(f"{int(cost // 4)}\trooms512.map\t512\t512\t{s[1]}\t{s[0]}\t{g[1]}\t{g[0]}\t{cost:.8f}")
    (folder / "rooms512.scen").write_text("\n".join(lines) + "\n")
    cfg = folder / "rooms512.toml"
    cfg.write_text(f'[world]\nsource = "movingai"\nmap = "rooms512.map"\nscenarios = "rooms512.scen"\n'
                   f"connectivity = {connectivity}\n[protocol]\nrandomness_levels = [0.0]\nestimates = 1\n"
                   "[navigation]\nplanner_time_limit_s = 30.0\n")
    return cfg


def measure(episodes: int = 6, connectivity: int = 8) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        config = load_config("paper", write_files(Path(tmp), episodes, connectivity))
        out: dict = {"connectivity": connectivity, "episodes": episodes}
        for planner in ("astar", "dstar-lite"):
            cond = planner_condition("memory", planner)
            run_unit(WorkUnit(cond, 0, 0.0, (0,)), config)  # warm: kernels, caches
            t0 = time.perf_counter()
            rows = run_unit(WorkUnit(cond, 0, 0.0, tuple(range(episodes))), config)
            wall = time.perf_counter() - t0
            steps = sum(r["steps"] for r in rows)
            out[planner] = {"success": sum(r["success"] for r in rows), "steps": steps,
                            "ms_per_step": 1e3 * wall / steps,
                            "plan_ms_per_step": 1e3 * sum(r["plan_time_s"] for r in rows) / steps,
                            "model_ms_per_step": 1e3 * sum(r["model_time_s"] for r in rows) / steps,
                            "shortest": [r["shortest"] for r in rows]}
        assert out["astar"]["shortest"] == out["dstar-lite"]["shortest"]  # the same scenarios
        out["dstar_over_astar_step_time"] = out["dstar-lite"]["ms_per_step"] / out["astar"]["ms_per_step"]
        return out


@pytest.mark.benchmark
def test_memory_dstar_lite_and_astar_steps_on_a_512_map() -> None:
    result = measure(4, 8)
    print(json.dumps(result, indent=1))
    assert result["astar"]["steps"] and result["dstar-lite"]["steps"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--connectivity", type=int, default=8, choices=(4, 8))
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    result = measure(args.episodes, args.connectivity)
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
