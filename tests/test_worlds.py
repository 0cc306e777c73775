from __future__ import annotations

import numpy as np
import pytest

from prism_plan.episodes.navigation import bfs_distance
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, WALL
from prism_plan.core.worlds import WorldConfig, generate_world, goal_offset


@pytest.mark.parametrize("size", [5, 10, 16, 32], ids=lambda s: f"size{s}")
def test_every_world_connects_start_and_goal(size):
    rng = np.random.default_rng(size)
    for level in (0.0, 0.25, 0.5, 0.75, 1.0):
        for _ in range(40):
            w = generate_world(size, level, rng)
            assert w.tiles.shape == (size, size)
            assert bfs_distance(w.tiles, w.start, w.goal) > 0


def test_tiles_use_only_true_world_codes(worlds):
    for w in worlds:
        assert set(np.unique(w.tiles)) <= {EMPTY, WALL, SLIPPERY, GOAL}
        assert (w.tiles == GOAL).sum() == 1
        assert w.tiles[w.goal] == GOAL and w.tiles[w.start] == EMPTY and w.start != w.goal


def test_goal_is_the_centre_at_randomness_zero(worlds):
    assert all(w.goal == (5, 5) for w in worlds if w.randomness == 0.0)


@pytest.mark.parametrize("level", [0.25, 0.5, 0.75], ids=str)
def test_goal_offset_grows_with_randomness(level):
    rng = np.random.default_rng(1)
    k = goal_offset(10, level)
    goals = {generate_world(10, level, rng).goal for _ in range(300)}
    assert all(abs(r - 5) <= k and abs(c - 5) <= k for r, c in goals)
    assert max(max(abs(r - 5), abs(c - 5)) for r, c in goals) == k


def test_goal_anywhere_at_full_randomness():
    rng = np.random.default_rng(2)
    goals = {generate_world(10, 1.0, rng).goal for _ in range(2000)}
    assert {r for r, _ in goals} == set(range(10)) and {c for _, c in goals} == set(range(10))


def test_opening_rate_matches_the_paper():
    # With the carved walk excluded, about 30 % of the remaining cells open.
    rng = np.random.default_rng(3)
    cfg = WorldConfig(path_slippery_prob=0.0, open_prob=0.3)
    opened = []
    for _ in range(300):
        w = generate_world(10, 1.0, rng, cfg)
        opened.append((w.tiles != WALL).mean())
    # carved path + 30 % of the rest: strictly between 0.3 and 1
    assert 0.35 < np.mean(opened) < 0.7


def test_same_generator_state_gives_the_same_world():
    a = generate_world(10, 0.5, np.random.default_rng(9))
    b = generate_world(10, 0.5, np.random.default_rng(9))
    assert np.array_equal(a.tiles, b.tiles) and a.start == b.start and a.goal == b.goal


@pytest.mark.parametrize("size,level", [(2, 0.0), (10, -0.1), (10, 1.5)], ids=["tiny", "neg", "above1"])
def test_bad_arguments_raise_value_error(size, level):
    with pytest.raises(ValueError):
        generate_world(size, level, np.random.default_rng(0))


def test_alternative_readings_are_selectable_and_checked():
    rng = np.random.default_rng(4)
    cfg = WorldConfig(deviations="perpendicular", goal_anywhere_at_full_randomness=False)
    goals = {generate_world(10, 1.0, rng, cfg).goal for _ in range(400)}
    assert all(1 <= r <= 9 and 1 <= c <= 9 for r, c in goals)
    with pytest.raises(ValueError, match="accepted: perpendicular-or-backward, perpendicular"):
        WorldConfig(deviations="sideways")
