"""The paper's reference A*: 4-connected grid, Manhattan heuristic, min-heap.

Walls are impassable, out-of-bounds cells are excluded, slippery cells cost 3.0
and every other cell 1.0 (Supplemental Materials, Planning Implementation).

The search runs on a flat, wall-padded copy of the cost grid so that the inner
loop needs no bounds checks.  Small maps with whole-number costs (the paper's
10x10 worlds: every path cheaper than 255) take :func:`search_small`, whose
costs come from one ``bytes.translate`` and whose frontier holds plain ints;
everything else takes the float :func:`search`.  Both expand nodes in the same
order and return optimal costs.
"""

from __future__ import annotations

import sys
from functools import cache, lru_cache
from heapq import heappop, heappush
from math import inf

import numpy as np

from prism_plan.paths import Path
from prism_plan.tiles import DEFAULT_COSTS, Cell, TraversalCosts

_LITTLE = sys.byteorder == "little"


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


#: Largest cost sum the byte fast path handles: walls are 255, so every real path must cost less.
_BYTE_WALL = 255


@cache
def _byte_table(costs: TraversalCosts) -> bytes | None:
    """``bytes.translate`` table from a tile code's low byte to its integer entry cost.

    None when a cost is not a whole number below 255 (then the float search runs).
    Codes other than -1..3 map to 0, which :meth:`AStarPlanner.plan` rejects.
    """
    values = (costs.unknown, costs.empty, costs.slippery, costs.goal)
    if any(float(v) != int(v) or v >= _BYTE_WALL for v in values):
        return None
    table = bytearray(256)
    table[0xFF] = int(costs.unknown)   # -1 as a two's-complement byte
    table[0] = int(costs.empty)
    table[1] = _BYTE_WALL
    table[2] = int(costs.slippery)
    table[3] = int(costs.goal)
    return bytes(table)


