"""World families: each family's statistics, determinism, solvability at 8/32/256, splits, input errors."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core import families as fam
from prism_plan.core.families import (
    FAMILIES,
    LEVELS,
    Splits,
    components,
    draw,
    parameters,
    split_world,
    world_rng,
)
from prism_plan.core.connectivity import bfs_moves
from prism_plan.core.tiles import EMPTY, GOAL, WALL

NAMES = list(FAMILIES)
LEVEL_IDS = [f"level-{v}" for v in LEVELS]


def _world(name: str, size: int, level: float, seed: int = 7):
    return draw(name, size, level, world_rng(name, size, level, seed))


def _walls(world) -> np.ndarray:
    return world.tiles == WALL


def _largest_free_square(free: np.ndarray) -> np.ndarray:
    """Side of the largest all-free square whose bottom-right corner is each cell."""
    h, w = free.shape
    side = np.zeros((h + 1, w + 1), dtype=np.int64)
    for r in range(h):
        for c in range(w):
            if free[r, c]:
                side[r + 1, c + 1] = 1 + min(side[r, c + 1], side[r + 1, c], side[r, c])
    return side[1:, 1:]


# -- statistics of each family ----------------------------------------------------------------
@pytest.mark.parametrize("level", LEVELS, ids=LEVEL_IDS)
def test_random_density_matches_its_level(level):
    world = _world("random", 256, level)
    density = parameters("random", 256, level)
    assert abs(_walls(world).mean() - density) < 0.01


@pytest.mark.parametrize("level", LEVELS, ids=LEVEL_IDS)
def test_rooms_are_free_blocks_joined_by_one_cell_doors(level):
    size = 32
    world = _world("rooms", size, level)
    k = int(parameters("rooms", size, level))
    spans = fam._spans(size, k)
    walls = _walls(world)
    for r0, r1 in spans:
        for c0, c1 in spans:
            assert not walls[r0:r1, c0:c1].any(), "a room's interior holds a wall"
    lines = [hi for _, hi in spans[:-1]]
    doors = 0
    for line in lines:
        for cut in (walls[line, :], walls[:, line]):
            for lo, hi in spans:  # each room-side stretch of a wall line has at most one door
                gaps = int((~cut[lo:hi]).sum())
                assert gaps <= 1
                doors += gaps
    assert doors >= k * k - 1, "fewer doors than a spanning tree of the rooms needs"
    assert components(~walls).max() == 1, "the doors do not join every room"


@pytest.mark.parametrize("level", LEVELS, ids=LEVEL_IDS)
def test_maze_corridors_have_the_level_width(level):
    size = 32
    world = _world("maze", size, level)
    w = int(parameters("maze", size, level))
    free = ~_walls(world)
    side = _largest_free_square(free)
    assert side.max() == w, "a free square wider than the corridor"
    # every free cell lies in some w x w free square (no corridor narrower than w)
    covered = np.zeros_like(free)
    for r, c in zip(*np.nonzero(side >= w)):
        covered[r - w + 1:r + 1, c - w + 1:c + 1] = True
    assert (covered == free).all()
    m = (size + 1) // (w + 1)
    passages = (free.sum() - m * m * w * w) // w
    assert passages == m * m - 1, "a perfect maze has one passage fewer than cells"
    assert components(free).max() == 1


@pytest.mark.parametrize("level", LEVELS, ids=LEVEL_IDS)
def test_warehouse_walls_are_whole_shelf_blocks(level):
    size = 32
    world = _world("warehouse", size, level)
    length = int(parameters("warehouse", size, level))
    walls = _walls(world)
    labels = components(walls)
    assert labels.max() >= 2, "fewer than two shelf blocks"
    for k in range(1, labels.max() + 1):
        rows, cols = np.nonzero(labels == k)
        assert (rows.max() - rows.min() + 1, cols.max() - cols.min() + 1) == (2, length)
        assert walls[rows.min():rows.max() + 1, cols.min():cols.max() + 1].all()
    assert not walls[[0, -1], :].any() and not walls[:, [0, -1]].any(), "no border aisle"
    assert components(~walls).max() == 1


@pytest.mark.parametrize("level", LEVELS, ids=LEVEL_IDS)
def test_caves_are_one_smoothed_component(level):
    world = _world("caves", 64, level)
    walls = _walls(world)
    assert components(~walls).max() == 1
    padded = np.pad(walls, 1, constant_values=True).astype(int)
    around = sum(padded[1 + dr:65 + dr, 1 + dc:65 + dc] for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc)
    # i.i.d. noise at 45 % leaves about half its walls with < 4 wall neighbours; the 4-5 rule none
    assert (around[walls] >= 4).mean() > 0.85
    assert 0.1 < walls.mean() < 0.95


@pytest.mark.parametrize("name", NAMES)
def test_five_levels_are_five_values_of_the_parameter(name):
    values = [parameters(name, 64, level) for level in LEVELS]
    assert len(set(values)) == len(LEVELS), "two levels with one parameter value"


# -- every world is solvable, deterministic, well formed ---------------------------------------
@pytest.mark.parametrize("size", [8, 32, 256], ids=lambda s: f"{s}x{s}")
@pytest.mark.parametrize("name", NAMES)
def test_every_drawn_world_has_a_start_goal_path(name, size):
    for level in LEVELS:
        world = _world(name, size, level)
        assert world.tiles.shape == (size, size)
        assert world.tiles[world.start] == EMPTY and world.tiles[world.goal] == GOAL
        assert (world.tiles == GOAL).sum() == 1
        assert set(np.unique(world.tiles)) <= {EMPTY, WALL, GOAL}
        assert bfs_moves(world.tiles, world.start, world.goal, 4, WALL) > 0
        assert world.randomness == level


@pytest.mark.parametrize("name", NAMES)
def test_a_seed_fixes_the_world(name):
    a, b = _world(name, 32, 0.5, seed=11), _world(name, 32, 0.5, seed=11)
    assert np.array_equal(a.tiles, b.tiles) and (a.start, a.goal) == (b.start, b.goal)
    others = [_world(name, 32, 0.5, seed=s) for s in range(12, 16)]
    assert any(not np.array_equal(a.tiles, o.tiles) or (a.start, a.goal) != (o.start, o.goal) for o in others)


def test_an_unsolvable_family_is_reported_after_bounded_redraws(monkeypatch):
    spec = FAMILIES["random"]
    walled = fam.FamilySpec("random", spec.parameter, spec.values, spec.meaning,
                            lambda size, d, rng: ~np.eye(size, dtype=bool), spec.fit)
    monkeypatch.setitem(FAMILIES, "random", walled)  # free cells on the diagonal only: none joined
    monkeypatch.setattr(fam, "MAP_TRIES", 3)
    monkeypatch.setattr(fam, "PAIR_TRIES", 3)
    with pytest.raises(RuntimeError, match="no solvable world"):
        draw("random", 8, 0.0, np.random.default_rng(0))


# -- splits ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_splits_are_disjoint(name):
    splits = FAMILIES[name].splits
    ranges = [splits.of(n) for n in Splits.NAMES]
    for i, a in enumerate(ranges):
        for b in ranges[i + 1:]:
            assert a.stop <= b.start or b.stop <= a.start
    for n, r in zip(Splits.NAMES, ranges):
        assert len(r) > 0 and splits.split_of(r.start) == n and splits.split_of(r.stop - 1) == n
    assert splits.split_of(max(r.stop for r in ranges)) is None


def test_overlapping_splits_are_refused():
    with pytest.raises(ValueError, match="overlap"):
        Splits(train=range(100), validation=range(50, 60), test=range(200, 300))


def test_split_worlds_are_the_worlds_of_their_seeds():
    test_range = FAMILIES["rooms"].splits.test
    world = split_world("rooms", 16, 0.25, "test", 3)
    again = _world("rooms", 16, 0.25, seed=test_range.start + 3)
    assert np.array_equal(world.tiles, again.tiles) and world.start == again.start
    with pytest.raises(ValueError, match="holds"):
        split_world("rooms", 16, 0.25, "test", len(test_range))


# -- bad input ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("args", "accepted"), [
    (("corridors", 32, 0.5), "accepted: rooms, maze, random, warehouse, caves"),
    (("rooms", 7, 0.5), "accepted: an integer 8..256"),
    (("rooms", 257, 0.5), "accepted: an integer 8..256"),
    (("rooms", 32.0, 0.5), "accepted: an integer 8..256"),
    (("rooms", True, 0.5), "accepted: an integer 8..256"),
    (("rooms", 32, 0.3), "accepted: 0.0, 0.25, 0.5, 0.75, 1.0"),
], ids=["unknown-family", "size-7", "size-257", "float-size", "bool-size", "level-0.3"])
def test_bad_input_names_what_is_accepted(args, accepted):
    with pytest.raises(ValueError, match=accepted.replace(".", r"\.")):
        draw(*args, np.random.default_rng(0))


@pytest.mark.parametrize("size", [8, 32], ids=lambda s: f"{s}x{s}")
def test_dense_random_worlds_redraw_pairs_cut_off_by_walls(size):
    """At density 0.3 walls wall off pockets; a pair from two pockets must be redrawn, never returned."""
    for seed in range(300):
        world = _world("random", size, 1.0, seed)
        assert bfs_moves(world.tiles, world.start, world.goal, 4, WALL) > 0, f"seed {seed}"
