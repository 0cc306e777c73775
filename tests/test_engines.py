"""The lockstep and sequential engines, per-episode plug-in state, belief planners, the watchdog."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest

from planners.astar import AStarPlanner
from prism_plan.runs.config import load_config
from prism_plan.runs.harness import (
    Condition,
    UnitFailure,
    WorkUnit,
    build,
    planner_condition,
    policy_condition,
    run_unit,
)
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.episodes.navigation import PluginFailure, run_episode, run_episodes
from prism_plan.core.settings import NavigationConfig
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN
from worldmodels.centre_prior import CentrePriorWorldModel
from worldmodels.memory_only import MemoryOnlyWorldModel

TIMING = ("plan_time_s", "model_time_s", "wall_time_s")


def _rows(engine: str, condition: Condition, level: float = 1.0, episodes=tuple(range(30))):
    config = load_config("paper", overrides={"harness": {"engine": engine}})
    rows = run_unit(WorkUnit(condition, 0, level, tuple(episodes)), config)
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


@pytest.mark.parametrize("condition", [planner_condition("memory", "astar"),
                                       planner_condition("centre-prior", "astar"),
                                       planner_condition("memory", "ompl-rrtconnect")],
                         ids=lambda c: c.id)
def test_engines_give_identical_rows_without_float_models(condition):
    assert _rows("lockstep", condition) == _rows("sequential", condition)


def test_engines_give_identical_rows_for_a_dqn_on_memory():
    # The DQN is a float model, but act_batch settles its near-ties with act()'s single forward,
    # so on the exact memory world model (and the batched moves) the rows are the sequential ones.
    condition = policy_condition("dqn-memory")
    assert _rows("lockstep", condition, episodes=range(40)) == _rows("sequential", condition, episodes=range(40))


@pytest.mark.parametrize("condition", [planner_condition("no-memory", "astar"),
                                       planner_condition("gan", "ompl-rrtconnect")], ids=lambda c: c.id)
def test_the_gan_gives_the_sequential_rows_with_its_resamples_drawn_ahead(condition):
    # Lockstep asks for a step's prediction and its backtrack resamples in one predict_batch call
    # (the GAN draws in list order); OMPL's episodes run one at a time, in calls of 1 + 3 entries.
    lock = _rows("lockstep", condition, level=0.5, episodes=range(40))
    assert lock == _rows("sequential", condition, level=0.5, episodes=range(40))
    assert sum(r["resamples_adopted"] for r in lock) > 0


@pytest.mark.parametrize("name", ["ompl-kpiece1", "ompl-rrtconnect"])
def test_an_ompl_episode_does_not_depend_on_the_episodes_interleaved_with_it(worlds, name):
    # Every OMPL query seeds OMPL's process-global seed generator from its episode and index, so
    # the lockstep engine may interleave OMPL episodes; with the seed per episode it could not.
    from prism_plan.runs.harness import lockstep_safe
    from prism_plan.contracts.registry import load

    cls = load("planner", name)
    planner = cls()
    assert lockstep_safe(planner)
    assert not lockstep_safe(cls(replace(planner.config, fresh_planner=False)))
    alone = run_episode(worlds[7], MemoryOnlyWorldModel(), planner, 77)
    together = run_episodes(worlds[:12], MemoryOnlyWorldModel(), planner, [1, 2, 3, 4, 5, 6, 7, 77, 8, 9, 10, 11])
    assert together[7].path == alone.path and together[7].planner_calls == alone.planner_calls


class CountingModel:
    """A deterministic world model that records how it was called."""

    name = "counting"

    def __init__(self) -> None:
        self.single = self.batched = 0

    def predict(self, view, rng):
        self.single += 1
        return MemoryOnlyWorldModel().predict(view, rng)

    def predict_batch(self, views, rngs):
        self.batched += 1
        return [MemoryOnlyWorldModel().predict(v, r) for v, r in zip(views, rngs)]


def test_lockstep_calls_the_batch_method_once_per_step_for_all_live_episodes(worlds):
    model = CountingModel()
    batch = worlds[:12]
    results = run_episodes(batch, model, AStarPlanner(), list(range(12)))
    assert model.single == 0
    assert model.batched == max(r.steps for r in results)


def test_an_episode_does_not_depend_on_its_batch_mates(worlds):
    alone = run_episode(worlds[5], CentrePriorWorldModel(), AStarPlanner(), 77)
    together = run_episodes(worlds[:10], CentrePriorWorldModel(), AStarPlanner(), [1, 2, 3, 4, 5, 77, 6, 7, 8, 9])
    assert together[5].path == alone.path and together[5].steps == alone.steps


class EpisodeCountingPlanner(AStarPlanner):
    """A planner with per-episode state: it remembers its episode's seed and its own calls."""

    created: list = []

    def for_episode(self, seed):
        twin = EpisodeCountingPlanner()
        twin.episode_seed, twin.calls = seed, 0
        EpisodeCountingPlanner.created.append(twin)
        return twin

    def plan(self, tiles, start, goal, costs=None):
        self.calls += 1
        return super().plan(tiles, start, goal, costs)


