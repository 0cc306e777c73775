"""The planner budget counts the calling thread's CPU seconds (prism_plan.episodes.budget), never the load."""

from __future__ import annotations

import time

from cpu_load import cpu_burners

from planners.astar import AStarPlanner
from prism_plan.episodes import budget, outcomes
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.settings import NavigationConfig
from worldmodels.centre_prior import CentrePriorWorldModel


def _spin(cpu_s: float) -> None:
    t = time.thread_time()
    while time.thread_time() - t < cpu_s:
        pass


class Sleeps(AStarPlanner):
    """A*, after sleeping (wall time, no CPU)."""

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds = seconds

    def plan(self, tiles, start, goal, costs=None):
        time.sleep(self.seconds)
        return super().plan(tiles, start, goal, costs)


class Spins(Sleeps):
    """A*, after spending CPU seconds."""

    def plan(self, tiles, start, goal, costs=None):
        _spin(self.seconds)
        return AStarPlanner.plan(self, tiles, start, goal, costs)


class FixedWork(AStarPlanner):
    """A*, after a fixed amount of pure-Python work (about 20 ms of CPU on this machine)."""

    def plan(self, tiles, start, goal, costs=None):
        sum(i * i for i in range(150_000))
        return super().plan(tiles, start, goal, costs)


def _near(worlds):
    return next(w for w in worlds if abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1]) >= 4)


def test_waiting_is_not_spending(worlds):
    nav = NavigationConfig(planner_time_limit_s=0.05, max_steps=4)
    r = run_episode(_near(worlds), CentrePriorWorldModel(), Sleeps(0.08), 0, navigation=nav)
    assert r.planner_calls > 0 and r.plan_time_s > 0.05 * r.planner_calls  # over the limit on the wall...
    assert "over-time-budget" not in r.failure_reasons  # ...but not in CPU seconds


def test_cpu_seconds_over_the_limit_are_over_budget(worlds):
    nav = NavigationConfig(planner_time_limit_s=0.02, max_steps=4)
    r = run_episode(_near(worlds), CentrePriorWorldModel(), Spins(0.04), 0, navigation=nav)
    assert r.failure_reasons.get("over-time-budget") == r.planner_calls == r.planner_failures > 0


def test_a_sleeping_call_is_interrupted_by_the_hang_guard(worlds):
    limit = 0.01
    nav = NavigationConfig(planner_time_limit_s=limit, max_steps=2)
    t0 = time.perf_counter()
    r = run_episode(_near(worlds), CentrePriorWorldModel(), Sleeps(60), 0, navigation=nav)
    assert r.failure_reasons.get("over-time-budget") == r.planner_calls > 0
    assert time.perf_counter() - t0 < r.planner_calls * budget.hang_limit_s(limit) + 2
    assert budget.hang_limit_s(limit) == limit * budget.HANG_FACTOR and budget.hang_limit_s(0.0) == 0.0


def test_the_rows_of_a_loaded_machine_equal_the_idle_ones(worlds):
    nav = NavigationConfig(planner_time_limit_s=0.08)
    picked = [w for w in worlds if abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1]) >= 4][:2]

    def rows():
        out = []
        for i, w in enumerate(picked):
            r = run_episode(w, CentrePriorWorldModel(), FixedWork(), i, navigation=nav)
            out.append((r.success, r.steps, tuple(r.path), dict(r.failure_reasons), r.planner_calls))
        return out

    idle = rows()
    with cpu_burners():
        loaded = rows()
    assert loaded == idle
    assert all("over-time-budget" not in reasons for *_, reasons, _ in idle)


def test_the_summary_line_counts_the_calls_over_budget():
    conditions = {
        "memory+astar": {"diagnostics": {"planner_calls": 40, "failure_reasons": {"no-path": 3}}},
        "memory+slow": {"diagnostics": {"planner_calls": 10, "failure_reasons": {"over-time-budget": 7}}},
        "dqn-memory": {"diagnostics": {}},
    }
    line = budget.summary_line(conditions, 2.0)
    assert line == "planner budget: 2 CPU s per call; 7 of 50 calls over it: memory+slow 7"
    assert "0 of 40 calls" in budget.summary_line({"a": conditions["memory+astar"]}, 0.5)
    assert "none" in budget.summary_line(conditions, float("inf"))
    assert outcomes.outcome("over-time-budget") == outcomes.OVER_BUDGET
