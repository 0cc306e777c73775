"""How the loop treats its plug-ins: planner or policy, per-episode instances, and BFS on odd maps."""

from __future__ import annotations

import numpy as np
import pytest

from planners.astar import AStarPlanner
from prism_plan.episodes.navigation import bfs_distance, run_episode
from prism_plan.core.tiles import EMPTY, WALL
from worldmodels.memory_only import MemoryOnlyWorldModel


class _PlannerWithAct(AStarPlanner):
    """Has both plan() and act(): a planner unless the condition says otherwise."""

    def __init__(self) -> None:
        super().__init__()
        self.acted = 0

    def act(self, hypothesis, view):
        self.acted += 1
        return 0


def test_an_object_with_plan_and_act_is_a_planner_by_default(worlds):
    decision = _PlannerWithAct()
    r = run_episode(worlds[4], MemoryOnlyWorldModel(), decision, seed=0)
    assert decision.acted == 0 and r.policy_steps == 0 and r.planned_steps + r.fallback_steps == r.steps
    forced = _PlannerWithAct()
    p = run_episode(worlds[4], MemoryOnlyWorldModel(), forced, seed=0, kind="policy")
    assert forced.acted == p.steps == p.policy_steps > 0


class _Factory:
    """A planner factory: each episode gets its own planner, made from the episode seed."""

    def __init__(self) -> None:
        self.made = []

    def for_episode(self, seed):
        planner = _Counting(seed)
        self.made.append(planner)
        return planner

    def plan(self, tiles, start, goal, costs=None):  # never used: the per-episode planner is
        raise AssertionError("the shared object planned")


class _Counting(AStarPlanner):
    def __init__(self, seed: int) -> None:
        super().__init__()
        self.seed_value, self.calls = seed, 0

    def plan(self, tiles, start, goal, costs=None):
        self.calls += 1
        return super().plan(tiles, start, goal, costs)


def test_for_episode_gives_each_episode_its_own_planner(worlds):
    factory = _Factory()
    results = [run_episode(worlds[i], MemoryOnlyWorldModel(), factory, seed=s) for i, s in ((10, 7), (11, 8))]
    assert [p.seed_value for p in factory.made] == [7, 8]
    assert [p.calls for p in factory.made] == [r.planner_calls for r in results]
    assert all(r.failure_reasons.get("exception:AssertionError", 0) == 0 for r in results)


def test_bfs_does_not_wrap_around_the_border():
    # Column 0 is cut off; the last column is open.  Negative indices must not reach it.
    tiles = np.array([[EMPTY, WALL, EMPTY], [WALL, WALL, EMPTY], [EMPTY, WALL, EMPTY]])
    assert bfs_distance(tiles, (0, 0), (2, 0)) == -1
    assert bfs_distance(tiles.T.copy(), (0, 0), (0, 2)) == -1  # the same across rows


class _Alternating:
    """A stochastic model whose every draw guesses the next cell of a fixed cycle as the goal."""

    stochastic = True
    name = "alternating"

    def __init__(self) -> None:
        self.guesses = []

    def predict(self, view, rng):
        from prism_plan.contracts.interfaces import MapHypothesis
        from prism_plan.core.tiles import GOAL, UNKNOWN

        tiles = np.where(view.memory == UNKNOWN, EMPTY, view.memory)
        if not (view.memory == GOAL).any():
            unknown = [tuple(int(v) for v in c) for c in np.argwhere(view.memory == UNKNOWN)]
            guess = unknown[len(self.guesses) % len(unknown)]
            tiles[guess] = GOAL
            self.guesses.append((view.step, guess))
        return MapHypothesis(tiles=tiles)


class _GoalSpy(AStarPlanner):
    def __init__(self) -> None:
        super().__init__()
        self.goals = []

    def plan(self, tiles, start, goal, costs=None):
        self.goals.append(goal)
        return super().plan(tiles, start, goal, costs)


def test_the_planner_plans_on_the_adopted_redraw(worlds):
    checked = 0
    for i, w in enumerate(worlds[:60]):
        model, spy = _Alternating(), _GoalSpy()
        r = run_episode(w, model, spy, seed=i)
        if r.resamples_adopted == 0:
            continue
        # Each planner call gets the goal of the step's last draw: the adopted one on a revisit.
        last_guess = {}
        for step, guess in model.guesses:
            last_guess[step] = guess
        unseen_calls = [g for g in spy.goals if g in set(last_guess.values())]
        assert unseen_calls and all(g == last_guess[s] for s, g in zip(sorted(last_guess), spy.goals))
        checked += 1
    assert checked >= 3