@cache
def _neighbours(h: int, w: int) -> tuple[tuple[tuple[int, ...], ...], list[int], list[int]]:
    """In-bounds 4-neighbours (N, S, E, W) of every flat index of an h×w grid, rows, cols."""
    nbrs = []
    for i in range(h * w):
        r, c = divmod(i, w)
        nbrs.append(tuple(r2 * w + c2 for r2, c2 in ((r - 1, c), (r + 1, c), (r, c + 1), (r, c - 1))
                          if 0 <= r2 < h and 0 <= c2 < w))
    return tuple(nbrs), [i // w for i in range(h * w)], [i % w for i in range(h * w)]


@lru_cache(maxsize=512)
def _manhattan(h: int, w: int, goal: int) -> list[int]:
    """Manhattan distance of every flat index to ``goal`` (the heuristic, as a table)."""
    gr, gc = divmod(goal, w)
    return [abs(i // w - gr) + abs(i % w - gc) for i in range(h * w)]


def search_small(cost: list[int], nbrs: tuple[tuple[int, ...], ...], htab: list[int],
                 start: int, goal: int) -> tuple[list[int], int] | None:
    """:func:`search` for small integer costs, walls 255, every path cheaper than 255.

    Same expansion order as :func:`search` ((f, h, cell), smallest first), but
    each frontier entry is one int ``f << s1 | h << s2 | cell`` (no tuple per
    push, integer comparisons in the heap), the heuristic is a table, and walls
    need no test: a path into a wall would cost >= 255, the initial g of every cell.
    """
    n = len(cost)
    vbits = n.bit_length()
    s1 = vbits + 9  # h < 512 on any grid this path accepts
    mask = (1 << vbits) - 1
    g_score = [_BYTE_WALL] * n
    g_score[start] = 0
    came_from = [0] * n
    closed = bytearray(n)
    h0 = htab[start]
    frontier = [(h0 << s1) | (h0 << vbits) | start]
    pop, push = heappop, heappush
    while frontier:
        u = pop(frontier) & mask
        if u == goal:
            return _walk_back(came_from, start, goal), g_score[goal]
        if closed[u]:
            continue
        closed[u] = 1
        gu = g_score[u]
        for v in nbrs[u]:
            ng = gu + cost[v]
            if ng < g_score[v]:
                g_score[v] = ng
                came_from[v] = u
                hv = htab[v]
                push(frontier, ((ng + hv) << s1) | (hv << vbits) | v)
    return None


class _PaddedGrid:
    """A reusable (h+2)×(w+2) tile-code buffer (code + 1) whose border is wall."""

    def __init__(self) -> None:
        self._buffers: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def codes(self, tiles: np.ndarray) -> np.ndarray:
        """The flat padded buffer of ``tiles + 1`` (shared: valid until the next call)."""
        entry = self._buffers.get(tiles.shape)
        if entry is None:
            buf = np.full((tiles.shape[0] + 2, tiles.shape[1] + 2), 2, dtype=np.int64)  # wall + 1
            entry = (buf, buf[1:-1, 1:-1], buf.ravel())
            self._buffers[tiles.shape] = entry
        _, inner, flat = entry
        np.add(tiles, 1, out=inner)
        return flat

    def costs(self, tiles: np.ndarray, costs: TraversalCosts) -> list[float]:
        return _cost_table(costs).take(self.codes(tiles)).tolist()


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
    came_from = [0] * len(cost)
    # Entries are (f, h, cell): among equal f, the node nearer the goal (larger
    # g) comes first, which keeps open-grid searches from fanning out.
    frontier = [(0.0, 0.0, start)]
    offsets = (-width, width, 1, -1)  # N, S, E, W
    pop, push = heappop, heappush
    while frontier:
        _, _, u = pop(frontier)
        if u == goal:
            return _walk_back(came_from, start, goal), g_score[goal]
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


def _walk_back(came_from: list[int], start: int, goal: int) -> list[int]:
    flat = [goal]
    u = goal
    while u != start:
        u = came_from[u]
        flat.append(u)
    flat.reverse()
    return flat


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
        costs = costs or DEFAULT_COSTS
        # Only small maps can have every path cheaper than 255; skip the attempt on larger ones.
        table = _byte_table(costs) if self.heuristic_weight == 1.0 and h * w <= 400 else None
        if table is not None:
            if tiles.dtype == np.int64 and tiles.flags.c_contiguous and _LITTLE:
                low = tiles.tobytes()[::8]  # the low byte of each code: -1 -> 0xff
            else:
                low = np.ascontiguousarray(tiles, dtype=np.int8).tobytes()
            packed = low.translate(table)
            walls = packed.count(_BYTE_WALL)
            if 0 in packed:
                raise ValueError("tiles must hold codes -1 (unknown), 0 (empty), 1 (wall), "
                                 "2 (slippery) or 3 (goal)")
            cost = list(packed)
            if sum(cost) - _BYTE_WALL * walls < _BYTE_WALL:  # every simple path costs < 255
                s, g = start[0] * w + start[1], goal[0] * w + goal[1]
                if cost[s] == _BYTE_WALL or cost[g] == _BYTE_WALL:
                    return None
                nbrs, rows, cols = _neighbours(h, w)
                found = search_small(cost, nbrs, _manhattan(h, w, g), s, g)
                if found is None:
                    return None
                flat, total = found
                return Path(cells=[(rows[i], cols[i]) for i in flat], cost=float(total))
        rows, cols, width = _layout(h, w)
        cost = self._grid.costs(tiles, costs)
        s = (start[0] + 1) * width + start[1] + 1
        g = (goal[0] + 1) * width + goal[1] + 1
        if cost[g] == inf or cost[s] == inf:
            return None
        found = search(cost, width, rows, cols, s, g, self.heuristic_weight)
        if found is None:
            return None
        flat, total = found
        return Path(cells=[(rows[i], cols[i]) for i in flat], cost=float(total))


class DijkstraPlanner(AStarPlanner):
    """Uniform-cost search: A* with a null heuristic.  Same costs, same answers' cost."""

    name = "dijkstra"
    heuristic_weight = 0.0
