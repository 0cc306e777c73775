"""The Memory Module: what is seen is written, what is seen again is overwritten, nothing is forgotten."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core.memory import Memory, goal_cells, overlay
from prism_plan.core.sensing import Observation, SensorConfig, sense
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL


def _observation(shape, cells: dict) -> Observation:
    tiles = np.full(shape, UNKNOWN, dtype=np.int64)
    visible = np.zeros(shape, dtype=bool)
    for cell, code in cells.items():
        tiles[cell], visible[cell] = code, True
    return Observation(tiles=tiles, visible=visible)


def test_a_new_memory_knows_nothing():
    mem = Memory((3, 4))
    assert mem.tiles.shape == (3, 4) and (mem.tiles == UNKNOWN).all() and not mem.known.any()
    assert mem.goal_cells() == []


def test_a_cell_seen_again_is_overwritten_with_the_latest_sighting():
    mem = Memory((3, 3))
    mem.update(_observation((3, 3), {(0, 0): WALL, (0, 1): EMPTY, (1, 1): SLIPPERY}))
    mem.update(_observation((3, 3), {(0, 0): EMPTY, (1, 1): GOAL, (2, 2): WALL}))
    expected = np.full((3, 3), UNKNOWN)
    expected[0, 0], expected[0, 1], expected[1, 1], expected[2, 2] = EMPTY, EMPTY, GOAL, WALL
    np.testing.assert_array_equal(mem.tiles, expected)
    assert mem.goal_cells() == [(1, 1)]


def test_cells_outside_the_view_keep_what_memory_had():
    # Cells outside the view keep what memory had, whatever the observation holds there.
    mem = Memory((2, 2))
    mem.update(_observation((2, 2), {(0, 0): WALL, (1, 1): EMPTY}))
    obs = Observation(tiles=np.full((2, 2), GOAL), visible=np.array([[False, True], [False, False]]))
    mem.update(obs)
    np.testing.assert_array_equal(mem.tiles, [[WALL, GOAL], [UNKNOWN, EMPTY]])


def test_noisy_sightings_follow_the_latest_reading_along_an_episode(worlds):
    # With sensor noise a cell is read differently on different steps; memory holds the latest.
    w = worlds[40]
    rng = np.random.default_rng(3)
    mem, latest = Memory(w.tiles.shape), np.full(w.tiles.shape, UNKNOWN)
    cfg = SensorConfig(noise_sd=0.8)
    changed = 0
    for pos in [w.start, w.goal, w.start, w.goal]:
        obs = sense(w.tiles, pos, cfg, rng)
        before = mem.tiles.copy()
        mem.update(obs)
        latest[obs.visible] = obs.tiles[obs.visible]
        changed += int(((before != UNKNOWN) & (before != mem.tiles)).sum())
        np.testing.assert_array_equal(mem.tiles, latest)
    assert changed > 0  # the overwrite path really ran


def test_memory_of_a_noiseless_walk_equals_the_union_of_views(worlds):
    w = worlds[100]
    mem, seen = Memory(w.tiles.shape), np.zeros(w.tiles.shape, dtype=bool)
    r, c = w.start
    for pos in [(r, c), (w.goal[0], w.goal[1]), (9 - r, 9 - c)]:
        obs = sense(w.tiles, pos)
        mem.update(obs)
        seen |= obs.visible
    assert seen.sum() > 13
    np.testing.assert_array_equal(mem.known, seen)
    np.testing.assert_array_equal(mem.tiles[seen], w.tiles[seen])


@pytest.mark.parametrize(("cells", "expected"), [
    ({}, []), ({(2, 1): GOAL}, [(2, 1)]), ({(2, 1): GOAL, (0, 3): GOAL, (1, 0): WALL}, [(0, 3), (2, 1)]),
], ids=["none", "one", "two-row-major"])
def test_goal_cells_are_listed_in_row_major_order(cells, expected):
    tiles = np.zeros((3, 4), dtype=np.int64)
    for cell, code in cells.items():
        tiles[cell] = code
    got = goal_cells(tiles)
    assert got == expected and all(type(v) is int for cell in got for v in cell)


def test_overlay_writes_known_memory_over_the_hypothesis_and_copies():
    memory = np.array([[UNKNOWN, WALL], [GOAL, UNKNOWN]])
    hypothesis = np.array([[SLIPPERY, EMPTY], [EMPTY, GOAL]])
    out = overlay(hypothesis, memory)
    np.testing.assert_array_equal(out, [[SLIPPERY, WALL], [GOAL, GOAL]])
    out[0, 0] = WALL
    assert hypothesis[0, 0] == SLIPPERY and memory[0, 0] == UNKNOWN
