"""Partially observed episodes on family test-split worlds at 32 x 32, the goal given: learned vs no-learning.

    python tests/benchmarks/bench_families.py --families rooms --episodes 20 \
        --unet runs/families/rooms-32 [--out FILE.json]

Every condition plays the same worlds (episode ``e`` of level ``l`` is test-split
world ``e`` of that level) with the same agent seed, 4-connected, the paper's
sensors, the goal cell in memory from the first step (as a MovingAI query gives
it), the size-scaled step cap (1,024 at 32 x 32) and no planner time budget
that load could trip (60 s).  Conditions: ``memory+astar`` and
``centre-prior+astar-risk`` (no learning; with the goal given the centre prior
adds nothing to memory) and ``unet+astar-risk`` with the checkpoint
``seed-1`` of ``--unet``.  Printed per family: success, mean steps (failures
count the cap), the learned condition's mean steps relative to the best
no-learning condition with a paired 95 % interval (t on per-episode
differences), and the full-knowledge shortest path.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prism_plan.runs.config import load_config
from prism_plan.core.families import FAMILIES, LEVELS, split_world
from prism_plan.runs.harness import condition_parts, planner_condition
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.seeds import derive_seed
from prism_plan.core.worlds import World

SIZE = 32
NO_LEARNING = (("memory", "astar"), ("centre-prior", "astar-risk"))
LEARNED = (("unet", "astar-risk"),)


@dataclass(frozen=True)
class GivenGoalWorld(World):
    """A family world whose goal cell the agent is told (the navigation loop reads ``goal_known``)."""

    goal_known: bool = True


def config_for(unet_dir: str | None):
    # an explicit cap: max_steps = 0 (auto) is resolved by load_config against world.size (10: 100 steps)
    text = f"[navigation]\nmax_steps = {SIZE * SIZE}\nplanner_time_limit_s = 60.0\n"
    if unet_dir:
        text += f'[unet]\ncheckpoint_dir = "{Path(unet_dir).resolve()}"\n'
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.toml"
        path.write_text(text)
        config = load_config("paper", path)
    if config.navigation.max_steps != SIZE * SIZE:
        raise RuntimeError(f"step cap {config.navigation.max_steps}, expected {SIZE * SIZE}")
    return config


def play(family: str, episodes: int, conditions, config) -> dict[str, list[tuple[bool, int, int]]]:
    """(success, steps counted as the paper does, shortest) per condition, in one order of worlds."""
    out: dict[str, list[tuple[bool, int, int]]] = {}
    worlds = []
    for level in LEVELS:
        for e in range(episodes):
            w = split_world(family, SIZE, level, "test", e)
            worlds.append((GivenGoalWorld(w.tiles, w.start, w.goal, w.randomness), derive_seed(0, "bench", e)))
    cap = SIZE * SIZE
    for wm, planner in conditions:
        world_model, decision = condition_parts(planner_condition(wm, planner), config, 0)
        rows = []
        for world, seed in worlds:
            r = run_episode(world, world_model, decision, seed, kind="planner", navigation=config.navigation,
                            sensors=config.sensors, costs=config.costs)
            rows.append((bool(r.success), int(r.steps_all(cap)), int(r.shortest)))
        out[f"{wm}+{planner}"] = rows
    return out


def paired(learned: list[int], base: list[int]) -> tuple[float, float, float]:
    """Relative mean-steps change of ``learned`` against ``base`` with a paired 95 % t interval."""
    d = np.asarray(learned, float) - np.asarray(base, float)
    mean_base = float(np.mean(base))
    half = 1.96 * float(np.std(d, ddof=1)) / math.sqrt(len(d)) if len(d) > 1 else float("nan")
    return float(np.mean(d)) / mean_base, (float(np.mean(d)) - half) / mean_base, (float(np.mean(d)) + half) / mean_base


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--families", default="rooms")
    parser.add_argument("--episodes", type=int, default=20, help="test-split worlds per level")
    parser.add_argument("--unet", default=None, help="folder with seed-1.safetensors (omit: no learned row)")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    config = config_for(args.unet)
    conditions = NO_LEARNING + (LEARNED if args.unet else ())
    report = {}
    for family in args.families.split(","):
        if family not in FAMILIES:
            parser.error(f"unknown family {family!r}; accepted: {', '.join(FAMILIES)}")
        rows = play(family, args.episodes, conditions, config)
        summary = {name: {"success": float(np.mean([s for s, _, _ in r])), "mean_steps": float(np.mean([n for _, n, _ in r]))}
                   for name, r in rows.items()}
        shortest = float(np.mean([sh for _, _, sh in next(iter(rows.values()))]))
        best = min((n for n in rows if n.split("+")[0] != "unet"), key=lambda n: summary[n]["mean_steps"])
        entry = {"episodes": len(next(iter(rows.values()))), "conditions": summary, "shortest": shortest,
                 "best_no_learning": best}
        for name in rows:
            if name.startswith("unet"):
                rel, lo, hi = paired([n for _, n, _ in rows[name]], [n for _, n, _ in rows[best]])
                entry[f"{name} vs {best}"] = {"relative": rel, "ci95": [lo, hi]}
        report[family] = entry
        print(f"{family}: {entry['episodes']} episodes, shortest path {shortest:.1f}")
        for name, s in summary.items():
            print(f"  {name:26s} success {100 * s['success']:5.1f} %  mean steps {s['mean_steps']:6.1f}")
        for key, val in entry.items():
            if " vs " in key:
                print(f"  {key}: {100 * val['relative']:+.1f} % mean steps "
                      f"(95 % CI {100 * val['ci95'][0]:+.1f} .. {100 * val['ci95'][1]:+.1f} %)")
    if args.out:
        args.out.write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
