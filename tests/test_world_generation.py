"""The world generator's probabilities, measured, and golden worlds of the shipped protocol."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from prism_plan.core.seeds import rng, world_seed
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, WALL
from prism_plan.core.worlds import WorldConfig, generate_world, goal_offset, place_goal

LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)


def _pair(seed: int, level: float, **config):
    """The world for ``config`` and, from the same generator seed, its carved walk alone.

    The walk draws the same numbers whatever the opening probabilities are (they are drawn
    after it), so the open_prob=0 world's non-wall cells are exactly the carved cells.
    """
    world = generate_world(10, level, np.random.default_rng(seed), WorldConfig(**config))
    walk = generate_world(10, level, np.random.default_rng(seed), WorldConfig(**{**config, "open_prob": 0.0}))
    return world, walk.tiles != WALL


def _rate(hits: int, trials: int, p: float) -> float:
    """How many binomial standard errors the observed rate lies from ``p``."""
    return abs(hits / trials - p) / np.sqrt(p * (1 - p) / trials)


def test_the_walk_is_unchanged_by_the_opening_probabilities():
    for seed in range(30):
        a = generate_world(10, 0.5, np.random.default_rng(seed), WorldConfig(open_prob=0.0))
        b = generate_world(10, 0.5, np.random.default_rng(seed), WorldConfig(open_prob=0.0, open_slippery_prob=0.9))
        c = generate_world(10, 0.5, np.random.default_rng(seed))
        assert np.array_equal(a.tiles, b.tiles) and a.start == c.start and a.goal == c.goal
        assert ((a.tiles != WALL) <= (c.tiles != WALL)).all()  # opening only ever adds cells


def test_each_remaining_wall_opens_with_the_paper_probability():
    # Opened cells are marked slippery (open_slippery_prob=1) and the walk stays empty.
    hits = trials = 0
    for seed in range(300):
        world, carved = _pair(seed, LEVELS[seed % 5], path_slippery_prob=0.0, open_slippery_prob=1.0)
        assert not (world.tiles[carved] == SLIPPERY).any()
        hits += int((world.tiles[~carved] == SLIPPERY).sum())
        trials += int((~carved).sum())
    assert trials > 15000 and _rate(hits, trials, 0.3) < 5  # paper: 0.3


def test_opened_cells_are_slippery_with_the_paper_probability():
    hits = trials = 0
    for seed in range(300):
        world, carved = _pair(seed, LEVELS[seed % 5], path_slippery_prob=0.0, open_prob=1.0)
        assert (world.tiles != WALL).all()
        hits += int((world.tiles[~carved] == SLIPPERY).sum())
        trials += int((~carved).sum())
    assert _rate(hits, trials, 0.1) < 5  # paper: 0.1


def test_carved_cells_are_slippery_with_the_paper_probability():
    hits = trials = 0
    for seed in range(600):
        world = generate_world(10, LEVELS[seed % 5], np.random.default_rng(seed), WorldConfig(open_prob=0.0))
        path = (world.tiles != WALL)
        path[world.start] = path[world.goal] = False  # always empty / goal
        hits += int((world.tiles[path] == SLIPPERY).sum())
        trials += int(path.sum())
    assert trials > 3000 and _rate(hits, trials, 0.1) < 5  # paper: 0.1


def _carved_excess(deviation_prob: float, deviations: str = "perpendicular-or-backward") -> list[int]:
    """Carved cells beyond the Manhattan distance + 1, per world."""
    out = []
    for seed in range(400):
        w = generate_world(10, 0.5, np.random.default_rng(seed),
                           WorldConfig(open_prob=0.0, deviation_prob=deviation_prob, deviations=deviations))
        manhattan = abs(w.start[0] - w.goal[0]) + abs(w.start[1] - w.goal[1])
        out.append(int((w.tiles != WALL).sum()) - manhattan - 1)
    return out


def test_a_walk_without_deviations_is_a_shortest_path():
    assert set(_carved_excess(0.0)) == {0}


def test_deviations_lengthen_the_walk_by_about_what_the_paper_rate_gives():
    excess = np.array(_carved_excess(0.3))
    assert excess.min() >= 0 and (excess > 0).mean() > 0.5
    # More deviations give longer walks; fewer, shorter ones.
    assert np.mean(_carved_excess(0.1)) < excess.mean() < np.mean(_carved_excess(0.5))


@pytest.mark.parametrize("size", [5, 10, 11, 16], ids=lambda s: f"size{s}")
def test_goal_offset_is_the_documented_half_width(size):
    for level in (0.0, 0.25, 0.5, 0.75, 0.99):
        assert goal_offset(size, level) == int(level * (size // 2 - 1))
    assert goal_offset(size, 1.0) is None
    assert goal_offset(size, 1.0, anywhere_at_full=False) == size // 2 - 1


def test_place_goal_covers_the_whole_square_and_nothing_else():
    generator = np.random.default_rng(0)
    cells = {place_goal(10, 0.75, generator) for _ in range(2000)}
    k = goal_offset(10, 0.75)
    assert cells == {(r, c) for r in range(5 - k, 6 + k) for c in range(5 - k, 6 + k)}
    anywhere = {place_goal(5, 1.0, generator) for _ in range(2000)}
    assert anywhere == {(r, c) for r in range(5) for c in range(5)}
    assert all(type(v) is int for cell in cells for v in cell)


def test_start_is_never_the_goal_even_on_the_smallest_grid():
    generator = np.random.default_rng(1)
    for _ in range(300):
        w = generate_world(3, 1.0, generator)
        assert w.start != w.goal and w.tiles[w.start] == EMPTY and w.tiles[w.goal] == GOAL
        assert w.size == 3 and w.randomness == 1.0


@pytest.mark.parametrize("size", [3.0, "10", None], ids=["float", "str", "none"])
def test_a_size_that_is_not_an_integer_is_refused(size):
    with pytest.raises(ValueError, match="integer >= 3"):
        generate_world(size, 0.0, np.random.default_rng(0))


def test_numpy_integer_sizes_and_level_bounds_are_accepted():
    w = generate_world(np.int64(4), 1.0, np.random.default_rng(0))
    assert w.tiles.shape == (4, 4) and type(w.size) is int
    assert generate_world(4, 0.0, np.random.default_rng(0)).goal == (2, 2)


def _digest(size: int = 10, episodes: int = 20, config: WorldConfig | None = None) -> str:
    h = hashlib.sha256()
    for level in LEVELS:
        for e in range(episodes):
            w = generate_world(size, level, rng(world_seed(0, level, e)), config)
            h.update(w.tiles.astype("<i8").tobytes())
            h.update(repr((w.start, w.goal)).encode())
    return h.hexdigest()


# The first episode at randomness 0.5 of the paper protocol (base seed 0), as the shipped
# results saw it: '#' wall, '.' empty, '~' slippery, 'G' goal.
FIRST_HALF_RANDOM_WORLD = """\
####.#.###
###.#.#~..
###..#####
###.G##.#.
#.....###.
#..####..#
....#.####
...#####..
.#.##~#.##
~#..##.#.#"""


