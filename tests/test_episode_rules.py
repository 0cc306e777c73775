"""The episode loop's rules, one at a time: termination, counters, what models and planners see."""

from __future__ import annotations

import numpy as np
import pytest

from planners.astar import AStarPlanner
from prism_plan.episodes import budget, navigation
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.episodes.navigation import bfs_distance, run_episode
from prism_plan.core.sensing import SensorConfig
from prism_plan.core.settings import NavigationConfig
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN, WALL, TraversalCosts
from prism_plan.core.worlds import World
from worldmodels.centre_prior import CentrePriorWorldModel
from worldmodels.memory_only import MemoryOnlyWorldModel

UNIT = TraversalCosts(slippery=1.0)


def _world(rows: list[str], start, goal) -> World:
    codes = {".": EMPTY, "#": WALL, "G": GOAL, "~": 2}
    return World(tiles=np.array([[codes[ch] for ch in row] for row in rows], dtype=np.int64),
                 start=start, goal=goal)


def test_bfs_distance_is_the_unit_cost_shortest_path(worlds):
    for w in worlds[::7]:
        assert bfs_distance(w.tiles, w.start, w.goal) == AStarPlanner().plan(w.tiles, w.start, w.goal, UNIT).cost
        assert bfs_distance(w.tiles, w.goal, w.goal) == 0


@pytest.mark.parametrize(("rows", "start", "goal", "expected"), [
    (["..#..", "..#..", "....."], (0, 0), (0, 4), 8), (["..#..", "..#..", "....."], (0, 0), (2, 0), 2),
    (["..#..", "..#..", "....."], (2, 4), (0, 4), 2), (["..#..", "..#..", "....."], (0, 0), (2, 4), 6),
    (["..#..", "..#..", "..#.."], (0, 0), (0, 4), -1),
], ids=["around", "down", "up", "corner", "walled-off"])
def test_bfs_distance_on_a_hand_map(rows, start, goal, expected):
    assert bfs_distance(_world(rows, start, goal).tiles, start, goal) == expected


def test_an_agent_walled_in_ends_the_episode_without_a_move():
    w = _world(["G#.", "###", ".#."], start=(2, 2), goal=(0, 0))
    w = World(tiles=np.where(np.arange(9).reshape(3, 3) == 8, EMPTY, w.tiles), start=(2, 2), goal=(0, 0))
    r = run_episode(w, MemoryOnlyWorldModel(), AStarPlanner(), seed=0)
    assert (r.success, r.steps, r.terminated, r.path) == (False, 0, "no-valid-neighbour", [(2, 2)])
    assert r.fallback_steps == r.planned_steps == 0 and r.shortest == -1


def test_the_default_cap_is_a_hundred_steps():
    w = _world(["...#G", "...##", "....."], start=(0, 0), goal=(0, 4))
    r = run_episode(w, MemoryOnlyWorldModel(), AStarPlanner(), seed=0)
    assert (r.success, r.steps, r.terminated, len(r.path)) == (False, 100, "step-cap", 101)
    assert r.steps_all(100) == 100 and r.excess is None
    short = run_episode(w, MemoryOnlyWorldModel(), AStarPlanner(), seed=0, navigation=NavigationConfig(max_steps=7))
    assert short.steps == 7 and short.path == r.path[:8]


def test_success_counts_moves_and_excess_over_bfs(worlds):
    for i, w in enumerate(worlds[:40]):
        r = run_episode(w, CentrePriorWorldModel(), AStarPlanner(), seed=i)
        assert r.terminated == ("" if r.success else "step-cap")
        assert r.planned_steps + r.fallback_steps == r.steps == len(r.path) - 1
        assert r.planner_calls == r.planned_steps + sum(r.failure_reasons.values())
        if r.success:
            assert r.path[-1] == w.goal and w.goal not in r.path[:-1]
            assert r.excess == r.steps - bfs_distance(w.tiles, w.start, w.goal) >= 0
            assert r.steps_all(100) == r.steps


def test_a_planned_move_into_an_unseen_wall_is_not_taken():
    # Seeing only its own cell, the centre prior reads every neighbour as empty.
    w = _world([".#...", ".#.#.", "...#G"], start=(0, 0), goal=(2, 4))
    r = run_episode(w, CentrePriorWorldModel(), AStarPlanner(), seed=1, sensors=SensorConfig(radius=0.5))
    assert r.failure_reasons.get("move-into-wall", 0) > 0
    assert r.planner_failures == 0  # an unseen wall is not the planner's failure