def test_for_episode_gives_every_episode_its_own_planner(worlds):
    EpisodeCountingPlanner.created = []
    results = run_episodes(worlds[:6], MemoryOnlyWorldModel(), EpisodeCountingPlanner(), [10, 11, 12, 13, 14, 15])
    assert [p.episode_seed for p in EpisodeCountingPlanner.created] == [10, 11, 12, 13, 14, 15]
    assert [p.calls for p in EpisodeCountingPlanner.created] == [r.planner_calls for r in results]


class BeliefPlanner:
    """Reads the belief; heads for the cell with the highest goal probability."""

    uses_belief = True

    def __init__(self) -> None:
        self.seen: list = []

    def plan(self, tiles, start, goal, costs=None, *, belief=None):
        self.seen.append((goal, belief))
        target = np.unravel_index(int(np.argmax(belief.probs[GOAL])), tiles.shape)
        return AStarPlanner().plan(np.where(tiles == GOAL, EMPTY, tiles), start, tuple(int(x) for x in target))


class ProbModel:
    """Uniform class probabilities; the goal posterior puts all mass on the far corner."""

    def predict(self, view, rng):
        h, w = view.shape
        probs = np.full((5, h, w), 0.25)
        probs[4] = 0.0
        probs[GOAL] = 0.0
        probs[GOAL, h - 1, w - 1] = 1.0
        samples = np.zeros((2, h, w), dtype=np.int64)
        samples[:, h - 1, w - 1] = GOAL
        return MapHypothesis(tiles=np.where(view.memory == UNKNOWN, EMPTY, view.memory), probs=probs,
                             samples=samples)


def test_a_belief_planner_is_called_every_step_with_the_overlaid_belief(worlds):
    planner = BeliefPlanner()
    world = worlds[3]
    result = run_episode(world, ProbModel(), planner, 5)
    assert result.planner_calls == len(planner.seen) >= result.steps  # every step, goal in the map or not
    goal0, belief0 = planner.seen[0]
    assert goal0 is None  # the map has no goal cell: only a belief planner is called
    memory0 = result.path[0]
    # evidence is one-hot in probs and written into every sample
    assert belief0.probs[EMPTY][memory0] == 1.0 and belief0.samples[:, memory0[0], memory0[1]].tolist() == [0, 0]


class SleepyPlanner:
    """Never returns in time."""

    def plan(self, tiles, start, goal, costs=None):
        time.sleep(3600)


def test_a_planner_that_never_returns_is_stopped_and_recorded(worlds):
    nav = NavigationConfig(planner_time_limit_s=0.02, max_steps=6)  # a sleep is caught by the hang guard (20x)
    t0 = time.perf_counter()
    world = next(w for w in worlds if abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1]) <= 2)
    result = run_episode(world, CentrePriorWorldModel(), SleepyPlanner(), 1, navigation=nav)
    assert time.perf_counter() - t0 < 5
    assert result.failure_reasons.get("over-time-budget") == result.planner_calls > 0
    assert result.planner_failures == result.planner_calls


class RaisingModel:
    name = "raising"

    def predict(self, view, rng):
        if view.step == 2:
            raise FloatingPointError("operands could not be broadcast")
        return MemoryOnlyWorldModel().predict(view, rng)


def test_a_raising_world_model_stops_the_episode_naming_itself(worlds):
    with pytest.raises(PluginFailure, match=r"world model 'raising' raised FloatingPointError"):
        run_episodes(worlds[:4], RaisingModel(), AStarPlanner(), [1, 2, 3, 4])


def test_the_built_plugin_cache_knows_the_configuration():
    fast = load_config("paper", overrides={"ompl": {"optimizing_time_s": 0.002}})
    slow = load_config("paper", overrides={"ompl": {"optimizing_time_s": 0.5}})
    assert build("planner", "ompl-rrtstar", fast, 0) is build("planner", "ompl-rrtstar", fast, 0)
    assert build("planner", "ompl-rrtstar", slow, 0).config.optimizing_time_s == 0.5


def test_a_plugin_failure_in_a_unit_names_the_condition(monkeypatch):
    from prism_plan.runs import harness

    condition = Condition("raising+astar", "raising", "astar", "planner")
    config = load_config("paper")
    monkeypatch.setitem(harness._BUILT, ("worldmodel", "raising", 0, harness._config_key(config)), RaisingModel())
    with pytest.raises(UnitFailure, match=r"raising\+astar \(estimate 0, randomness 0.5, episodes 0-2\)"):
        run_unit(WorkUnit(condition, 0, 0.5, (0, 1, 2)), config)
