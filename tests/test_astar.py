"""A*: optimal costs against a scipy Dijkstra oracle, no-path answers, purity, both search paths."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from planners.astar import AStarPlanner, DijkstraPlanner
from prism_plan.core.paths import validate_path
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL, TraversalCosts
from prism_plan.core.worlds import generate_world


def oracle_cost(tiles: np.ndarray, start, goal, costs: TraversalCosts) -> float:
    """Shortest entry-cost distance by scipy's Dijkstra on the directed 4-connected grid graph."""
    h, w = tiles.shape
    cost = costs.grid(tiles)
    rows, cols, data = [], [], []
    for r in range(h):
        for c in range(w):
            if tiles[r, c] == WALL:
                continue
            for r2, c2 in ((r - 1, c), (r + 1, c), (r, c + 1), (r, c - 1)):
                if 0 <= r2 < h and 0 <= c2 < w and tiles[r2, c2] != WALL:
                    rows.append(r * w + c)
                    cols.append(r2 * w + c2)
                    data.append(cost[r2, c2])
    graph = csr_matrix((data, (rows, cols)), shape=(h * w, h * w))
    return float(dijkstra(graph, indices=start[0] * w + start[1])[goal[0] * w + goal[1]])


def _worlds(size: int, count: int, seed: int, unknown_fraction: float = 0.0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        world = generate_world(size, float(rng.choice([0.0, 0.5, 1.0])), rng)
        tiles = world.tiles.copy()
        if unknown_fraction:
            hide = rng.random(tiles.shape) < unknown_fraction
            hide[world.start] = hide[world.goal] = False
            tiles[hide] = UNKNOWN
        yield tiles, world.start, world.goal


@pytest.mark.parametrize("size,count", [(10, 300), (16, 60), (32, 20)], ids=["10x10", "16x16", "32x32"])
@pytest.mark.parametrize("costs", [TraversalCosts(), TraversalCosts(slippery=5.0, unknown=2.0),
                                   TraversalCosts(slippery=2.5)], ids=["paper", "integer-5-2", "float-2.5"])
def test_cost_equals_dijkstra_oracle(size: int, count: int, costs: TraversalCosts) -> None:
    planner = AStarPlanner()
    slippery_seen = 0
    for tiles, start, goal in _worlds(size, count, seed=size):
        path = planner.plan(tiles, start, goal, costs)
        assert path is not None
        checked = validate_path(path, tiles, start, goal, costs)
        assert path.cost == pytest.approx(checked.cost)
        assert path.cost == pytest.approx(oracle_cost(tiles, start, goal, costs))
        slippery_seen += int((tiles == SLIPPERY).any())
    assert slippery_seen > count // 2  # the worlds really exercise slippery costs


@pytest.mark.parametrize("fraction", [0.3, 0.8], ids=["30pct-unknown", "80pct-unknown"])
def test_unknown_cells_are_passable_at_their_cost(fraction: float) -> None:
    planner, costs = AStarPlanner(), TraversalCosts(unknown=2.0)
    for tiles, start, goal in _worlds(10, 100, seed=7, unknown_fraction=fraction):
        path = planner.plan(tiles, start, goal, costs)
        assert path is not None
        assert path.cost == pytest.approx(oracle_cost(tiles, start, goal, costs))


def test_dijkstra_planner_matches_astar_costs() -> None:
    a, d = AStarPlanner(), DijkstraPlanner()
    for tiles, start, goal in _worlds(10, 100, seed=3):
        assert a.plan(tiles, start, goal).cost == d.plan(tiles, start, goal).cost


@pytest.mark.parametrize("size", [10, 40], ids=["small-fast-path", "large-float-path"])
def test_returns_none_when_goal_is_walled_off(size: int) -> None:
    tiles = np.zeros((size, size), dtype=np.int64)
    tiles[:, size // 2] = WALL
    tiles[0, size - 1] = GOAL
    assert AStarPlanner().plan(tiles, (0, 0), (0, size - 1)) is None
    assert DijkstraPlanner().plan(tiles, (0, 0), (0, size - 1)) is None


def test_returns_none_for_wall_start_or_goal() -> None:
    tiles = np.zeros((5, 5), dtype=np.int64)
    tiles[2, 2] = WALL
    assert AStarPlanner().plan(tiles, (2, 2), (0, 0)) is None
    assert AStarPlanner().plan(tiles, (0, 0), (2, 2)) is None


def test_start_equals_goal() -> None:
    tiles = np.zeros((4, 4), dtype=np.int64)
    path = AStarPlanner().plan(tiles, (1, 1), (1, 1))
    assert path.cells == [(1, 1)] and path.cost == 0.0


@pytest.mark.parametrize("dtype", [np.int64, np.int8, np.int32], ids=["int64", "int8", "int32"])
def test_never_writes_into_its_input(dtype) -> None:
    planner = AStarPlanner()
    for tiles, start, goal in _worlds(10, 30, seed=11, unknown_fraction=0.2):
        tiles = tiles.astype(dtype)
        before = tiles.copy()
        planner.plan(tiles, start, goal)
        np.testing.assert_array_equal(tiles, before)
        assert tiles.dtype == dtype


def test_non_contiguous_and_other_dtypes_give_the_same_cost() -> None:
    planner = AStarPlanner()
    for tiles, start, goal in _worlds(10, 30, seed=5):
        expected = planner.plan(tiles, start, goal).cost
        assert planner.plan(tiles.astype(np.int8), start, goal).cost == expected
        transposed = np.ascontiguousarray(tiles.T).T  # Fortran order: not C-contiguous
        assert planner.plan(transposed, start, goal).cost == expected


def test_rejects_unknown_tile_codes() -> None:
    tiles = np.zeros((5, 5), dtype=np.int64)
    tiles[1, 1] = 7
    with pytest.raises(ValueError, match="tiles must hold codes"):
        AStarPlanner().plan(tiles, (0, 0), (4, 4))


def test_slippery_detour_is_taken_when_cheaper() -> None:
    # Straight across costs 3 + 3 + 3 + 1 = 10 through three slippery cells; around costs 6.
    tiles = np.full((3, 5), EMPTY, dtype=np.int64)
    tiles[1, 1:4] = SLIPPERY
    tiles[1, 4] = GOAL
    path = AStarPlanner().plan(tiles, (1, 0), (1, 4))
    assert path.cost == 6.0
    assert all(tiles[c] != SLIPPERY for c in path.cells)
