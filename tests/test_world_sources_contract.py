"""Every registered world source keeps the world-source contract (prism_plan.testing.sources.check_world_source)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from prism_plan.contracts import registry
from prism_plan.core.sources import GeneratedWorlds, MovingAIWorlds, RoomsWorlds, WorldSource
from prism_plan.core.worlds import World, WorldConfig
from prism_plan.testing.sources import check_world_source

DATA = Path(__file__).parent / "data" / "movingai"


def small_config(kind: str) -> WorldConfig:
    """A small [world] section for each registered source: families at 16x16, movingai on the rooms test map."""
    if kind == "movingai":
        return WorldConfig(source="movingai", map=str(DATA / "rooms.map"), scenarios=str(DATA / "rooms.scen"))
    if kind == "generated":
        return WorldConfig()
    return WorldConfig(source=kind, size=16)


@pytest.mark.parametrize("kind", registry.names("world"))
def test_every_registered_world_source_keeps_the_contract(kind: str) -> None:
    cls = registry.load("world", kind)
    report = check_world_source(cls, small_config(kind))
    assert report.kind == kind and report.test_worlds >= 3
    if kind == "movingai":  # a scenario file has one set of queries: tune is refused, never the test worlds
        assert report.tune_refused and "world.scenarios empty" in report.tune_refused
    else:
        assert report.tune_refused is None and report.tune_worlds == report.test_worlds


@pytest.mark.parametrize("connectivity", [4, 8])
def test_pairs_drawn_on_a_map_without_scenarios_keep_the_contract(connectivity: int) -> None:
    cfg = WorldConfig(source="movingai", map=str(DATA / "rooms.map"), connectivity=connectivity)
    report = check_world_source(MovingAIWorlds, cfg, episodes_per_level=5)
    assert report.tune_refused is None and report.tune_worlds == report.test_worlds == 15


# -- the checker itself catches breaches ------------------------------------------------------


class WriteableTiles(RoomsWorlds):
    def world(self, level: float, episode: int) -> World:
        w = super().world(level, episode)
        return replace(w, tiles=np.array(w.tiles))


class SameOnTune(GeneratedWorlds):
    @property
    def base_seed(self) -> int:
        return self.seed  # ignores the split


class Unseeded(RoomsWorlds):
    draws = 0

    def world(self, level: float, episode: int) -> World:
        Unseeded.draws += 1
        return super().world(level, episode + Unseeded.draws)


class Disjoined(GeneratedWorlds):
    def world(self, level: float, episode: int) -> World:
        w = super().world(level, episode)
        tiles = np.full(w.tiles.shape, 1, dtype=w.tiles.dtype)  # all wall but start and goal
        tiles[w.start], tiles[w.goal] = 0, 3
        if abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1]) == 1:
            tiles[w.start] = 1
        tiles.flags.writeable = False
        return replace(w, tiles=tiles)


@pytest.mark.parametrize(("cls", "cfg", "message"), [
    (WriteableTiles, WorldConfig(source="rooms", size=16), "writeable"),
    (SameOnTune, WorldConfig(), "also test worlds"),
    (Unseeded, WorldConfig(source="rooms", size=16), "another world"),
    (Disjoined, WorldConfig(), "no 4-connected path|on a wall"),
], ids=["writeable", "tune-is-test", "unseeded", "no-path"])
def test_the_checker_names_each_breach(cls: type[WorldSource], cfg: WorldConfig, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_world_source(cls, cfg)
