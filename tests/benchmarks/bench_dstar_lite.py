"""D* Lite against A* replanning every step: same episodes, equal costs at every step, expansions, time.

Episodes: the goal is known, the map is not; the agent senses with the paper's
sensor (radius 2, line of sight) into its memory and walks D* Lite's path, and
A* replans on the same map at every position of that walk (in a second pass,
so that the two do not evict each other's arrays from the caches); unknown
cells are free (the freespace assumption).  D* Lite gets the harness's change hint
(:class:`prism_plan.core.changes.ChangeTracker`: the sensed block since its last call)
and its time per step includes the tracker's work; a third pass runs D* Lite
without hints (it compares the whole map itself), for reference.
Worlds: 64x64 from the paper's generator (randomness 1.0)
and a 512x512 rooms map (:func:`prism_plan.core.synthetic.rooms_map`) with
start and goal far apart in its largest component.  Per step: both path costs
(must agree to 1e-9), node expansions, and ``plan()`` wall and CPU time (mean
and median step: the machine may be shared).  Targets
(issue 14): at 512x512 >= 5x fewer expansions and >= 2x faster per step.

Also the whole-step time of ``memory+dstar-lite`` in the real navigation loop
(sensing, memory, world model, planning) on 64x64 worlds, one core: target
<= 2 ms per step; ``memory+astar`` alongside.

    python tests/benchmarks/bench_dstar_lite.py [--episodes 10] [--out FILE.json]
    python -m pytest tests/benchmarks/bench_dstar_lite.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pytest

from planners.astar import AStarPlanner
from planners.dstar_lite import DStarLitePlanner
from prism_plan.core.changes import ChangeTracker
from prism_plan.core.synthetic import largest_component, rooms_map
from prism_plan.core.memory import Memory
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.settings import NavigationConfig
from prism_plan.core.tiles import GOAL
from prism_plan.core.worlds import World, generate_world
from worldmodels.memory_only import MemoryOnlyWorldModel


def worlds(kind: str, count: int, seed: int = 0) -> list[World]:
    rng = np.random.default_rng(seed)
    if kind == "64x64":
        return [generate_world(64, 1.0, rng) for _ in range(count)]
    tiles = rooms_map(512, seed)
    cells = np.argwhere(largest_component(tiles))
    out = []
    while len(out) < count:
        a, b = cells[rng.choice(len(cells), 2, replace=False)]
        if abs(int(a[0]) - int(b[0])) + abs(int(a[1]) - int(b[1])) < 300:
            continue  # far apart: long episodes over much of the map
        world_tiles = tiles.copy()
        world_tiles[tuple(b)] = GOAL
        out.append(World(world_tiles, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), 1.0))
    return out


def _maps(world: World, positions):
    """The known-goal memory map at each position of a walk (the paper's sensor, no noise)."""
    rng = np.random.default_rng(0)
    memory = Memory(world.tiles.shape)
    for pos in positions:
        memory.update(sense(world.tiles, pos, SensorConfig(), rng))
        tiles = memory.tiles.copy()
        tiles[world.goal] = GOAL
        yield pos, tiles


def episode(world: World, connectivity: int, max_steps: int) -> list[dict]:
    """One known-goal episode; a row per step with both planners' cost, expansions and time.

    D* Lite walks first; A* then replans at every position of that walk on the
    same maps, in a second pass, so neither planner's arrays evict the other's
    from the caches between its calls (each runs as it would alone).
    """
    dstar = DStarLitePlanner(connectivity).for_episode(0)
    tracker = ChangeTracker(world.tiles.shape, SensorConfig().radius, exact=True, observation_only=False)
    positions, rows = [world.start], []

    def walk():
        while len(positions) <= max_steps:
            yield positions[-1]

    for pos, tiles in _maps(world, walk()):
        c0, t0 = time.process_time(), time.perf_counter()
        tracker.sensed(pos)  # the harness's hint work (in Episode.observe and before plan), timed with it
        path = dstar.plan(tiles, pos, world.goal, changed=tracker.take())
        rows.append({"dstar_cost": path.cost, "dstar_exp": path.info["expansions"],
                     "dstar_s": time.perf_counter() - t0, "dstar_cpu": time.process_time() - c0})
        if path.cells[1] == world.goal:
            break
        positions.append(path.cells[1])
    unhinted = DStarLitePlanner(connectivity).for_episode(0)
    for row, (pos, tiles) in zip(rows, _maps(world, positions)):
        t0 = time.perf_counter()
        path = unhinted.plan(tiles, pos, world.goal)
        row.update(nohint_cost=path.cost, nohint_s=time.perf_counter() - t0)
    astar = AStarPlanner(connectivity)
    for row, (pos, tiles) in zip(rows, _maps(world, positions)):
        c0, t0 = time.process_time(), time.perf_counter()
        path = astar.plan(tiles, pos, world.goal)
        row.update(astar_cost=path.cost, astar_exp=path.info["expansions"], astar_s=time.perf_counter() - t0,
                   astar_cpu=time.process_time() - c0)
    for i, row in enumerate(rows):
        row["first"] = i == 0
    return rows


def compare(kind: str, episodes: int, connectivity: int) -> dict:
    episode(worlds(kind, 1, seed=99)[0], connectivity, 50)  # untimed: first calls of this shape
    rows = [r for w in worlds(kind, episodes) for r in episode(w, connectivity, 20000)]
    agree = all(abs(r[k] - r["astar_cost"]) <= 1e-9 * max(1.0, r["astar_cost"])
                for r in rows for k in ("dstar_cost", "nohint_cost"))
    first = [r for r in rows if r["first"]]
    later = [r for r in rows if not r["first"]]
    d_exp, a_exp = sum(r["dstar_exp"] for r in rows), sum(r["astar_exp"] for r in rows)
    d_s, a_s = sum(r["dstar_s"] for r in rows), sum(r["astar_s"] for r in rows)
    d_med, a_med = (float(np.median([r[k] for r in rows])) for k in ("dstar_s", "astar_s"))
    d_cpu, a_cpu = sum(r["dstar_cpu"] for r in rows), sum(r["astar_cpu"] for r in rows)
    return {"worlds": kind, "connectivity": connectivity, "episodes": episodes, "steps": len(rows),
            "costs_equal_every_step": agree,
            "astar_expansions_per_step": a_exp / len(rows), "dstar_expansions_per_step": d_exp / len(rows),
            "expansion_ratio": a_exp / max(d_exp, 1),
            "astar_ms_per_step": a_s / len(rows) * 1e3, "dstar_ms_per_step": d_s / len(rows) * 1e3,
            "time_ratio": a_s / d_s,
            # Robust to the machine's other load: the median step, and CPU time (descheduled time excluded).
            "astar_median_ms": a_med * 1e3, "dstar_median_ms": d_med * 1e3, "median_time_ratio": a_med / d_med,
            "cpu_time_ratio": a_cpu / d_cpu,
            "dstar_unhinted_ms_per_step": sum(r["nohint_s"] for r in rows) / len(rows) * 1e3,
            "unhinted_time_ratio": a_s / sum(r["nohint_s"] for r in rows),
            # Where D* Lite's expansions go: the first call of an episode is a full backward search.
            "dstar_first_call_expansions": sum(r["dstar_exp"] for r in first) / len(first),
            "astar_first_call_expansions": sum(r["astar_exp"] for r in first) / len(first),
            "expansion_ratio_after_first_call": sum(r["astar_exp"] for r in later)
            / max(sum(r["dstar_exp"] for r in later), 1),
            "time_ratio_after_first_call": sum(r["astar_s"] for r in later) / sum(r["dstar_s"] for r in later),
            "dstar_first_call_ms": sum(r["dstar_s"] for r in first) / len(first) * 1e3}


def loop_step_time(planner_cls, count: int = 10) -> dict:
    """Whole navigation-loop time per step with the memory world model on 64x64 worlds (known goal not given)."""
    nav = NavigationConfig(max_steps=2000)
    steps = seconds = plan_s = 0.0
    successes = 0
    for i, world in enumerate(worlds("64x64", count, seed=1)):
        planner = planner_cls()
        planner.warm_up()
        t0 = time.perf_counter()
        result = run_episode(world, MemoryOnlyWorldModel(), planner, i, navigation=nav)
        seconds += time.perf_counter() - t0
        steps += result.steps
        plan_s += result.plan_time_s
        successes += result.success
    return {"condition": f"memory+{planner_cls.name}", "episodes": count, "success": successes / count,
            "steps": int(steps), "ms_per_step": seconds / steps * 1e3, "plan_ms_per_step": plan_s / steps * 1e3}


@pytest.mark.benchmark
@pytest.mark.parametrize("connectivity", [4, 8], ids=["4-connected", "8-connected"])
def test_dstar_lite_beats_replanning_astar_at_512(connectivity: int) -> None:
    row = compare("512x512", 3, connectivity)
    print(row)
    assert row["costs_equal_every_step"]
    assert row["time_ratio"] >= 2 and row["median_time_ratio"] >= 2  # the hint's work included
    assert row["expansion_ratio"] >= 5  # 4-connected misses it: see the README (the first call's ties)


@pytest.mark.benchmark
def test_memory_dstar_lite_step_time_at_64() -> None:
    row = loop_step_time(DStarLitePlanner)
    print(row)
    assert row["ms_per_step"] <= 2.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10, help="episodes per world kind (512x512: a third)")
    parser.add_argument("--out", default=None, help="also write the rows as JSON here")
    args = parser.parse_args()
    AStarPlanner().warm_up()
    DStarLitePlanner().warm_up()
    rows = []
    for kind, count in (("64x64", args.episodes), ("512x512", max(1, args.episodes // 3))):
        for connectivity in (4, 8):
            rows.append(compare(kind, count, connectivity))
            print(json.dumps(rows[-1]), flush=True)
    for cls in (DStarLitePlanner, AStarPlanner):
        rows.append(loop_step_time(cls, args.episodes))
        print(json.dumps(rows[-1]), flush=True)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
