"""Continuous paths to cell paths: traversal, corner cuts, repair; never a wall, never a corner cut."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from planners.ompl.grid import rasterise, reachable, remove_loops, repair, traverse
from planners.ompl.space import GridState, segment_cost
from prism_plan.core.paths import InvalidPathError, validate_path
from prism_plan.core.tiles import DEFAULT_COSTS, WALL
from prism_plan.core.worlds import generate_world


def _free_and_cost(tiles: np.ndarray) -> tuple[bytearray, list[float]]:
    cost = DEFAULT_COSTS.grid(tiles).ravel().tolist()
    return bytearray(c != float("inf") for c in cost), cost


def _assert_4_connected(cells) -> None:
    for a, b in pairwise(cells):
        assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1, (a, b)


@pytest.mark.parametrize("seg", [
    (0.5, 0.5, 3.5, 0.5), (0.5, 0.5, 0.5, 3.5), (3.2, 0.1, 0.4, 2.9), (0.5, 0.5, 3.5, 3.5),
    (3.5, 3.5, 0.5, 0.5), (1.0, 1.0, 3.0, 3.0), (0.0, 4.0, 4.0, 0.0), (4.0, 4.0, 0.0, 0.0),
], ids=["east", "south", "shallow-diagonal", "corner-diagonal", "corner-diagonal-back",
        "on-grid-points", "far-border-anti", "far-border"])
def test_traverse_is_4_connected_and_ends_at_the_endpoint_cells(seg) -> None:
    x0, y0, x1, y1 = seg
    cells = traverse(x0, y0, x1, y1, None, 4, 4)
    _assert_4_connected(cells)
    assert cells[0] == (min(int(y0), 3), min(int(x0), 3))
    assert cells[-1] == (min(int(y1), 3), min(int(x1), 3))


def test_traverse_goes_round_a_corner_through_the_free_side_cell() -> None:
    tiles = np.array([[0, 1], [0, 0]])  # (0, 1) is a wall, (1, 0) is free
    free, _ = _free_and_cost(tiles)
    assert traverse(0.5, 0.5, 1.5, 1.5, free, 2, 2) == [(0, 0), (1, 0), (1, 1)]
    tiles = np.array([[0, 0], [1, 0]])
    free, _ = _free_and_cost(tiles)
    assert traverse(0.5, 0.5, 1.5, 1.5, free, 2, 2) == [(0, 0), (0, 1), (1, 1)]


def test_exact_diagonal_corner_cut_between_two_walls_is_rejected() -> None:
    # The segment (0.5,0.5)->(1.5,1.5) touches only free cells except at the corner point:
    # OMPL's sampled motion check accepts it; the grid never does.
    tiles = np.array([[0, 1], [1, 3]])
    free, cost = _free_and_cost(tiles)
    raw = rasterise([(0.5, 0.5), (1.5, 1.5)], free, 2, 2)
    assert any(tiles[c] == WALL for c in raw)
    assert repair(raw, cost, 2, 2) is None  # no legal path exists: reject, never cut


@pytest.mark.parametrize("points", [
    [(0.5, 0.5), (1.55, 1.5), (2.5, 2.5)],          # grazes a wall corner by 0.05 cell
    [(0.5, 0.5), (2.5, 0.5), (2.5, 2.5)],            # jumps a one-cell wall
    [(0.5, 0.5), (2.5, 2.5)],                        # exact diagonal through two wall corners
], ids=["grazes-corner", "jumps-thin-wall", "diagonal-through-corners"])
def test_corner_cutting_paths_are_repaired_around_the_walls(points) -> None:
    tiles = np.array([[0, 1, 0],
                      [0, 1, 0],
                      [0, 0, 3]])
    free, cost = _free_and_cost(tiles)
    raw = rasterise(points, free, 3, 3)
    fixed = repair(raw, cost, 3, 3)
    assert fixed is not None
    cells, repairs = fixed
    path = validate_path(cells, tiles, (0, 0), (2, 2))
    assert repairs >= 1 or all(tiles[c] != WALL for c in raw)
    assert all(tiles[c] != WALL for c in path.cells)


def test_repair_rejects_a_path_ending_in_a_wall() -> None:
    tiles = np.array([[0, 0, 1]])
    _, cost = _free_and_cost(tiles)
    assert repair([(0, 0), (0, 1), (0, 2)], cost, 3, 1) is None


def test_remove_loops() -> None:
    assert remove_loops([(0, 0), (0, 1), (1, 1), (1, 0), (0, 0), (0, 1), (0, 2)]) == [(0, 0), (0, 1), (0, 2)]


def test_reachable() -> None:
    tiles = np.array([[0, 1, 0], [0, 1, 0], [0, 1, 0]])
    free, _ = _free_and_cost(tiles)
    assert reachable(free, 3, 3, (0, 0), (2, 0))
    assert not reachable(free, 3, 3, (0, 0), (0, 2))


def test_random_polylines_always_become_valid_paths_or_none() -> None:
    """Property test: arbitrary polylines (through walls, grazing corners) over 300 worlds."""
    rng = np.random.default_rng(0)
    repaired = rejected = 0
    for _ in range(300):
        world = generate_world(10, 1.0, rng)
        tiles = world.tiles
        free, cost = _free_and_cost(tiles)
        start = (world.start[1] + 0.5, world.start[0] + 0.5)
        goal = (world.goal[1] + 0.5, world.goal[0] + 0.5)
        inner = [tuple(rng.uniform(0, 10, 2)) for _ in range(int(rng.integers(0, 5)))]
        if rng.random() < 0.5:  # snap some points to cell corners to force exact corner crossings
            inner = [(float(round(x)), float(round(y))) for x, y in inner]
        raw = rasterise([start, *inner, goal], free, 10, 10)
        _assert_4_connected(raw)
        fixed = repair(raw, cost, 10, 10)
        if fixed is None:
            rejected += 1
            continue
        cells, repairs = fixed
        repaired += repairs > 0
        try:
            validate_path(cells, tiles, world.start, world.goal)
        except InvalidPathError as exc:  # pragma: no cover - the assertion message is the point
            pytest.fail(f"repair produced an invalid path: {exc}")
        assert len(set(cells)) == len(cells)  # loops removed
    assert repaired > 50  # the sample really exercised repair (70 of 300 with seed 0)
    assert rejected == 0   # generated worlds are solvable, so every stretch can be bridged


@pytest.mark.parametrize("seg", [(0.5, 0.5, 3.5, 0.5), (0.2, 0.7, 3.9, 2.1), (3.5, 3.5, 0.5, 0.5),
                                 (1.5, 0.5, 1.5, 3.5)], ids=["row", "oblique", "diagonal", "column"])
def test_segment_cost_is_the_l1_weighted_integral(seg) -> None:
    cost = [1.0, 3.0, 1.0, 3.0] * 4  # columns alternate 1, 3, 1, 3
    g = GridState(4, 4)
    g.load(cost, (0.5, 0.5))
    x0, y0, x1, y1 = seg
    k = 20000
    ts = (np.arange(k) + 0.5) / k
    xs, ys = x0 + (x1 - x0) * ts, y0 + (y1 - y0) * ts
    samples = np.array(cost).reshape(4, 4)[np.minimum(ys.astype(int), 3), np.minimum(xs.astype(int), 3)]
    expected = samples.mean() * (abs(x1 - x0) + abs(y1 - y0))
    assert segment_cost(g, *seg) == pytest.approx(expected, abs=2e-3)


def test_the_fast_motion_check_agrees_with_the_traversal_it_specialises():
    import random

    from planners.ompl.grid import segment_free
    from planners.ompl.space import motion_free

    rnd = random.Random(7)
    for _ in range(2000):
        w = h = 10
        free = bytearray(1 if rnd.random() > 0.35 else 0 for _ in range(w * h))
        # Include exact corner crossings (integer points) as well as general segments.
        pts = [rnd.choice([float(rnd.randint(0, 9)), rnd.uniform(0, 10)]) for _ in range(4)]
        x0, y0, x1, y1 = (min(p, 9.999) for p in pts)
        assert motion_free(free, w, h, x0, y0, x1, y1) == segment_free(x0, y0, x1, y1, free, w, h)


@pytest.mark.parametrize("with_array", [False, True], ids=["list", "list+array"])
def test_grid_state_load_updates_in_place_what_the_checkers_read(with_array) -> None:
    """Each query's map reaches the validity checker built once for the set-up (the map changes)."""
    from planners.ompl.space import validity_checker

    class S(list):
        pass

    g = GridState(4, 4)
    check = validity_checker(g)
    rng = np.random.default_rng(3)
    for _ in range(20):
        grid = rng.choice([1.0, 3.0, np.inf], size=(4, 4), p=[0.5, 0.2, 0.3])
        cost = grid.ravel().tolist()
        g.load(cost, (0.5, 0.5), grid if with_array else None)
        finite = [c for c in cost if c != np.inf]
        assert list(g.free) == [int(c != np.inf) for c in cost]
        assert g.min_cost == (min(finite) if finite else 1.0)
        assert g.uniform == all(c == g.min_cost for c in finite)
        for r in range(4):
            for c in range(4):
                assert check(S([c + 0.5, r + 0.5])) == (grid[r, c] != np.inf)