def test_noisy_sensors_never_walk_the_agent_through_a_wall(worlds):
    bumps = 0
    for i, w in enumerate(worlds[:20]):
        r = run_episode(w, MemoryOnlyWorldModel(), AStarPlanner(), seed=i, sensors=SensorConfig(noise_sd=0.5))
        assert all(w.tiles[c] != WALL for c in r.path)
        bumps += r.bumps
    assert bumps > 0  # the noisy memory did send the explorer at walls: each was a bump


def test_record_maps_keeps_the_last_overlaid_map_and_memory(worlds):
    w = worlds[5]
    off = run_episode(w, CentrePriorWorldModel(), AStarPlanner(), seed=2)
    assert off.last_hypothesis is None and off.last_memory is None
    on = run_episode(w, CentrePriorWorldModel(), AStarPlanner(), seed=2, navigation=NavigationConfig(record_maps=True))
    assert on.path == off.path
    known = on.last_memory != UNKNOWN
    assert known.sum() > 0 and (on.last_memory[known] == w.tiles[known]).all()
    np.testing.assert_array_equal(on.last_hypothesis[known], on.last_memory[known])
    assert (on.last_hypothesis != UNKNOWN).all()


class _Recorder:
    """A memory-only model that keeps every view it was shown."""

    def __init__(self, overlay_source: str = "memory") -> None:
        self.views, self.overlay_source = [], overlay_source

    def predict(self, view, rng):
        self.views.append(view)
        return MapHypothesis(tiles=np.where(view.memory == UNKNOWN, WALL, view.memory))


class _Scribbler:
    name = "scribbler"

    def __init__(self, field: str) -> None:
        self.field = field

    def predict(self, view, rng):
        if view.step == 3:  # late: revisited cells' cached views are read-only too
            getattr(view, self.field)[...] = WALL
        return MapHypothesis(tiles=np.where(view.memory == UNKNOWN, 0, view.memory))


@pytest.mark.parametrize("field", ["memory", "observation", "visible"])
def test_a_model_that_writes_into_its_view_is_stopped_by_name(worlds, field):
    from prism_plan.episodes.navigation import PluginFailure

    world = next(w for w in worlds if abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1]) >= 8)
    with pytest.raises(PluginFailure, match="world model 'scribbler' raised ValueError"):
        run_episode(world, _Scribbler(field), AStarPlanner(), seed=3)


def test_models_see_the_step_position_visits_and_a_copy_of_memory(worlds):
    w = worlds[60]
    model = _Recorder()
    r = run_episode(w, model, AStarPlanner(), seed=3)
    assert len(model.views) == r.steps
    for i, view in enumerate(model.views):
        assert view.step == i and view.position == r.path[i] and tuple(view.visits) == tuple(r.path[:i + 1])
        assert view.observation[view.position] == w.tiles[view.position] and view.visible[view.position]
    assert r.success


class _Spy:
    def __init__(self) -> None:
        self.maps = []

    def plan(self, tiles, start, goal, costs=None):
        self.maps.append(np.array(tiles))
        return AStarPlanner().plan(tiles, start, goal, costs)


def test_an_observation_only_model_overlays_only_the_current_view(worlds):
    w = next(w for w in worlds if abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1]) >= 6)
    spy, model = _Spy(), _Recorder(overlay_source="observation")
    run_episode(w, model, spy, seed=0, navigation=NavigationConfig(max_steps=15))
    for tiles, view in zip(spy.maps, model.views):
        np.testing.assert_array_equal(tiles[view.visible], w.tiles[view.visible])
        assert (tiles[~view.visible] == WALL).all()  # memory outside the view is not evidence


class _Seeded:
    def __init__(self) -> None:
        self.seeds = []

    def seed(self, seed):
        self.seeds.append(seed)

    def plan(self, tiles, start, goal, costs=None):
        return AStarPlanner().plan(tiles, start, goal, costs)


def test_the_planner_seed_hook_gets_the_episode_seed(worlds):
    planner = _Seeded()
    for s in (4, 9):
        run_episode(worlds[1], MemoryOnlyWorldModel(), planner, seed=s)
    assert planner.seeds == [4, 9]


