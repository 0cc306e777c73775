"""The paper's reference A*: 4-connected grid, Manhattan heuristic, min-heap; 8-connected on request.

Walls are impassable, out-of-bounds cells are excluded, slippery cells cost 3.0
and every other cell 1.0 (Supplemental Materials, Planning Implementation).
``AStarPlanner(connectivity=8)`` adds MovingAI's diagonal moves (√2 times the
entry cost, no corner cutting) with the octile heuristic; see
:mod:`prism_plan.core.connectivity`.

The search runs on a flat, wall-padded copy of the cost grid so that the inner
loop needs no bounds checks.  Small 4-connected maps with whole-number costs
(the paper's 10x10 worlds: every path cheaper than 255) take
:func:`search_small`, whose costs come from one ``bytes.translate`` and whose
frontier holds plain ints; other 4-connected maps of at most 400 cells take the
pure-Python :func:`search` (as before, so numba never loads for paper-sized
worlds); larger or 8-connected maps take the compiled kernels of
:mod:`planners.gridsearch`, whose paths equal :func:`search`'s (tested).  All of them expand
nodes in the same ``(f, h, cell)`` order and return optimal costs.

Every path validates its input the same way: a tile code outside -1..3 raises
``ValueError`` (:data:`BAD_CODES`), at every size.
"""

from __future__ import annotations

import sys
from functools import cache, lru_cache
from heapq import heappop, heappush
from math import inf
from typing import TYPE_CHECKING, Any

import numpy as np

from prism_plan.core.connectivity import SQRT2, check_connectivity
from prism_plan.core.paths import Path
from prism_plan.core.tiles import DEFAULT_COSTS, Cell, TraversalCosts

if TYPE_CHECKING:
    from planners import gridsearch

_LITTLE = sys.byteorder == "little"
BAD_CODES = "tiles must hold codes -1 (unknown), 0 (empty), 1 (wall), 2 (slippery) or 3 (goal)"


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


@cache
def _int_cost_table(costs: TraversalCosts) -> np.ndarray:
    """:func:`_cost_table` as int32 for the packed kernel (whole-number costs), walls -1."""
    return np.array([costs.unknown, costs.empty, -1, costs.slippery, costs.goal], np.int32)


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


def cells_of(flat: np.ndarray, width: int) -> list[Cell]:
    """The (row, col) cells of flat indices of a padded grid ``width`` wide.

    Computed, not looked up in :func:`_layout`'s lists, which the compiled paths would otherwise
    build for every large map shape (two lists of 264,196 entries at 512x512).
    """
    rows, cols = np.divmod(flat, width)
    return list(zip((rows - 1).tolist(), (cols - 1).tolist()))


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
        np.add(tiles, 1, out=inner, dtype=np.int64)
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


_WARM: list[bool] = []


@cache
def kernels():
    """The compiled kernels (:mod:`planners.gridsearch`), imported on first use: numba loads only
    when a map needs them, not for the paper's 10x10 worlds."""
    from planners import gridsearch

    return gridsearch


@cache
def packed_kernel():
    """:mod:`planners.gridpacked` (the packed-key kernel), imported on first use like :func:`kernels`."""
    from planners import gridpacked

    return gridpacked


def warm_up() -> None:
    """Compile (or load from numba's cache) every A* kernel now, so no timed call pays for it.

    Once per process.  A cold numba cache costs seconds here, more than the
    harness's planner time limit, so a timed first call must never be the one
    that compiles.
    """
    if _WARM:
        return
    _WARM.append(True)
    for connectivity in (4, 8):
        for writeable in (True, False):  # the harness hands planners read-only maps: their own signature
            tiles = np.zeros((21, 21), dtype=np.int64)
            tiles.flags.writeable = writeable
            AStarPlanner(connectivity).plan(tiles, (0, 0), (20, 20))
            AStarPlanner(connectivity).plan(tiles, (0, 0), (20, 20), TraversalCosts(slippery=2.5))


