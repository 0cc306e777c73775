"""Planning cost inside real episodes: what each planner would cost in the full matrix.

Runs ``run_episode`` with the paper's defaults for every planner (A* and the
OMPL plug-ins) on the same worlds and agent seeds, with one or more world
models, and reports per (world model, planner): planner calls per episode, OMPL
calls (path reuse skips the rest), planning seconds per episode and the
extrapolation to the paper protocol (5 levels x 200 episodes x 5 estimates).
A* runs in the same process, so ratios to it are load-independent.

    python tests/benchmarks/bench_planners_episodes.py [--episodes 10] [--worldmodels memory,centre-prior]
    python -m pytest tests/benchmarks/bench_planners_episodes.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pytest

from prism_plan.contracts import registry
from prism_plan.runs.config import PAPER_LEVELS, load_config
from prism_plan.contracts.interfaces import PluginContext, build_plugin
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.seeds import agent_seed, world_seed
from prism_plan.core.worlds import generate_world

PROTOCOL_EPISODES = 5 * 200 * 5  # levels x episodes per level x estimates, per world model


def measure(worldmodels: list[str], planners: list[str], episodes: int, profile: str = "paper") -> list[dict]:
    config = load_config(profile)
    rows = []
    worlds = [(level, e, generate_world(10, level, np.random.default_rng(world_seed(0, level, e))))
              for level in PAPER_LEVELS for e in range(episodes)]
    for wm_name in worldmodels:
        wm = build_plugin(registry.load("worldmodel", wm_name), PluginContext(config, 0))
        for name in planners:
            planner = build_plugin(registry.load("planner", name), PluginContext(config, 0))
            calls = plan_s = wall = 0.0
            successes = failures = 0
            t0, c0 = time.perf_counter(), time.process_time()
            for level, e, world in worlds:
                result = run_episode(world, wm, planner, agent_seed(0, f"{wm_name}+{name}", 0, level, e),
                                     navigation=config.navigation, sensors=config.sensors, costs=config.costs)
                calls += result.planner_calls
                plan_s += result.plan_time_s
                successes += result.success
                failures += result.planner_failures
            wall = time.perf_counter() - t0
            cpu = time.process_time() - c0
            stats = getattr(planner, "stats", {})
            n = len(worlds)
            rows.append({"worldmodel": wm_name, "planner": name, "episodes": n, "success": successes / n,
                         "planner_failures": failures, "calls_per_episode": calls / n,
                         "ompl_calls_per_episode": stats.get("ompl_calls", calls) / n,
                         "plan_ms_per_call": 1e3 * plan_s / max(calls, 1),
                         "plan_s_per_episode": plan_s / n, "wall_s_per_episode": wall / n,
                         # CPU seconds of the whole episode (all threads): load-independent.
                         "cpu_s_per_episode": cpu / n, "protocol_cpu_s": cpu / n * PROTOCOL_EPISODES,
                         "protocol_plan_s": plan_s / n * PROTOCOL_EPISODES,
                         "protocol_wall_s": wall / n * PROTOCOL_EPISODES})
            print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in rows[-1].items()),
                  flush=True)
    return rows


@pytest.mark.benchmark
def test_planning_cost_in_episodes() -> None:
    rows = measure(["memory"], [n for n in registry.names("planner")], episodes=2)
    assert all(r["planner_failures"] == 0 for r in rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10, help="episodes per randomness level")
    parser.add_argument("--worldmodels", default="memory,centre-prior")
    parser.add_argument("--planners", default=",".join(registry.names("planner")))
    args = parser.parse_args()
    measure(args.worldmodels.split(","), args.planners.split(","), args.episodes)


if __name__ == "__main__":
    main()
