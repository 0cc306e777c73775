"""The lockstep engine's batched steps against the single-episode functions they replace."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.episodes.lockstep import overlay_all
from prism_plan.core.memory import goal_cells, overlay
from prism_plan.core.tiles import GOAL, UNKNOWN


def _maps(n: int, seed: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    hypotheses = [rng.choice([0, 1, 2, GOAL], size=(7, 9), p=[0.6, 0.3, 0.07, 0.03]) for _ in range(n)]
    evidence = [np.where(rng.random((7, 9)) < rng.random(), rng.integers(0, 4, (7, 9)), UNKNOWN)
                for _ in range(n)]
    return hypotheses, evidence


def test_batched_overlay_and_goal_cells_equal_the_single_functions():
    hypotheses, evidence = _maps(300, seed=2)
    combined, goals, summaries = overlay_all(hypotheses, evidence)
    counts = set()
    for i, (h, e) in enumerate(zip(hypotheses, evidence)):
        one = overlay(h, e)
        assert combined[i].dtype == one.dtype and np.array_equal(combined[i], one)
        cells = goal_cells(one)
        assert np.array_equal(goals[i], one == GOAL)
        assert summaries[i] == (len(cells), cells[0] if cells else None)
        counts.add(min(len(cells), 2))
    assert counts == {0, 1, 2}   # no goal, one goal and several goals all occur


@pytest.mark.parametrize("spoil", ["dtype", "shape", "list"])
def test_maps_that_do_not_stack_are_left_to_the_single_functions(spoil):
    hypotheses, evidence = _maps(4, seed=3)
    if spoil == "dtype":
        hypotheses[2] = hypotheses[2].astype(np.int32)
    elif spoil == "shape":
        evidence[1] = evidence[1][:, :8]
    else:
        hypotheses[0] = hypotheses[0].tolist()
    assert overlay_all(hypotheses, evidence) is None


def test_a_policy_step_skips_the_goal_cells():
    hypotheses, evidence = _maps(5, seed=4)
    combined, goals, summaries = overlay_all(hypotheses, evidence, with_goals=False)
    assert goals is None and summaries is None
    assert all(np.array_equal(c, overlay(h, e)) for c, h, e in zip(combined, hypotheses, evidence))


class SwitchingModel:
    """A stochastic model whose batched answers stack on some calls and not on others (the dtype
    changes every third call); the values are those of ``predict``."""

    name = "switching"
    stochastic = True

    def __init__(self) -> None:
        self.calls = 0

    def predict(self, view, rng):
        from prism_plan.contracts.interfaces import MapHypothesis

        guess = rng.choice([0, 1, GOAL], size=view.memory.shape, p=[0.85, 0.145, 0.005])
        return MapHypothesis(tiles=np.where(view.memory == UNKNOWN, guess, view.memory))

    def predict_batch(self, views, rngs):
        from prism_plan.contracts.interfaces import MapHypothesis

        self.calls += 1
        dtype = np.int32 if self.calls % 3 == 0 else np.int64
        return [MapHypothesis(tiles=self.predict(v, r).tiles.astype(dtype)) for v, r in zip(views, rngs)]


def test_lockstep_equals_sequential_when_batching_falls_back_between_steps(worlds):
    from planners.astar import AStarPlanner
    from prism_plan.episodes.navigation import run_episode, run_episodes

    # (Before the fix, a step overlaid one by one kept the goal masks of an earlier batched step, and a
    # batched resample offer compared against those: 3 of these 60 episodes went another way.)
    batch = worlds[-60:]
    together = run_episodes(batch, SwitchingModel(), AStarPlanner(), list(range(60)))
    alone = [run_episode(w, SwitchingModel(), AStarPlanner(), i) for i, w in enumerate(batch)]
    assert [(r.path, r.resamples_adopted) for r in together] == [(r.path, r.resamples_adopted) for r in alone]
    assert sum(r.resamples_adopted for r in alone) > 0


def test_large_maps_are_overlaid_one_by_one():
    from prism_plan.episodes.lockstep import BATCH_CELLS

    side = int(BATCH_CELLS ** 0.5) + 1
    maps = [np.zeros((side, side), dtype=np.int64) for _ in range(2)]
    assert overlay_all(maps, maps) is None
    assert overlay_all([m[:8, :8] for m in maps], [m[:8, :8] for m in maps]) is not None


class CoinGoalModel:
    """Stochastic, drawing entry by entry in list order: the goal is guessed at a fixed cell or, on
    a coin flip, at a random one, so a resample is adopted at the first, second or third draw or never."""

    stochastic = True
    draws_in_order = True

    def __init__(self) -> None:
        self.calls = self.entries = 0

    def predict(self, view, rng):
        from prism_plan.contracts.interfaces import MapHypothesis

        tiles = np.where(view.memory == UNKNOWN, 0, view.memory)
        cell = (9, 9) if rng.random() < 0.5 else tuple(rng.integers(0, 10, 2))
        if not (view.memory == GOAL).any() and view.memory[cell] == UNKNOWN:
            tiles[cell] = GOAL
        return MapHypothesis(tiles=tiles)

    def predict_batch(self, views, rngs):
        self.calls += 1
        self.entries += len(views)
        return [self.predict(v, r) for v, r in zip(views, rngs)]


def test_resamples_drawn_ahead_leave_every_generator_where_drawing_alone_would(worlds):
    from planners.astar import AStarPlanner
    from prism_plan.episodes.navigation import run_episode, run_episodes

    batch = worlds[:40]
    model = CoinGoalModel()
    together = run_episodes(batch, model, AStarPlanner(), list(range(40)))
    alone = [run_episode(w, CoinGoalModel(), AStarPlanner(), i) for i, w in enumerate(batch)]
    assert [(r.path, r.resamples_adopted) for r in together] == [(r.path, r.resamples_adopted) for r in alone]
    # The resamples joined the step's call (one call a step, plus one to rewind after early adoptions),
    # and some episodes adopted early, so rewinding was needed for the paths to agree.
    steps = max(r.steps for r in together)
    assert steps < model.calls < 2 * steps
    assert sum(r.resamples_adopted for r in together) > 10


class CyclingPolicy:
    """A deterministic policy: its action cycles with the step, optionally through a bad one."""

    world_model = "memory"
    connectivities = (4, 8)

    def __init__(self, actions: tuple[int, ...]) -> None:
        self.actions = actions

    def act(self, hypothesis, view):
        return self.actions[(view.step + view.position[0]) % len(self.actions)]


@pytest.mark.parametrize(("actions", "connectivity"), [((0, 2, 1, 3, 2), 4), ((4, 0, 7, 2, 5, 6, 1), 8)],
                         ids=["4-connected", "8-connected"])
def test_policy_moves_batched_or_not_are_the_single_episode_moves(worlds, actions, connectivity):
    from prism_plan.episodes.navigation import run_episode, run_episodes
    from worldmodels.memory_only import MemoryOnlyWorldModel

    batch = worlds[::15]
    kw = {"kind": "policy", "connectivity": connectivity}
    together = run_episodes(batch, MemoryOnlyWorldModel(), CyclingPolicy(actions), list(range(20)), **kw)
    alone = [run_episode(w, MemoryOnlyWorldModel(), CyclingPolicy(actions), i, **kw) for i, w in enumerate(batch)]
    assert [(r.path, r.bumps, r.policy_steps) for r in together] == [(r.path, r.bumps, r.policy_steps) for r in alone]
    assert sum(r.bumps for r in alone) > 0


@pytest.mark.parametrize("bad", [-1, 4], ids=["minus-1", "4-on-a-4-connected-grid"])
def test_an_action_outside_the_grid_rules_fails_in_lockstep_as_alone(worlds, bad):
    from prism_plan.episodes.navigation import PluginFailure, run_episode, run_episodes
    from worldmodels.memory_only import MemoryOnlyWorldModel

    policy = CyclingPolicy((0, bad))
    errors = []
    for call in (lambda: run_episode(worlds[3], MemoryOnlyWorldModel(), policy, 0, kind="policy"),
                 lambda: run_episodes(worlds[:6], MemoryOnlyWorldModel(), policy, list(range(6)), kind="policy")):
        with pytest.raises((ValueError, PluginFailure)) as info:
            call()
        errors.append(type(info.value))
    assert errors[0] == errors[1]


class TwoPassModel(CoinGoalModel):
    """Stochastic, but its predict_batch draws in two passes (every entry's coin, then every entry's
    cell): a generator given k times in a row is not left as k predict calls leave it."""

    draws_in_order = None

    def predict_batch(self, views, rngs):
        from prism_plan.contracts.interfaces import MapHypothesis

        self.calls += 1
        coins = [r.random() < 0.5 for r in rngs]
        cells = [tuple(r.integers(0, 10, 2)) for r in rngs]
        out = []
        for view, coin, cell in zip(views, coins, cells):
            tiles = np.where(view.memory == UNKNOWN, 0, view.memory)
            cell = (9, 9) if coin else cell
            if not (view.memory == GOAL).any() and view.memory[cell] == UNKNOWN:
                tiles[cell] = GOAL
            out.append(MapHypothesis(tiles=tiles))
        return out

    def predict(self, view, rng):
        return self.predict_batch([view], [rng])[0]


def test_a_model_that_does_not_declare_draws_in_order_resamples_round_by_round(worlds):
    from planners.astar import AStarPlanner
    from prism_plan.episodes.navigation import run_episode, run_episodes

    # Its draws would change if the engine asked for a step's resamples in one call.
    batch = worlds[:40]
    together = run_episodes(batch, TwoPassModel(), AStarPlanner(), list(range(40)))
    alone = [run_episode(w, TwoPassModel(), AStarPlanner(), i) for i, w in enumerate(batch)]
    assert [(r.path, r.resamples_adopted) for r in together] == [(r.path, r.resamples_adopted) for r in alone]
    assert sum(r.resamples_adopted for r in together) > 10