class _Compass:
    """A policy that walks one fixed action and records the maps it is given."""

    def __init__(self, action: int) -> None:
        self.action, self.maps = action, []

    def act(self, hypothesis, view):
        self.maps.append(hypothesis.copy())
        return self.action


@pytest.mark.parametrize(("action", "move"), [(0, (-1, 0)), (1, (1, 0)), (2, (0, 1)), (3, (0, -1))],
                         ids=["north", "south", "east", "west"])
def test_policy_actions_are_north_south_east_west_and_bumps_stay(action, move):
    tiles = np.zeros((5, 5), dtype=np.int64)
    tiles[0, 0] = GOAL
    w = World(tiles=tiles, start=(2, 2), goal=(0, 0))
    policy = _Compass(action)
    r = run_episode(w, MemoryOnlyWorldModel(), policy, seed=0, navigation=NavigationConfig(max_steps=4))
    expected = [(2, 2)]
    for _ in range(4):
        r0, c0 = expected[-1]
        nxt = (r0 + move[0], c0 + move[1])
        expected.append(nxt if 0 <= nxt[0] < 5 and 0 <= nxt[1] < 5 else (r0, c0))
    assert r.path == expected and r.policy_steps == 4 and r.bumps == 2
    assert r.planned_steps == r.fallback_steps == r.planner_calls == 0
    # The policy acts on memory: every cell seen so far, as it truly is.
    assert len(policy.maps) == 4
    assert all((m[m != UNKNOWN] == tiles[m != UNKNOWN]).all() for m in policy.maps)
    assert (policy.maps[-1] != UNKNOWN).sum() > (policy.maps[0] != UNKNOWN).sum()


def test_a_policy_bumping_into_a_wall_stays_and_succeeds_when_it_reaches_the_goal():
    w = _world([".#G", "...", "..."], start=(0, 0), goal=(0, 2))
    r = run_episode(w, MemoryOnlyWorldModel(), _Compass(2), seed=0, navigation=NavigationConfig(max_steps=3))
    assert r.path == [(0, 0)] * 4 and r.bumps == 3 and not r.success


class _Clock:
    """A fake clock: time moves only when a plug-in says it spent some."""

    def __init__(self) -> None:
        self.now = 0.0

    def perf_counter(self) -> float:
        return self.now

    thread_time = perf_counter  # the planner budget's clock (prism_plan.episodes.budget): CPU seconds of the thread


class _SlowPlanner:
    def __init__(self, clock: _Clock, seconds: float) -> None:
        self.clock, self.seconds = clock, seconds

    def plan(self, tiles, start, goal, costs=None):
        self.clock.now += self.seconds
        return AStarPlanner().plan(tiles, start, goal, costs)


@pytest.mark.parametrize(("seconds", "over"), [(1.9, False), (2.1, True)], ids=["under-2s", "over-2s"])
def test_the_default_planner_budget_is_two_seconds(monkeypatch, worlds, seconds, over):
    clock = _Clock()
    monkeypatch.setattr(navigation, "time", clock)
    monkeypatch.setattr(budget, "time", clock)
    r = run_episode(worlds[2], CentrePriorWorldModel(), _SlowPlanner(clock, seconds), seed=0)
    assert r.planner_calls > 0
    assert r.plan_time_s == pytest.approx(seconds * r.planner_calls)
    assert (r.failure_reasons.get("over-time-budget", 0) == r.planner_calls) is over
    assert (r.planner_failures == r.planner_calls) is over and (r.planned_steps == 0) is over


class _SlowModel:
    def __init__(self, clock: _Clock, seconds: float) -> None:
        self.clock, self.seconds, self.calls = clock, seconds, 0

    def predict(self, view, rng):
        self.calls += 1
        self.clock.now += self.seconds
        return CentrePriorWorldModel().predict(view, rng)


def test_model_time_is_the_time_spent_in_the_world_model(monkeypatch, worlds):
    clock = _Clock()
    monkeypatch.setattr(navigation, "time", clock)
    model = _SlowModel(clock, 0.25)
    r = run_episode(worlds[2], model, _SlowPlanner(clock, 0.5), seed=0)
    assert model.calls == r.steps > 0
    assert r.model_time_s == pytest.approx(0.25 * model.calls)
    assert r.plan_time_s == pytest.approx(0.5 * r.planner_calls)
