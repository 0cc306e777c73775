"""A* on maps that are not square and too large for the small-map search, against a plain Dijkstra."""

from __future__ import annotations

import heapq

import numpy as np
import pytest

from planners.astar import AStarPlanner, _layout, padded_costs, search
from prism_plan.core.tiles import EMPTY, GOAL, WALL, TraversalCosts


def _dijkstra(tiles: np.ndarray, start, goal, costs: TraversalCosts) -> float | None:
    entry = costs.grid(tiles)
    h, w = tiles.shape
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if (r, c) == goal:
            return d
        if d > best[(r, c)]:
            continue
        for nr, nc in ((r - 1, c), (r + 1, c), (r, c + 1), (r, c - 1)):
            if 0 <= nr < h and 0 <= nc < w and tiles[nr, nc] != WALL:
                nd = d + entry[nr, nc]
                if nd < best.get((nr, nc), np.inf):
                    best[(nr, nc)] = nd
                    heapq.heappush(heap, (nd, (nr, nc)))
    return None


def _padded_reference(tiles, start, goal, costs):
    """The pure-Python reference search on the padded grid (the kernels' specification)."""
    h, w = tiles.shape
    rows, cols, width = _layout(h, w)
    found = search(padded_costs(tiles, costs), width, rows, cols, (start[0] + 1) * width + start[1] + 1,
                   (goal[0] + 1) * width + goal[1] + 1)
    return None if found is None else found[1]


@pytest.mark.parametrize("shape", [(12, 45), (45, 12), (21, 20), (21, 21)],
                         ids=["wide", "tall", "almost-square", "21x21"])
def test_non_square_maps_get_optimal_costs(shape):
    rng = np.random.default_rng(shape[0] * 100 + shape[1])
    planner, costs, found = AStarPlanner(), TraversalCosts(), 0
    for _ in range(15):
        tiles = rng.choice([EMPTY, WALL, 2], size=shape, p=[0.6, 0.28, 0.12]).astype(np.int64)
        start = (0, 0)
        goal = (shape[0] - 1, shape[1] - 1)
        tiles[start], tiles[goal] = EMPTY, GOAL
        path = planner.plan(tiles, start, goal, costs)
        expected = _dijkstra(tiles, start, goal, costs)
        assert (path is None) == (expected is None)
        if path is not None:
            assert path.cost == pytest.approx(expected) and path.cells[0] == start and path.cells[-1] == goal
            assert _padded_reference(tiles, start, goal, costs) == pytest.approx(expected)
            found += 1
    assert found >= 3
