"""Compiled (numba) grid-search kernels shared by A* and D* Lite: a binary heap and A* itself.

Everything works on a flat, wall-padded grid: the map's tile codes plus one
(``code + 1``, so 0 unknown, 1 empty, 2 wall, 3 slippery, 4 goal) in a
``(h + 2) × (w + 2)`` buffer whose border is wall, so no move needs a bounds
check.  A move ``k`` is a flat offset ``offsets[k]`` with length ``lengths[k]``
(1 or √2); a diagonal also names the two orthogonal cells it passes
(``side_a[k]``, ``side_b[k]``), which must be passable unless corners may be
cut (only to mirror other libraries' rules in benchmarks).

The heap orders entries by ``(f, h, cell)`` exactly like the Python reference
:func:`planners.astar.search`, so both expand the same nodes in the same order
and return the same path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

INF = math.inf
#: Heuristic kinds: Manhattan, octile, Chebyshev (the last only for benchmarks).
MANHATTAN, OCTILE, CHEBYSHEV = 0, 1, 2
_OCTILE_MINOR = math.sqrt(2.0) - 1.0


@njit(cache=True, inline="always")
def _less(heap, i: int, f: float, h: float, v: float) -> bool:
    """Entry ``i`` of ``heap`` orders before (f, h, v)."""
    fi = heap[3 * i]
    if fi != f:
        return fi < f
    hi = heap[3 * i + 1]
    if hi != h:
        return hi < h
    return heap[3 * i + 2] < v


@njit(cache=True, inline="always")
def heap_push(heap, size, f, h, v):
    """Push (f, h, v) onto a 4-ary min-heap stored as consecutive triples; returns (heap, size) (it may grow)."""
    if 3 * size == heap.shape[0]:
        grown = np.empty(2 * heap.shape[0])
        grown[: heap.shape[0]] = heap
        heap = grown
    i = size
    fv = float(v)
    while i > 0:
        parent = (i - 1) >> 2
        if _less(heap, parent, f, h, fv):
            break
        heap[3 * i], heap[3 * i + 1], heap[3 * i + 2] = heap[3 * parent], heap[3 * parent + 1], heap[3 * parent + 2]
        i = parent
    heap[3 * i], heap[3 * i + 1], heap[3 * i + 2] = f, h, fv
    return heap, size + 1


@njit(cache=True, inline="always")
def heap_pop(heap, size):
    """Remove the smallest entry; returns (f, h, v, new size).  ``size`` must be > 0."""
    f0, h0, v0 = heap[0], heap[1], int(heap[2])
    size -= 1
    if size > 0:
        f, h, v = heap[3 * size], heap[3 * size + 1], heap[3 * size + 2]
        i = 0
        while True:
            first = 4 * i + 1
            if first >= size:
                break
            child = first
            last = min(first + 4, size)
            for other in range(first + 1, last):
                if _less(heap, other, heap[3 * child], heap[3 * child + 1], heap[3 * child + 2]):
                    child = other
            if not _less(heap, child, f, h, v):
                break
            heap[3 * i], heap[3 * i + 1], heap[3 * i + 2] = heap[3 * child], heap[3 * child + 1], heap[3 * child + 2]
            i = child
        heap[3 * i], heap[3 * i + 1], heap[3 * i + 2] = f, h, v
    return f0, h0, v0, size


@njit(cache=True, inline="always")
def distance(dr: int, dc: int, kind: int, weight: float) -> float:
    """The heuristic for a row/column offset (absolute values)."""
    if kind == MANHATTAN:
        return weight * (dr + dc)
    big, small = (dr, dc) if dr >= dc else (dc, dr)
    if kind == OCTILE:
        return weight * (big + _OCTILE_MINOR * small)
    return weight * big


@njit(cache=True)
def fill_costs(tiles, table, cost):
    """Write the entry cost of every tile (``table[code + 1]``) into the inner cells of the padded ``cost``.

    The border of ``cost`` must already be infinite (or, for the int32 buffers of
    :func:`planners.gridpacked.astar_packed`, -1 as the walls).  Returns False
    (and stops) at a code outside -1..3.
    """
    h, w = tiles.shape
    width = w + 2
    for r in range(h):
        base = (r + 1) * width + 1
        for c in range(w):
            code = tiles[r, c] + 1
            if code < 0 or code > 4:
                return False
            cost[base + c] = table[code]
    return True


class Workspace:
    """Per-shape search buffers reused across calls (no per-call allocation or reset).

    ``mark[v]`` tells what ``g[v]`` means for the current search ``stamp``: below
    ``2 * stamp`` stale (g is infinite), ``2 * stamp`` reached, ``2 * stamp + 1`` closed.
    """

    def __init__(self, n: int) -> None:
        self.cost = np.full(n, INF)
        self.g = np.empty(n)
        self.came = np.empty(n, np.int32)
        self.mark = np.zeros(n, np.int32)
        self.heap = np.empty(3 * 1024)
        self.keys = np.empty(1024, np.int64)
        #: :func:`planners.gridpacked.astar_packed`'s buffers: int32 entry costs (walls and border -1), ``mark << 32 | g``.
        self.icost = np.full(n, -1, np.int32)
        self.state = np.zeros(n, np.int64)
        self.stamp = 0

    def next_stamp(self) -> int:
        if self.stamp >= 2**30 - 1:  # 2 * stamp + 1 must fit int32
            self.mark[:] = 0
            self.state[:] = 0
            self.stamp = 0
        self.stamp += 1
        return self.stamp


@njit(cache=True)
def astar(cost, width, start, goal, offsets, drs, dcs, lengths, side_a, side_b, corner_cut, kind, weight,
          g, came, mark, heap, stamp):
    """A* over padded entry costs; returns (flat path start..goal, cost, expansions, heap).

    An empty path means no path.  A move ``u -> v = u + offsets[k]`` (row and
    column change ``drs[k]``, ``dcs[k]``) costs ``cost[v] * lengths[k]``; a
    diagonal (``side_a[k] != 0``) needs ``cost[u + side_a[k]]`` and
    ``cost[u + side_b[k]]`` finite unless ``corner_cut``.  ``g``, ``came``,
    ``mark`` and ``heap`` are a :class:`Workspace`'s buffers for ``stamp``.
    """
    reached = 2 * stamp
    done = reached + 1
    gr = goal // width
    gc = goal - gr * width
    g[start] = 0.0
    mark[start] = reached
    sr = start // width
    h0 = distance(abs(sr - gr), abs(start - sr * width - gc), kind, weight)
    heap, size = heap_push(heap, 0, h0, h0, start)
    moves = offsets.shape[0]
    expansions = 0
    while size > 0:
        _, _, u, size = heap_pop(heap, size)
        if u == goal:
            return walk_back(came, start, goal), g[goal], expansions, heap
        if mark[u] == done:
            continue
        mark[u] = done
        expansions += 1
        gu = g[u]
        ur = u // width
        uc = u - ur * width
        for k in range(moves):
            v = u + offsets[k]
            cv = cost[v]
            if cv == INF:
                continue
            if side_a[k] != 0 and not corner_cut and (cost[u + side_a[k]] == INF or cost[u + side_b[k]] == INF):
                continue
            ng = gu + cv * lengths[k]
            if mark[v] < reached:
                mark[v] = reached
            elif ng >= g[v]:
                continue
            g[v] = ng
            came[v] = u
            hv = distance(abs(ur + drs[k] - gr), abs(uc + dcs[k] - gc), kind, weight)
            heap, size = heap_push(heap, size, ng + hv, hv, v)
    return np.empty(0, np.int64), INF, expansions, heap


@njit(cache=True)
def walk_back(came, start, goal):
    """The flat path start..goal by following ``came`` back from ``goal``."""
    count = 1
    x = goal
    while x != start:
        x = came[x]
        count += 1
    path = np.empty(count, np.int64)
    path[count - 1] = goal
    x = goal
    for i in range(count - 2, -1, -1):
        x = came[x]
        path[i] = x
    return path


def move_tables(width: int, connectivity: int):
    """(offsets, drs, dcs, lengths, side_a, side_b) arrays of the moves of :data:`MOVES` on a padded grid."""
    from prism_plan.core.connectivity import MOVES, step_length

    moves = MOVES[connectivity]
    offsets = np.array([dr * width + dc for dr, dc in moves], np.int64)
    lengths = np.array([step_length(dr, dc) for dr, dc in moves])
    side_a = np.array([dr * width if dr and dc else 0 for dr, dc in moves], np.int64)
    side_b = np.array([dc if dr and dc else 0 for dr, dc in moves], np.int64)
    drs = np.array([dr for dr, _ in moves], np.int64)
    dcs = np.array([dc for _, dc in moves], np.int64)
    return offsets, drs, dcs, lengths, side_a, side_b