class _Plain:
    """A model with no declared hooks at all (no stochastic, no overlay_source): reads unknown as empty."""

    def __init__(self) -> None:
        self.calls = 0

    def predict(self, view, rng):
        from prism_plan.contracts.interfaces import MapHypothesis

        self.calls += 1
        return MapHypothesis(tiles=np.zeros_like(view.memory))  # ignores memory entirely


class _MapSpy(AStarPlanner):
    def __init__(self) -> None:
        super().__init__()
        self.maps = []

    def plan(self, tiles, start, goal, costs=None):
        self.maps.append(np.array(tiles))
        return super().plan(tiles, start, goal, costs)


def test_a_model_without_hooks_is_deterministic_and_overlaid_with_memory(worlds):
    from prism_plan.core.sensing import visible_cells

    for i, w in enumerate(worlds[100:160]):
        model, spy = _Plain(), _MapSpy()
        r = run_episode(w, model, spy, seed=i)
        revisits = sum(1 for k in range(r.steps) if r.path[k] in r.path[:k])
        assert model.calls == r.steps  # never redrawn, revisits or not
        if revisits and spy.maps:
            break
    else:
        raise AssertionError("no revisiting episode found")
    # Memory, not just the current view, is written over the all-empty hypothesis: what was
    # seen from the start reads true in every later map (walls included).
    seen = visible_cells(w.tiles, r.path[0])
    assert (w.tiles[seen] == WALL).any()
    for tiles in spy.maps:
        assert (tiles[seen] == w.tiles[seen]).all()


def test_a_cap_of_zero_is_the_size_scaled_cap_the_papers_100_on_10x10(worlds):
    from prism_plan.core.settings import NavigationConfig

    auto = run_episode(worlds[0], _Plain(), AStarPlanner(), seed=0, navigation=NavigationConfig(max_steps=0))
    paper = run_episode(worlds[0], _Plain(), AStarPlanner(), seed=0, navigation=NavigationConfig(max_steps=100))
    assert auto.steps > 0 and (auto.path, auto.success, auto.terminated) == (paper.path, paper.success,
                                                                             paper.terminated)


class _BeliefSpy:
    uses_belief = True

    def __init__(self) -> None:
        self.calls = []

    def plan(self, tiles, start, goal, costs=None, belief=None):
        self.calls.append((goal, belief))
        # explore


class _ProbModel:
    name = "probs"

    def predict(self, view, rng):
        from prism_plan.contracts.interfaces import MapHypothesis
        from prism_plan.core.tiles import NUM_CHANNELS

        probs = np.full((NUM_CHANNELS, *view.memory.shape), 1.0 / NUM_CHANNELS)
        return MapHypothesis(tiles=np.zeros_like(view.memory), probs=probs)


def test_a_belief_planner_gets_the_models_belief_every_step(worlds):
    spy = _BeliefSpy()
    r = run_episode(worlds[7], _ProbModel(), spy, seed=0)
    assert len(spy.calls) == r.planner_calls == r.steps > 0
    goal, belief = spy.calls[0]
    assert goal in (None, worlds[7].goal) and belief is not None and belief.probs is not None
    unknown = belief.tiles == EMPTY
    assert np.allclose(belief.probs.sum(axis=0), 1.0) and unknown.any()
    policy_kind = _BeliefSpy()
    policy_kind.act = lambda hypothesis, view: 0
    run_episode(worlds[7], _ProbModel(), policy_kind, seed=0, kind="policy")
    assert policy_kind.calls == []  # a policy condition never plans


class _TickingClock:
    def __init__(self) -> None:
        self.now = 0.0

    def perf_counter(self) -> float:
        return self.now


def test_overlay_and_resample_time_count_as_model_time(monkeypatch, worlds):
    from prism_plan.episodes import navigation

    clock = _TickingClock()
    real_overlay = navigation.overlay

    def slow_overlay(hypothesis, memory):
        clock.now += 0.125
        return real_overlay(hypothesis, memory)

    monkeypatch.setattr(navigation, "time", clock)
    monkeypatch.setattr(navigation, "overlay", slow_overlay)
    calls = []
    monkeypatch.setattr(navigation, "overlay", lambda h, m: (calls.append(1), slow_overlay(h, m))[1])
    r = run_episode(worlds[2], _Alternating(), AStarPlanner(), seed=0)
    assert r.resamples_adopted > 0 and len(calls) > r.steps  # redraws were overlaid too
    assert r.model_time_s == pytest.approx(0.125 * len(calls))