def test_golden_world_of_the_paper_protocol():
    paper = WorldConfig()  # the defaults are the paper's world: 10x10, the same probabilities
    w = generate_world(paper.size, 0.5, rng(world_seed(0, 0.5, 0)), paper)
    assert "\n".join("".join(".#~G"[v] for v in row) for row in w.tiles) == FIRST_HALF_RANDOM_WORLD
    assert (w.start, w.goal) == ((6, 0), (3, 4))


@pytest.mark.parametrize(("size", "episodes", "config", "expected"), [
    (10, 20, None, "c8771d78faac99cc02c1613e997e46637cc555d516effdf1a64724de5341b0e5"),
    (10, 20, WorldConfig(deviations="perpendicular", goal_anywhere_at_full_randomness=False),
     "91186238c9c76c922d42a1e980713f7a99b8c6023c87d2ce9e2b104407eb527d"),
    (16, 4, None, "f732bd088c9183e8c8f4828aec44f9cf61a3abe4c94cf0a44282c36e3cfe771b"),
], ids=["paper-10x10", "alternative-readings", "16x16"])
def test_golden_worlds_are_unchanged(size, episodes, config, expected):
    # Every shipped result rests on these worlds: if this fails, the generator changed and
    # the shipped results no longer match the code (rerun them, then record the new digest).
    assert _digest(size, episodes, config) == expected
