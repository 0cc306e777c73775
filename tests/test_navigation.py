from __future__ import annotations

import numpy as np
import pytest

from planners.astar import AStarPlanner
from prism_plan.episodes.navigation import NavigationConfig, bfs_distance, run_episode
from worldmodels.centre_prior import CentrePriorWorldModel
from worldmodels.memory_only import MemoryOnlyWorldModel


def test_memory_only_astar_solves_generated_worlds(worlds):
    results = [run_episode(w, MemoryOnlyWorldModel(), AStarPlanner(), seed=i) for i, w in enumerate(worlds)]
    assert np.mean([r.success for r in results]) >= 0.97
    for w, r in zip(worlds, results):
        assert r.path[0] == w.start and len(r.path) == r.steps + 1
        assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1 for a, b in zip(r.path, r.path[1:]))
        assert all(w.tiles[c] != 1 for c in r.path)
        if r.success:
            assert r.path[-1] == w.goal and r.steps >= r.shortest == bfs_distance(w.tiles, w.start, w.goal)


def test_one_seed_gives_one_episode(worlds):
    a = run_episode(worlds[7], MemoryOnlyWorldModel(), AStarPlanner(), seed=3)
    b = run_episode(worlds[7], MemoryOnlyWorldModel(), AStarPlanner(), seed=3)
    assert a.path == b.path and a.steps == b.steps


def test_memory_only_plans_only_once_the_goal_is_seen(worlds):
    # Before the goal is in memory every move is an exploration move.
    w = next(w for w in worlds if abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1]) > 6)
    r = run_episode(w, MemoryOnlyWorldModel(), AStarPlanner(), seed=0)
    assert r.fallback_steps > 0 and r.planner_calls == r.planned_steps + sum(r.failure_reasons.values())


class _Broken:
    def __init__(self, mode):
        self.mode = mode

    def plan(self, tiles, start, goal, costs=None):
        if self.mode == "raise":
            raise RuntimeError("boom")
        if self.mode == "write":
            tiles[0, 0] = 1
        if self.mode == "teleport":
            return [start, start, goal]  # a zero-length step is never valid
        if self.mode == "garbage":
            return 42
        return AStarPlanner().plan(tiles, start, goal, costs)


@pytest.mark.parametrize("mode,reason", [
    ("raise", "exception:RuntimeError"), ("write", "exception:ValueError"),
    ("teleport", "invalid-path"), ("garbage", "invalid-path"),
], ids=["raises", "writes-its-input", "invalid-path", "not-a-path"])
def test_a_bad_planner_is_a_recorded_failure_and_the_agent_explores(worlds, mode, reason):
    w = worlds[3]
    r = run_episode(w, CentrePriorWorldModel(), _Broken(mode), seed=1)
    assert r.planner_failures > 0 and r.failure_reasons.get(reason, 0) == r.planner_failures
    assert r.planned_steps == 0 and r.fallback_steps == r.steps


def test_a_planner_over_its_time_budget_is_a_failure(worlds):
    r = run_episode(worlds[3], CentrePriorWorldModel(), AStarPlanner(), seed=1,
                    navigation=NavigationConfig(planner_time_limit_s=0.0))
    assert r.planner_failures == r.planner_calls > 0 and r.planned_steps == 0


def test_failed_episodes_count_the_cap():
    tiles = np.ones((5, 5), dtype=int)
    tiles[0, :] = 0
    tiles[4, 4] = 3
    from prism_plan.core.worlds import World

    w = World(tiles=tiles, start=(0, 0), goal=(4, 4))
    r = run_episode(w, MemoryOnlyWorldModel(), AStarPlanner(), seed=0, navigation=NavigationConfig(max_steps=30))
    assert not r.success and r.steps_all(30) == 30 and r.excess is None
