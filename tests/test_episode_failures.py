"""A raising or miscounting world model or policy stops the episodes as a PluginFailure naming it."""

from __future__ import annotations

import pytest

from planners.astar import AStarPlanner
from prism_plan.episodes.navigation import PluginFailure, run_episode, run_episodes
from worldmodels.memory_only import MemoryOnlyWorldModel


class _Named:
    name = "broken-model"

    def predict(self, view, rng):
        raise ZeroDivisionError("no belief today")


class _Anonymous:
    name = ""

    def predict(self, view, rng):
        raise KeyError("x")


class _ShortBatch(MemoryOnlyWorldModel):
    name = "short"

    def predict_batch(self, views, rngs):
        return [self.predict(v, r) for v, r in zip(views[1:], rngs[1:])]


class _Policy:
    def __init__(self, mode: str) -> None:
        self.mode = mode

    def act(self, hypothesis, view):
        if self.mode == "raise":
            raise RuntimeError("stuck")
        return 0

    def act_batch(self, hypotheses, views):
        if self.mode == "short":
            return [0] * (len(views) - 1)
        return [self.act(h, v) for h, v in zip(hypotheses, views)]


def test_a_raising_world_model_is_named_with_its_error(worlds):
    with pytest.raises(PluginFailure) as err:
        run_episode(worlds[0], _Named(), AStarPlanner(), seed=0)
    failure = err.value
    assert (failure.role, failure.plugin) == ("world model", "broken-model")
    assert isinstance(failure.original, ZeroDivisionError)
    assert str(failure) == "world model 'broken-model' raised ZeroDivisionError: no belief today"
    # The harness names it as registered (a subclass may inherit another plug-in's ``name``).
    assert failure.named("my-model") == "world model 'my-model' raised ZeroDivisionError: no belief today"


def test_a_model_without_a_name_is_named_by_its_class(worlds):
    with pytest.raises(PluginFailure, match=r"^world model '_Anonymous' raised KeyError"):
        run_episode(worlds[0], _Anonymous(), AStarPlanner(), seed=0)


def test_a_batch_of_the_wrong_length_is_a_plugin_failure(worlds):
    with pytest.raises(PluginFailure, match=r"world model 'short' .*returned 2 hypotheses for 3 views"):
        run_episodes(worlds[:3], _ShortBatch(), AStarPlanner(), [0, 1, 2])
    assert len(run_episodes(worlds[:3], _ShortBatch(), AStarPlanner(), [0, 1, 2], batch=False)) == 3


@pytest.mark.parametrize(("mode", "message"), [("raise", r"policy '_Policy' raised RuntimeError: stuck"),
                                                ("short", r"act_batch returned 1 actions for 2 views")],
                         ids=["raises", "short-batch"])
def test_a_failing_policy_is_a_plugin_failure(worlds, mode, message):
    with pytest.raises(PluginFailure, match=message) as err:
        run_episodes(worlds[:2], MemoryOnlyWorldModel(), _Policy(mode), [0, 1])
    assert err.value.role == "policy"


def test_worlds_and_seeds_must_pair_up(worlds):
    with pytest.raises(ValueError, match="2 worlds but 3 seeds"):
        run_episodes(worlds[:2], MemoryOnlyWorldModel(), AStarPlanner(), [0, 1, 2])
