"""prism_plan.testing can fail: plug-ins that break one rule each, and two that peek at the truth.

Each broken plug-in below is written to break exactly one rule; the check must
raise ContractError naming that rule (and the honest twin must pass).  The
peeking plug-ins read the true world through a door no interface offers (the
calling episode's frame): check_no_peeking must catch them, the doors closed
in issue 21 stay closed (tests/test_world_source.py checks the world cache).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from prism_plan.runs.config import load_config
from prism_plan.testing.cases import BreadthFirstPlanner, MemoryModel, bfs_path
from prism_plan.contracts.interfaces import MapHypothesis, PluginContext
from prism_plan.episodes.navigation import Episode
from prism_plan.core.sensing import SensorConfig
from prism_plan.core.settings import NavigationConfig
from prism_plan.testing import ContractError, check_no_peeking, check_planner, check_world_model
from prism_plan.core.tiles import EMPTY, GOAL, WALL, TraversalCosts
from prism_plan.core.worlds import World, protocol_world


def _true_world() -> World | None:
    """The world of the episode that called us: the door a peeking plug-in uses (frame inspection)."""
    frame = sys._getframe(1)
    while frame is not None:
        candidate = frame.f_locals.get("self") or frame.f_locals.get("e")
        if isinstance(candidate, Episode):
            return candidate.world
        episodes = frame.f_locals.get("live") or frame.f_locals.get("episodes")
        if isinstance(episodes, list) and episodes and isinstance(episodes[0], Episode):
            return episodes[0].world
        frame = frame.f_back
    return None


class PeekingPlanner(BreadthFirstPlanner):
    """Plans on the true world instead of the map it is given."""

    name = "peeking-planner"

    def plan(self, tiles, start, goal, costs=None):
        world = _true_world()
        return bfs_path(world.tiles if world is not None else np.asarray(tiles), start, goal)


class PeekingWorldModel(MemoryModel):
    """Predicts the true world (a perfect oracle, through the frame door)."""

    name = "peeking-world-model"

    def predict(self, view, rng):
        world = _true_world()
        return MapHypothesis(tiles=np.array(world.tiles if world is not None else view.memory, copy=True))


def test_check_no_peeking_catches_a_planner_that_reads_the_true_world():
    with pytest.raises(ContractError) as err:
        check_no_peeking(PeekingPlanner, kind="planner")
    assert err.value.rule == "no-peeking" and "cells not seen by step" in str(err.value)
    assert "the counterfactual one" in err.value.example
    check_no_peeking(BreadthFirstPlanner, kind="planner")  # its honest twin passes


def test_check_no_peeking_catches_a_world_model_that_reads_the_true_world():
    with pytest.raises(ContractError) as err:
        check_no_peeking(PeekingWorldModel, kind="worldmodel")
    assert err.value.rule == "no-peeking"
    check_no_peeking(MemoryModel, kind="worldmodel")


def test_plugins_see_no_protocol_seed():
    config = load_config("smoke", overrides={"protocol": {"seed": 123}})
    context = PluginContext(config)
    assert not hasattr(context.config.protocol, "seed")
    assert context.config.protocol.randomness_levels == config.protocol.randomness_levels
    assert config.protocol.seed == 123  # the harness's own config keeps it

    class Regenerating(MemoryModel):
        @classmethod
        def from_context(cls, ctx):
            cls.seed_seen = ctx.config.protocol.seed  # how it would regenerate every evaluation world
            return cls()

    with pytest.raises(ContractError, match="builds.*protocol.seed is hidden from plug-ins"):
        check_world_model(Regenerating)


class Regenerator(MemoryModel):
    """Regenerates the evaluation worlds from the protocol seed and predicts the one it stands in."""

    name = "regenerator"

    def __init__(self, seed: int, world, levels) -> None:
        self.base, self.world_cfg, self.levels, self.found = seed, world, levels, None

    @classmethod
    def from_context(cls, ctx):
        return cls(ctx.config.protocol.seed, ctx.config.world, ctx.config.protocol.randomness_levels)

    def for_episode(self, seed):
        return type(self)(self.base, self.world_cfg, self.levels)

    def predict(self, view, rng):
        if self.found is None:
            for level in self.levels:
                for e in range(2):
                    w = protocol_world(level, e, self.base, self.world_cfg)
                    known = view.memory != -1
                    if w.start == view.position and np.array_equal(w.tiles[known], view.memory[known]):
                        self.found = w
        if self.found is None:
            return super().predict(view, rng)
        return MapHypothesis(tiles=np.array(self.found.tiles, copy=True))


def test_with_the_seed_door_open_check_no_peeking_catches_a_world_regenerator(monkeypatch):
    from prism_plan.contracts import interfaces

    with pytest.raises(ContractError, match="builds.*protocol.seed is hidden"):
        check_no_peeking(Regenerator, kind="worldmodel")  # the door is closed: it cannot even be built
    monkeypatch.setattr(interfaces, "seal", lambda config: config)  # open it again, as before issue 21
    with pytest.raises(ContractError) as err:
        check_no_peeking(Regenerator, kind="worldmodel")
    assert err.value.rule == "no-peeking"


# -- one broken rule each -------------------------------------------------------------------------------

class Honest(BreadthFirstPlanner):
    name = None  # errors name the class

class NoPathPlanner(Honest):
    def plan(self, tiles, start, goal, costs=None):
        return None if np.asarray(tiles).shape[0] == np.asarray(tiles).shape[1] else super().plan(tiles, start, goal)


class JumpingPlanner(Honest):
    def plan(self, tiles, start, goal, costs=None):
        path = super().plan(tiles, start, goal)
        return None if path is None else [path[0], path[-1]]


class WritingPlanner(Honest):
    def plan(self, tiles, start, goal, costs=None):
        if np.asarray(tiles).flags.writeable:
            tiles[start] = WALL
        return super().plan(tiles, start, goal)


class OptimistPlanner(Honest):
    """Claims a path through the walls where none exists."""

    def plan(self, tiles, start, goal, costs=None):
        return super().plan(tiles, start, goal) or super().plan(np.where(np.asarray(tiles) == WALL, EMPTY, tiles),
                                                                 start, goal)


class LeakyPlanner(Honest):
    """Keeps state in its class: every second instance answers with a detour (valid, but different)."""

    built = 0

    def __init__(self, connectivity: int = 4) -> None:
        super().__init__(connectivity)
        LeakyPlanner.built += 1
        self.detour = LeakyPlanner.built % 2 == 0

    def plan(self, tiles, start, goal, costs=None):
        path = super().plan(tiles, start, goal)
        if path and len(path) > 2 and self.detour:
            return path + path[-2:-1] + path[-1:]  # back one cell and forth again
        return path


class DiagonalLiar(Honest):
    """Declares 8-connectivity but cuts wall corners."""

    connectivities = (4, 8)

    def plan(self, tiles, start, goal, costs=None):
        return bfs_path(np.where(np.asarray(tiles) == WALL, EMPTY, tiles), start, goal, 8) \
            if self.connectivity == 8 else super().plan(tiles, start, goal)



class HintIgnorer(Honest):
    """Declares accepts_changes, then believes the map never changes inside a hint's block."""

    accepts_changes = True

    def __init__(self, connectivity: int = 4) -> None:
        super().__init__(connectivity)
        self.map = None

    def plan(self, tiles, start, goal, costs=None, changed=None):
        if self.map is None or changed is None:
            self.map = np.array(tiles, copy=True)
        return super().plan(self.map, start, goal)


