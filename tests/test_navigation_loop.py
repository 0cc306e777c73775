"""The episode loop's random choices and its backtrack resampling, counted exactly."""

from __future__ import annotations

import numpy as np
import pytest

from planners.astar import AStarPlanner
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.episodes.navigation import NavigationConfig, run_episode
from prism_plan.core.sensing import visible_cells
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN
from worldmodels.memory_only import MemoryOnlyWorldModel


class _Guessing:
    """A stochastic model: unknown reads empty; while the goal is unseen, each draw puts the goal
    on a random unknown cell other than the last draw's (``fixed``: always the first unknown
    cell in row-major order, so a redraw never changes the goal set)."""

    def __init__(self, fixed: bool = False, stochastic: bool = True) -> None:
        self.fixed, self.stochastic, self.calls, self.last = fixed, stochastic, 0, None

    def predict(self, view, rng):
        self.calls += 1
        tiles = np.where(view.memory == UNKNOWN, EMPTY, view.memory)
        unknown = [tuple(int(v) for v in cell) for cell in np.argwhere(view.memory == UNKNOWN)]
        if not (view.memory == GOAL).any() and len(unknown) > 1:
            k = 0 if self.fixed else int(rng.integers(len(unknown)))
            if not self.fixed and unknown[k] == self.last:
                k = (k + 1) % len(unknown)
            self.last = unknown[k]
            tiles[unknown[k]] = GOAL
        return MapHypothesis(tiles=tiles)


class _FirstMovePolicy:
    """A policy that always walks east (bumping at the border)."""

    def act(self, hypothesis, view):
        return 2


def _iterations(result) -> int:
    return result.steps + (1 if result.terminated == "no-valid-neighbour" else 0)


def _revisit_steps(result) -> int:
    """Loop iterations that started on a cell already stood on."""
    return sum(1 for i in range(_iterations(result)) if result.path[i] in result.path[:i])


def _revisits_by_goal_knowledge(world, result) -> tuple[int, int]:
    """(revisits before the goal was ever in view, revisits after)."""
    before = after = 0
    known = False
    for i in range(_iterations(result)):
        known = known or bool(visible_cells(world.tiles, result.path[i])[world.goal])
        if result.path[i] in result.path[:i]:
            after, before = (after + 1, before) if known else (after, before + 1)
    return before, after


@pytest.fixture(scope="module")
def revisiting(worlds):
    """(world, seed) pairs whose episodes revisit cells under both guessing models (checked)."""
    found = []
    for i, w in enumerate(worlds):
        fixed = run_episode(w, _Guessing(fixed=True), AStarPlanner(), seed=i)
        moving = run_episode(w, _Guessing(), AStarPlanner(), seed=i)
        if _revisit_steps(fixed) >= 2 and _revisits_by_goal_knowledge(w, moving)[0] >= 2:
            found.append((w, i))
        if len(found) == 4:
            break
    assert len(found) == 4
    return found


def test_every_revisit_redraws_and_adopts_the_first_draw_that_moves_the_goal(revisiting):
    for world, seed in revisiting:
        model = _Guessing()
        r = run_episode(world, model, AStarPlanner(), seed=seed)
        unseen, seen = _revisits_by_goal_knowledge(world, r)
        assert unseen > 0
        # Goal unseen: the first redraw guesses another cell and is adopted.  Goal seen: every
        # draw holds the same goal, so all three redraws are tried and none is adopted.
        assert r.resamples_adopted == unseen
        assert model.calls == _iterations(r) + unseen + 3 * seen


def test_redraws_that_never_change_the_goal_are_tried_three_times(revisiting):
    for world, seed in revisiting:
        model = _Guessing(fixed=True)
        r = run_episode(world, model, AStarPlanner(), seed=seed)
        assert r.resamples_adopted == 0
        assert model.calls == r.steps + 3 * _revisit_steps(r)


@pytest.mark.parametrize("tries", [0, 1, 5], ids=["off", "one", "five"])
def test_the_number_of_redraws_is_configurable(revisiting, tries):
    world, seed = revisiting[0]
    model = _Guessing(fixed=True)
    r = run_episode(world, model, AStarPlanner(), seed=seed,
                    navigation=NavigationConfig(backtrack_resamples=tries))
    assert model.calls == r.steps + tries * _revisit_steps(r)


def test_a_deterministic_model_is_never_redrawn(revisiting):
    world, seed = revisiting[0]
    model = _Guessing(fixed=True, stochastic=False)
    r = run_episode(world, model, AStarPlanner(), seed=seed)
    assert _revisit_steps(r) > 0 and model.calls == r.steps and r.resamples_adopted == 0


def test_a_policy_acts_on_the_first_draw(worlds):
    model = _Guessing()
    r = run_episode(worlds[0], model, _FirstMovePolicy(), seed=0, navigation=NavigationConfig(max_steps=30))
    assert _revisit_steps(r) > 0  # it bumps into the east border and stays
    assert model.calls == r.steps == 30 and r.resamples_adopted == 0 and r.bumps > 0


def test_another_seed_gives_another_episode(worlds):
    far = [w for w in worlds if abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1]) >= 8][:5]
    for w in far:
        paths = {tuple(run_episode(w, MemoryOnlyWorldModel(), AStarPlanner(), seed=s).path) for s in range(6)}
        assert len(paths) > 1
    again = [run_episode(far[0], MemoryOnlyWorldModel(), AStarPlanner(), seed=4).path for _ in range(2)]
    assert again[0] == again[1]


def test_the_model_generator_follows_the_seed(revisiting):
    world, seed = revisiting[0]
    a, b, c = (run_episode(world, _Guessing(), AStarPlanner(), seed=s) for s in (seed, seed, seed + 1))
    assert a.path == b.path and a.path != c.path
