"""The paper's reference A*: 4-connected grid, Manhattan heuristic, min-heap.

Walls are impassable, out-of-bounds cells are excluded, slippery cells cost 3.0
and every other cell 1.0 (Supplemental Materials, Planning Implementation).

The search runs on a flat, wall-padded copy of the cost grid so that the inner
loop needs no bounds checks: a 10x10 query costs a few microseconds.
"""

from __future__ import annotations

from functools import cache
from heapq import heappop, heappush
from math import inf

import numpy as np

from prism_plan.paths import Path
from prism_plan.tiles import DEFAULT_COSTS, Cell, TraversalCosts


@cache
def _layout(h: int, w: int) -> tuple[list[int], list[int], int]:
    """Row and column of every flat index of the (h+2)×(w+2) padded grid."""
    width = w + 2
    n = (h + 2) * width
    return [i // width - 1 for i in range(n)], [i % width - 1 for i in range(n)], width


@cache
def _cost_table(costs: TraversalCosts) -> np.ndarray:
    """Entry cost by tile code + 1 (unknown, empty, wall, slippery, goal)."""
    return np.array([costs.unknown, costs.empty, inf, costs.slippery, costs.goal])


class _PaddedGrid:
    """A reusable (h+2)×(w+2) tile buffer whose border is wall."""

    def __init__(self) -> None:
        self._buffers: dict[tuple[int, int], np.ndarray] = {}

    def costs(self, tiles: np.ndarray, costs: TraversalCosts) -> list[float]:
        buf = self._buffers.get(tiles.shape)
        if buf is None:
            buf = np.full((tiles.shape[0] + 2, tiles.shape[1] + 2), 2, dtype=np.int64)  # wall + 1
            self._buffers[tiles.shape] = buf
        buf[1:-1, 1:-1] = tiles
        buf[1:-1, 1:-1] += 1
        return _cost_table(costs)[buf].ravel().tolist()


def padded_costs(tiles: np.ndarray, costs: TraversalCosts) -> list[float]:
    """Flat entry-cost list of the grid with a one-cell wall border."""
    return _PaddedGrid().costs(np.asarray(tiles), costs)


def search(cost: list[float], width: int, rows: list[int], cols: list[int],
           start: int, goal: int, heuristic_weight: float = 1.0) -> tuple[list[int], float] | None:
    """A* over a flat padded cost list; returns (flat path, cost) or None.

    ``heuristic_weight`` 0 turns it into Dijkstra (used by tests as an oracle
    with the same tie-breaking structure).
    """
    gr, gc = rows[goal], cols[goal]
    g_score = [inf] * len(cost)
    g_score[start] = 0.0
    closed = bytearray(len(cost))
    came_from: dict[int, int] = {}
    # Entries are (f, h, cell): among equal f, the node nearer the goal (larger
    # g) comes first, which keeps open-grid searches from fanning out.
    frontier = [(0.0, 0.0, start)]
    offsets = (-width, width, 1, -1)  # N, S, E, W
    pop, push = heappop, heappush
    while frontier:
        _, _, u = pop(frontier)
        if u == goal:
            flat = [u]
            while u != start:
                u = came_from[u]
                flat.append(u)
            flat.reverse()
            return flat, g_score[goal]
        if closed[u]:
            continue
        closed[u] = 1
        gu = g_score[u]
        for off in offsets:
            v = u + off
            ng = gu + cost[v]
            if ng < g_score[v]:  # inf walls never pass this test
                g_score[v] = ng
                came_from[v] = u
                hv = heuristic_weight * (abs(rows[v] - gr) + abs(cols[v] - gc))
                push(frontier, (ng + hv, hv, v))
    return None


class AStarPlanner:
    """Reference A* (the paper's planner).  Pure: never writes into ``tiles``."""

    name = "astar"
    heuristic_weight = 1.0

    def __init__(self) -> None:
        self._grid = _PaddedGrid()

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
             costs: TraversalCosts | None = None) -> Path | None:
        tiles = np.asarray(tiles)
        h, w = tiles.shape
        rows, cols, width = _layout(h, w)
        cost = self._grid.costs(tiles, costs or DEFAULT_COSTS)
        s = (start[0] + 1) * width + start[1] + 1
        g = (goal[0] + 1) * width + goal[1] + 1
        if cost[g] == inf or cost[s] == inf:
            return None
        found = search(cost, width, rows, cols, s, g, self.heuristic_weight)
        if found is None:
            return None
        flat, total = found
        return Path(cells=[(rows[i], cols[i]) for i in flat], cost=total)


class DijkstraPlanner(AStarPlanner):
    """Uniform-cost search: A* with a null heuristic.  Same costs, same answers' cost."""

    name = "dijkstra"
    heuristic_weight = 0.0
