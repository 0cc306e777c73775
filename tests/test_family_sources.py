"""World families as world sources: [world] source = FAMILY plays the family's test split (tune: validation)."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core import families
from prism_plan.core.connectivity import bfs_moves
from prism_plan.core.sources import EPISODE_STRIDE, WorldSourceError
from prism_plan.core.tiles import GOAL, WALL
from prism_plan.runs.config import ConfigError, load_config
from prism_plan.runs.worlds import world_source

FAMILIES = list(families.FAMILIES)


def _config(family: str, size: int = 16, **protocol):
    return load_config("smoke", overrides={"world": {"source": family, "size": size},
                                           "navigation": {"max_steps": 0}, "protocol": protocol})


@pytest.mark.parametrize("family", FAMILIES)
def test_a_family_source_draws_solvable_read_only_worlds_of_its_size(family: str) -> None:
    source = world_source(_config(family))
    assert source.shape == (16, 16) and source.largest_cap() == 256  # auto cap: one step per cell
    for level in source.levels:
        w = source.world(level, 1)
        assert w.tiles.shape == (16, 16) and not w.tiles.flags.writeable
        assert w.tiles[w.goal] == GOAL and w.tiles[w.start] != WALL
        assert bfs_moves(w.tiles, w.start, w.goal, 4, WALL) > 0


@pytest.mark.parametrize("family", FAMILIES)
def test_the_test_split_is_what_plays_and_tune_plays_other_worlds(family: str) -> None:
    test = world_source(_config(family))
    tune = world_source(_config(family, split="tune"))
    spec = families.family(family)
    for e in range(3):
        assert test.world(0.5, e).seed == spec.splits.test[e]
        assert tune.world(0.5, e).seed == spec.splits.validation[e]
        assert spec.splits.split_of(test.world(0.5, e).seed) == "test"
    same = families.split_world(family, 16, 0.5, "test", 2)
    assert np.array_equal(test.world(0.5, 2).tiles, same.tiles)


def test_the_protocol_seed_selects_a_block_of_the_split() -> None:
    a = world_source(_config("rooms", seed=1)).world(0.0, 0)
    assert a.seed == families.family("rooms").splits.test[EPISODE_STRIDE]


def test_a_seed_past_the_split_is_refused() -> None:
    source = world_source(_config("maze", seed=10))
    with pytest.raises(WorldSourceError, match="use a smaller seed"):
        source.world(0.0, 0)


def test_the_goal_is_known_only_when_asked() -> None:
    assert not world_source(_config("caves")).world(0.0, 0).goal_known
    config = load_config("smoke", overrides={"world": {"source": "caves", "size": 16, "family_goal_known": True}})
    assert world_source(config).world(0.0, 0).goal_known


def test_an_unknown_source_or_split_is_one_error_listing_what_is_accepted() -> None:
    with pytest.raises(ConfigError, match="known: caves, generated, maze, movingai, random, rooms, warehouse"):
        load_config("smoke", overrides={"world": {"source": "forest"}})
    with pytest.raises(ConfigError, match="accepted: test, tune"):
        load_config("smoke", overrides={"protocol": {"split": "train"}})


def test_tune_on_the_papers_generator_plays_other_worlds_and_test_the_papers() -> None:
    from prism_plan.core.worlds import protocol_world

    test = world_source(load_config("smoke")).world(0.25, 3)
    tune = world_source(load_config("smoke", overrides={"protocol": {"split": "tune"}})).world(0.25, 3)
    assert np.array_equal(test.tiles, protocol_world(0.25, 3, 0).tiles)
    assert not np.array_equal(test.tiles, tune.tiles)


def test_every_built_in_source_is_registered_under_its_kind() -> None:
    """The entry points in pyproject.toml name each WorldSource class of the core by its ``kind``."""
    import inspect

    from prism_plan.contracts import registry
    from prism_plan.core import sources

    built_in = {cls.kind: cls for _, cls in inspect.getmembers(sources, inspect.isclass)
                if issubclass(cls, sources.WorldSource) and cls.kind}
    assert set(built_in) == {"generated", "movingai", *FAMILIES}
    for kind, cls in built_in.items():
        assert registry.load("world", kind) is cls