def needs_kernels(config: Any) -> bool:
    """Whether a run's maps may take the compiled kernels: 8-connected, larger than 400 cells, or
    not the paper's generator (map files and other sources have their own sizes)."""
    world = getattr(config, "world", None)
    return (getattr(world, "connectivity", 4) != 4 or getattr(world, "size", 10) ** 2 > 400
            or getattr(world, "source", "generated") != "generated")


def warm_for(config: Any) -> None:
    """:func:`warm_up` when the run's maps need the kernels (the paper's 10x10 runs never load numba)."""
    if needs_kernels(config):
        warm_up()


@lru_cache(maxsize=256)
def _packed_bits(costs: TraversalCosts, h: int, w: int) -> tuple[int, int] | None:
    """(vbits, hbits) of :func:`planners.gridpacked.astar_packed`'s key, or None when it cannot be used.

    Needs whole-number, non-negative entry costs, every f of the padded grid (at most
    every cell's cost plus the largest heuristic) below ``2 ** (63 - vbits - hbits)``
    and every g below ``2 ** 31`` (the kernel keeps g in 32 bits of a cell's state).
    """
    values = (costs.unknown, costs.empty, costs.slippery, costs.goal)
    if any(float(v) != int(v) for v in values):
        return None
    n = (h + 2) * (w + 2)
    vbits, hbits = n.bit_length(), (h + w + 4).bit_length()
    worst = int(max(values)) * n + h + w + 4
    if min(values) < 0 or worst.bit_length() > min(62 - vbits - hbits, 31):  # every g in 31 bits too
        return None
    return vbits, hbits


@cache
def _moves(width: int, connectivity: int, diagonal_length: float) -> tuple[np.ndarray, ...]:
    offsets, drs, dcs, lengths, side_a, side_b = kernels().move_tables(width, connectivity)
    lengths[side_a != 0] = diagonal_length
    return offsets, drs, dcs, lengths, side_a, side_b