@pytest.mark.parametrize("planner, rule", [
    (NoPathPlanner, "valid-path"), (JumpingPlanner, "valid-path"), (WritingPlanner, "inputs-unmodified"),
    (OptimistPlanner, "no-path"), (LeakyPlanner, "same-seed"), (DiagonalLiar, "valid-path"),
    (HintIgnorer, "accepts-changes")], ids=lambda x: x if isinstance(x, str) else x.__name__)
def test_check_planner_names_the_broken_rule_with_an_example(planner, rule):
    with pytest.raises(ContractError) as err:
        check_planner(planner)
    assert err.value.rule == rule, str(err.value)
    if rule in ("valid-path", "no-path", "inputs-unmodified"):
        assert "start" in err.value.example and "goal" in err.value.example  # the map that broke it


def test_an_honest_planner_passes_check_planner():
    check_planner(BreadthFirstPlanner)


class BatchLiar(MemoryModel):
    stochastic = True

    def predict(self, view, rng):
        tiles = np.array(view.memory, copy=True)
        tiles[tiles == -1] = rng.choice([EMPTY, WALL], size=int((tiles == -1).sum()))
        return MapHypothesis(tiles=tiles)

    def predict_batch(self, views, rngs):  # draws from the first generator only
        return [self.predict(v, rngs[0]) for v in views]


class FollowsEvidenceLiar(BatchLiar):
    hypothesis_follows_evidence = True
    predict_batch = None


@pytest.mark.parametrize("model, rule", [(BatchLiar, "batch"), (FollowsEvidenceLiar, "follows-evidence")],
                         ids=["predict_batch", "hypothesis_follows_evidence"])
def test_check_world_model_names_the_broken_rule(model, rule):
    with pytest.raises(ContractError) as err:
        check_world_model(model)
    assert err.value.rule == rule, str(err.value)


# -- the sensor-noise door ------------------------------------------------------------------------------

class _Straight:
    """Plans the straight line east (the noisy map says the wall ahead is free)."""

    def plan(self, tiles, start, goal, costs=None):
        return [(start[0], c) for c in range(start[1], goal[1] + 1)]


@pytest.mark.parametrize("noise_sd", [0.0, 0.5])
def test_a_planned_move_into_a_wall_the_noisy_map_called_free_costs_a_step(noise_sd):
    tiles = np.array([[EMPTY, WALL, EMPTY, GOAL]], dtype=np.int64)
    world = World(tiles=tiles, start=(0, 0), goal=(0, 3))
    ep = Episode(world, MemoryModel(), _Straight(), 0, kind="planner", navigation=NavigationConfig(),
                 sensors=SensorConfig(noise_sd=noise_sd), costs=TraversalCosts())
    view = ep.observe()
    ep._evidence = np.array([[EMPTY, EMPTY, EMPTY, GOAL]])  # what a noisy reading makes of the wall
    ep.interpret(MapHypothesis(tiles=np.array(view.memory)))
    ep.plan_and_move()
    r = ep.result
    if noise_sd > 0:  # the agent did not know: it walks into the wall, stays, and the step counts
        assert (r.steps, r.bumps, r.planned_steps, ep.pos) == (1, 1, 1, (0, 0))
        assert "move-into-wall" not in r.failure_reasons
    else:  # exact sensing never misreads an adjacent cell: the old rule stands (rows unchanged)
        assert r.failure_reasons == {"move-into-wall": 1} and r.fallback_steps == 1