class AStarPlanner:
    """Reference A* (the paper's planner).  Pure: never writes into ``tiles``.

    ``connectivity`` 4 (the paper's, default) or 8 (MovingAI's rules, octile
    heuristic).  Paths from the compiled kernel carry ``info["expansions"]``.
    """

    name = "astar"
    #: The ``connectivity`` values the constructor accepts (``bench --connectivity`` reads it).
    connectivities = (4, 8)
    heuristic_weight = 1.0
    #: Other libraries' 8-connected rules, for like-for-like benchmarks only (MovingAI's: √2, no cutting).
    _diagonal_length = SQRT2
    _corner_cutting = False

    def __init__(self, connectivity: int = 4) -> None:
        self.connectivity = check_connectivity(connectivity)
        self._workspaces: dict[tuple[int, int], gridsearch.Workspace] = {}

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
             costs: TraversalCosts | None = None) -> Path | None:
        tiles = np.asarray(tiles)
        h, w = tiles.shape
        costs = costs or DEFAULT_COSTS
        # Only small maps can have every path cheaper than 255; skip the attempt on larger ones.
        small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400
        table = _byte_table(costs) if small else None
        if table is not None:
            if tiles.dtype == np.int64 and tiles.flags.c_contiguous and _LITTLE:
                raw = tiles.tobytes()
                low = raw[::8]  # the low byte of each code: -1 -> 0xff
                # A code is its sign-extended low byte (else e.g. 256 would read as 0).
                if np.frombuffer(low, np.int8).astype(np.int64).tobytes() != raw:
                    raise ValueError(BAD_CODES)
            else:
                low = np.ascontiguousarray(tiles, dtype=np.int8).tobytes()
                if tiles.dtype != np.int8 and (tiles.min() < -1 or tiles.max() > 3):
                    raise ValueError(BAD_CODES)
            packed = low.translate(table)
            walls = packed.count(_BYTE_WALL)
            if 0 in packed:
                raise ValueError(BAD_CODES)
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
        if self.connectivity == 4 and h * w <= 400:
            return self._python(tiles, start, goal, costs)  # paper-sized: numba never loads
        return self._compiled(tiles, start, goal, costs)

    def _python(self, tiles: np.ndarray, start: Cell, goal: Cell, costs: TraversalCosts) -> Path | None:
        """The reference :func:`search` (small 4-connected maps the byte path cannot take)."""
        if tiles.min() < -1 or tiles.max() > 3:
            raise ValueError(BAD_CODES)
        h, w = tiles.shape
        rows, cols, width = _layout(h, w)
        cost = padded_costs(tiles, costs)
        s = (start[0] + 1) * width + start[1] + 1
        g = (goal[0] + 1) * width + goal[1] + 1
        if cost[g] == inf or cost[s] == inf:
            return None
        found = search(cost, width, rows, cols, s, g, self.heuristic_weight)
        if found is None:
            return None
        flat, total = found
        return Path(cells=[(rows[i], cols[i]) for i in flat], cost=float(total))

    @classmethod
    def from_context(cls, context: Any) -> AStarPlanner:
        """Built for a run: ``world.connectivity`` when the configuration has one; kernels warmed when
        the run's maps may need them (:func:`needs_kernels`), before any timed call."""
        planner = cls(getattr(getattr(context.config, "world", None), "connectivity", 4))
        warm_for(context.config)
        return planner

    def warm_up(self) -> None:
        """Load the compiled kernels now (else the first large or 8-connected query pays for it)."""
        warm_up()

    def _compiled(self, tiles: np.ndarray, start: Cell, goal: Cell, costs: TraversalCosts) -> Path | None:
        gridsearch = kernels()
        h, w = tiles.shape
        width = w + 2
        ws = self._workspaces.get((h, w))
        if ws is None:
            ws = self._workspaces[(h, w)] = gridsearch.Workspace((h + 2) * width)
        cost = ws.cost
        if tiles.dtype != np.int64:
            tiles = tiles.astype(np.int64)  # values kept: an out-of-range code stays out of range
        s = (start[0] + 1) * width + start[1] + 1
        g = (goal[0] + 1) * width + goal[1] + 1
        unit = self.connectivity == 4 or self._diagonal_length == 1.0
        bits = _packed_bits(costs, h, w) if unit and self.heuristic_weight in (0.0, 1.0) else None
        if bits is not None:
            icost = ws.icost
            if not gridsearch.fill_costs(tiles, _int_cost_table(costs), icost):
                raise ValueError(BAD_CODES)
            if icost[g] < 0 or icost[s] < 0:
                return None
            flat, total, expansions, ws.keys = packed_kernel().astar_packed(
                icost, width, s, g, self.connectivity == 8, self._corner_cutting, self.connectivity == 4,
                self.heuristic_weight, *bits, ws.state, ws.came, ws.keys, ws.next_stamp())
        else:
            if not gridsearch.fill_costs(tiles, _cost_table(costs), cost):
                raise ValueError(BAD_CODES)
            if cost[g] == inf or cost[s] == inf:
                return None
            if self.connectivity == 4:
                kind = gridsearch.MANHATTAN
            else:
                kind = gridsearch.OCTILE if self._diagonal_length == SQRT2 else gridsearch.CHEBYSHEV
            moves = _moves(width, self.connectivity, self._diagonal_length)
            flat, total, expansions, ws.heap = gridsearch.astar(
                cost, width, s, g, *moves, self._corner_cutting, kind, self.heuristic_weight,
                ws.g, ws.came, ws.mark, ws.heap, ws.next_stamp())
        if not len(flat):
            return None
        return Path(cells=cells_of(flat, width), cost=float(total),
                    info={"expansions": int(expansions)})


class DijkstraPlanner(AStarPlanner):
    """Uniform-cost search: A* with a null heuristic.  Same costs, same answers' cost."""

    name = "dijkstra"
    heuristic_weight = 0.0
