"""D* Lite (Koenig & Likhachev, 2002): incremental replanning within an episode.

The planner searches backward from the goal and keeps its search (g, rhs and
the priority queue) from one call to the next.  Each call it compares the
overlaid map with the previous call's (only inside the block the harness's change
hint names, ``changed=``, when it gives one: see :mod:`prism_plan.changes`),
applies the changed cells' entry costs and repairs only the vertices whose
outgoing moves changed (a changed cell and its neighbours), then runs
``ComputeShortestPath`` (the paper's Figure 3 with the key modifier ``km`` for
the moving start, its predecessor updates as in the optimised Figure 4).  A
repairing call is one compiled call (:func:`_advance`).  Unknown cells
are planned through at their entry cost (the freespace assumption; the paper's
A* does the same).  The path returned follows, from the start, the move that
minimises ``c(s, s') + g(s')``, which the paper shows is a shortest path.

The kernels are compiled with bounds checks: compiled code cannot be
interrupted by the harness, and an index error must raise, not corrupt memory.
(A rebuild after many changed cells once repaired from an unfilled change list
and crashed the process on the GAN's hypotheses; fixed, with a test.)  Should a
kernel still raise IndexError, :meth:`DStarLitePlanner.plan` starts the search
over from scratch once (``Path.info["recovered"]``).

Moves, costs and heuristics are A*'s (:mod:`prism_plan.maps.connectivity`):
4-connected (the default) or 8-connected with MovingAI's rules, Manhattan or
octile heuristic, so its path costs equal :class:`planners.astar.AStarPlanner`'s.

Exact keys.  Internally every move weight and heuristic value is rounded to a
multiple of 2**-30, so g, rhs, the keys and the key modifier are sums of such
multiples and exact (up to 2**23 of cost), and keys that are equal in exact
arithmetic compare equal.  With plain floats, a vertex whose key tied the
start's but rounded a few ulps above it kept a stale g that the path extraction
then followed (seen on a 512x512 map).  The rounding moves a diagonal's weight
by at most 2**-31; with whole-number entry costs no two paths of fewer than
about 10**5 moves differ by so little, so the path found is optimal for the
unrounded costs too, and its cost is reported unrounded.

State is per episode: the harness calls :meth:`DStarLitePlanner.for_episode`
at each episode start and uses the fresh instance it returns.  The planner also
starts over by itself when the search could not be repaired as assumed: a new
goal, a different map shape or costs, a start that jumped more than one move,
or more than :attr:`DStarLitePlanner.rebuild_fraction` of the cells changed at
once (then a fresh search is cheaper than the repair; the answer is the same).

``Path.info`` carries ``expansions`` (vertices expanded in this call),
``episode_expansions`` (since the last start-over), ``changed_cells`` and
``rebuilt`` (whether this call started over).
"""

from __future__ import annotations

from math import inf
from typing import Any

import numpy as np
from numba import njit

from planners import gridsearch
from planners.astar import BAD_CODES, _cost_table, _moves, cells_of
from planners.gridsearch import INF, MANHATTAN, heap_pop, heap_push
from prism_plan.maps.connectivity import SQRT2, check_connectivity
from prism_plan.paths import Path
from prism_plan.tiles import DEFAULT_COSTS, Cell, TraversalCosts

#: Every move weight and heuristic value is rounded to a multiple of 2**-30 (see the module doc).
_GRID = 2.0**30
_DIAGONAL_Q = float(np.floor(SQRT2 * _GRID + 0.5) / _GRID)


@njit(cache=True, inline="always")
def _q(x):
    """``x`` rounded to the nearest multiple of 2**-30 (monotone, so consistency survives)."""
    return np.floor(x * _GRID + 0.5) / _GRID


@njit(cache=True, inline="always")
def _h(a, b, width, kind):
    """Manhattan (4) or octile (8) distance with the rounded diagonal: exact, consistent."""
    ar = a // width
    br = b // width
    dr = abs(ar - br)
    dc = abs((a - ar * width) - (b - br * width))
    if kind == MANHATTAN:
        return float(dr + dc)
    big, small = (dr, dc) if dr >= dc else (dc, dr)
    return (big - small) + small * _DIAGONAL_Q


@njit(cache=True, inline="always")
def _key_less(a1, a2, b1, b2):
    return a1 < b1 or (a1 == b1 and a2 < b2)


@njit(cache=True, boundscheck=True)
def _update_vertex(u, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                   offsets, lengths, side_a, side_b):
    """The paper's UpdateVertex: recompute rhs(u) from u's successors, (re)queue u if inconsistent."""
    if u != goal:
        best = INF
        if cost[u] != INF:  # a wall (or the border) has no moves out
            for k in range(offsets.shape[0]):
                v = u + offsets[k]
                cv = cost[v]
                if cv == INF:
                    continue
                if side_a[k] != 0 and (cost[u + side_a[k]] == INF or cost[u + side_b[k]] == INF):
                    continue
                x = _q(cv * lengths[k]) + g[v]
                best = min(best, x)
        rhs[u] = best
    return _queue(u, start, km, width, kind, g, rhs, k1, k2, inopen, heap, meta)


@njit(cache=True, boundscheck=True, inline="always")
def _queue(u, start, km, width, kind, g, rhs, k1, k2, inopen, heap, meta):
    """UpdateVertex's second half: (re)queue ``u`` with its key if inconsistent, else drop it."""
    if g[u] != rhs[u]:
        m = min(g[u], rhs[u])
        key1 = m + _h(start, u, width, kind) + km
        if inopen[u] and k1[u] == key1 and k2[u] == m:
            return heap  # already queued with this key
        k1[u] = key1
        k2[u] = m
        inopen[u] = True
        heap, meta[0] = heap_push(heap, meta[0], key1, m, u)
    else:
        inopen[u] = False
    return heap


@njit(cache=True, boundscheck=True)
def _compute(goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
             offsets, lengths, side_a, side_b):
    """ComputeShortestPath; counts expansions in ``meta[1]``.  Returns the heap.

    A safety cap on the loop (64 iterations per cell): compiled code cannot be
    interrupted by the harness's time limit, so a search that does not converge
    sets ``meta[2]`` and returns instead of hanging the run.
    """
    moves = offsets.shape[0]
    cap = 64 * cost.shape[0] + 10_000
    iterations = 0
    while True:
        iterations += 1
        if iterations > cap:
            meta[2] = 1
            break
        # Drop stale entries (lazy deletion) so the top is u's current key.
        while meta[0] > 0:
            u = int(heap[2])
            if inopen[u] and heap[0] == k1[u] and heap[1] == k2[u]:
                break
            _, _, _, meta[0] = heap_pop(heap, meta[0])
        ms = min(g[start], rhs[start])
        s1 = ms + km  # h(start, start) = 0
        if meta[0] == 0:
            break
        top1, top2 = heap[0], heap[1]
        if not (_key_less(top1, top2, s1, ms) or rhs[start] != g[start]):
            break
        _, _, u, meta[0] = heap_pop(heap, meta[0])
        inopen[u] = False
        m = min(g[u], rhs[u])
        new1 = m + _h(start, u, width, kind) + km
        if _key_less(top1, top2, new1, m):
            k1[u] = new1
            k2[u] = m
            inopen[u] = True
            heap, meta[0] = heap_push(heap, meta[0], new1, m, u)
            continue
        meta[1] += 1
        # The paper's optimised version (Figure 4): a predecessor's rhs changes only through u.
        # rhs(p) = min over p's moves of c + g, and only g(u) changed: when g(u) falls, rhs(p) is the
        # smaller of the two; when it rises, only a p whose rhs came through u is recomputed.  Keys,
        # g and rhs are exact (the 2**-30 grid), so the test below is exact.
        cu = cost[u]
        if g[u] > rhs[u]:
            g[u] = rhs[u]
            gu = g[u]
            if cu == INF:
                continue  # nothing moves into a wall (the goal alone can be one, and then there is no path)
            for k in range(moves):  # predecessors: every neighbour that may move into u
                p = u - offsets[k]
                if p == goal or cost[p] == INF:
                    continue  # the goal's rhs is 0; a wall or the border has no moves out (rhs stays inf)
                if side_a[k] != 0 and (cost[p + side_a[k]] == INF or cost[p + side_b[k]] == INF):
                    continue
                x = _q(cu * lengths[k]) + gu
                if x < rhs[p]:
                    rhs[p] = x
                    heap = _queue(p, start, km, width, kind, g, rhs, k1, k2, inopen, heap, meta)
        else:
            old = g[u]
            g[u] = INF
            heap = _queue(u, start, km, width, kind, g, rhs, k1, k2, inopen, heap, meta)  # rhs(u) is not g(u)'s
            if cu == INF:
                continue
            for k in range(moves):
                p = u - offsets[k]
                if p == goal or cost[p] == INF:
                    continue
                if side_a[k] != 0 and (cost[p + side_a[k]] == INF or cost[p + side_b[k]] == INF):
                    continue
                if rhs[p] == _q(cu * lengths[k]) + old:
                    heap = _update_vertex(p, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap,
                                          meta, offsets, lengths, side_a, side_b)
    return heap


@njit(cache=True)
def _sync_box(block, r0, c0, w, previous, table, cost, changed):
    """Diff ``block`` = ``tiles[r0:r0+bh, c0:c0+bw]`` of a map ``w`` wide (the whole map, or the block a
    change hint names) against the previous call's codes: write each changed cell's code and entry
    cost, list its padded index in ``changed``; returns (count, ok).  ``ok`` False: a code outside -1..3.

    A full-map pass without per-access bounds checks: the sizes are checked once here instead (every
    index below is inside them), and a size that does not fit raises IndexError, which restarts the
    search like any other defect of the kept state.
    """
    bh, bw = block.shape
    width = w + 2
    if (r0 < 0 or c0 < 0 or c0 + bw > w or (r0 + bh) * w > previous.shape[0] or changed.shape[0] < bh * bw
            or cost.shape[0] != previous.shape[0] // w * width + 2 * width or table.shape[0] != 5):
        raise IndexError("D* Lite: the hinted block does not fit the kept arrays")
    count = 0
    for dr in range(bh):
        r = r0 + dr
        for dc in range(bw):
            c = c0 + dc
            code = block[dr, dc]
            i = r * w + c
            if code != previous[i]:
                if code < -1 or code > 3:
                    return count, False
                previous[i] = code
                p = (r + 1) * width + c + 1
                cost[p] = table[code + 1]
                changed[count] = p
                count += 1
    return count, True


@njit(cache=True, boundscheck=True)
def _repair(changed, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
            offsets, lengths, side_a, side_b):
    """UpdateVertex on every changed cell (costs already applied) and on its neighbours."""
    for x in changed:
        heap = _update_vertex(x, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                              offsets, lengths, side_a, side_b)
        for k in range(offsets.shape[0]):
            y = x - offsets[k]
            if cost[y] == INF and g[y] == INF:
                continue
            heap = _update_vertex(y, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                                  offsets, lengths, side_a, side_b)
    return heap


@njit(cache=True, boundscheck=True)
def _extract(start, goal, cost, g, offsets, lengths, side_a, side_b):
    """Follow argmin c(s, s') + g(s') from start to goal; (flat path, its cost), empty when stuck."""
    n = cost.shape[0]
    path = np.empty(n, np.int64)
    path[0] = start
    count = 1
    total = 0.0
    u = start
    while u != goal:
        best, step, nxt = INF, 0.0, -1
        for k in range(offsets.shape[0]):
            v = u + offsets[k]
            cv = cost[v]
            if cv == INF:
                continue
            if side_a[k] != 0 and (cost[u + side_a[k]] == INF or cost[u + side_b[k]] == INF):
                continue
            c = _q(cv * lengths[k])
            if c + g[v] < best:
                best, step, nxt = c + g[v], cv * lengths[k], v
        if nxt < 0 or count == n:
            return path[:0], INF
        path[count] = nxt
        count += 1
        total += step
        u = nxt
    return path[:count], total


#: :func:`_advance`'s outcomes.
_OK, _NO_PATH, _BAD_CODE, _REBUILD, _WALLED, _NO_CONVERGENCE, _STUCK = range(7)


@njit(cache=True)
def _advance(block, r0, c0, w, limit, previous, table, changed, goal, start, km, width, kind, cost, g, rhs, k1, k2,
             inopen, heap, meta, offsets, lengths, side_a, side_b):
    """One repairing call in one compiled call (its parts would each pay the dispatch): sync the
    block, repair, ComputeShortestPath, extract.  Returns (outcome, changed count, heap, flat path,
    cost); outcome :data:`_REBUILD` (more than ``limit`` cells changed) and :data:`_WALLED` (start or
    goal is a wall) stop after the sync, the others are the planner's answer or error."""
    empty = np.empty(0, np.int64)
    count, ok = _sync_box(block, r0, c0, w, previous, table, cost, changed)
    if not ok:
        return _BAD_CODE, count, heap, empty, INF
    if count > limit:
        return _REBUILD, count, heap, empty, INF
    if cost[start] == INF or cost[goal] == INF:
        return _WALLED, count, heap, empty, INF
    meta[1] = 0
    if count:
        heap = _repair(changed[:count], goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                       offsets, lengths, side_a, side_b)
    heap = _compute(goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                    offsets, lengths, side_a, side_b)
    if meta[2]:
        return _NO_CONVERGENCE, count, heap, empty, INF
    if g[start] == INF:
        return _NO_PATH, count, heap, empty, INF
    flat, total = _extract(start, goal, cost, g, offsets, lengths, side_a, side_b)
    return (_OK if len(flat) else _STUCK), count, heap, flat, total


_WARM: list[bool] = []


class DStarLitePlanner:
    """D* Lite with the freespace assumption; keeps its search between calls of one episode.

    ``connectivity`` 4 (default) or 8 (MovingAI's rules), as for A*.
    """

    name = "dstar-lite"
    connectivities = (4, 8)
    #: The harness may name the block of cells that can have changed since the previous call.
    accepts_changes = True
    #: Start over instead of repairing when more than this fraction of the cells changed at once.
    rebuild_fraction = 0.25

    def __init__(self, connectivity: int = 4) -> None:
        self.connectivity = check_connectivity(connectivity)
        self._kind = gridsearch.MANHATTAN if self.connectivity == 4 else gridsearch.OCTILE
        self._state: dict | None = None

    @classmethod
    def from_context(cls, context: Any) -> DStarLitePlanner:
        """Built for a run (``world.connectivity`` when the configuration has one), kernels warmed."""
        planner = cls(getattr(getattr(context.config, "world", None), "connectivity", 4))
        planner.warm_up()
        return planner

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the kernels now, outside any timed call (once per process)."""
        if _WARM:
            return
        _WARM.append(True)
        for connectivity in (4, 8):
            for writeable in (True, False):  # the harness hands planners read-only maps: its own signature
                tiles = np.zeros((9, 9), dtype=np.int64)
                frozen = tiles.view()
                frozen.flags.writeable = writeable
                planner = type(self)(connectivity)
                planner.plan(frozen, (0, 0), (8, 8))
                tiles[4, :8] = 1
                planner.plan(frozen, (0, 1), (8, 8))  # one move on: the repair path
                tiles[4, :8] = 0
                planner.plan(frozen, (0, 2), (8, 8), changed=(4, 5, 0, 8))  # a change hint
                planner.plan(frozen.astype(np.int8), (0, 3), (8, 8))

    def for_episode(self, seed: int) -> DStarLitePlanner:
        """A fresh planner for one episode (the search never carries over between episodes)."""
        return type(self)(connectivity=self.connectivity)

    def reset(self) -> None:
        """Forget the search; the next call plans from scratch."""
        self._state = None

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
             costs: TraversalCosts | None = None, changed: tuple[int, int, int, int] | None = None) -> Path | None:
        """The path from ``start`` to ``goal`` on ``tiles``, repairing the previous call's search.

        ``changed`` (the ``accepts_changes`` hook): a block ``(r0, r1, c0, c1)`` of rows
        ``r0:r1`` and columns ``c0:c1`` outside which ``tiles`` equals the previous call's
        tiles; only that block is compared.  None: compare the whole map.
        """
        try:
            return self._plan(tiles, start, goal, costs, changed)
        except IndexError:
            # A defect in the incremental state (see the module docstring): bounds are checked, so it
            # raises instead of corrupting memory, and the search starts over from scratch once.
            self._state = None
            path = self._plan(tiles, start, goal, costs, None)
            if path is not None:
                path.info["recovered"] = True
            return path

    def _plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
              costs: TraversalCosts | None, changed: tuple[int, int, int, int] | None) -> Path | None:
        tiles = np.asarray(tiles)
        h, w = tiles.shape
        costs = costs or DEFAULT_COSTS
        width = w + 2
        table = _cost_table(costs)
        s = (start[0] + 1) * width + start[1] + 1
        t = (goal[0] + 1) * width + goal[1] + 1
        offsets, _, _, lengths, side_a, side_b = _moves(width, self.connectivity, SQRT2)
        st = self._state
        rebuilt = (st is None or st["shape"] != (h, w) or st["goal"] != t or st["costs"] != costs
                   or _h_py(st["start"], s, width, self.connectivity) > SQRT2 + 1e-9)
        if not rebuilt:
            if changed is None:
                block, r0, c0 = _int64(tiles), 0, 0
            else:
                r0, r1, c0, c1 = _block(changed, h, w)
                block = np.ascontiguousarray(tiles[r0:r1, c0:c1], dtype=np.int64)
            km = st["km"] + _h_py(st["start"], s, width, self.connectivity)
            outcome, count, st["heap"], flat, total = _advance(
                block, r0, c0, w, self.rebuild_fraction * h * w, st["tiles"], table, st["changed"], t, s, km,
                width, self._kind, st["cost"], st["g"], st["rhs"], st["k1"], st["k2"], st["inopen"], st["heap"],
                st["meta"], offsets, lengths, side_a, side_b)
            if outcome != _REBUILD:
                return self._answer(outcome, km, s, width, flat, total, count)
        # A fresh search (the first call, a surprise, or too many changed cells at once).
        tiles = _int64(tiles)
        cost = np.full((h + 2) * width, inf)
        if not gridsearch.fill_costs(tiles, table, cost):
            self._state = None
            raise ValueError(BAD_CODES)
        n = cost.shape[0]
        st = self._state = {
            "shape": (h, w), "goal": t, "costs": costs, "start": s, "km": 0.0, "cost": cost,
            "tiles": tiles.astype(np.int8).ravel(), "changed": np.empty(h * w, np.int64),
            "g": np.full(n, inf), "rhs": np.full(n, inf), "k1": np.zeros(n), "k2": np.zeros(n),
            "inopen": np.zeros(n, np.bool_), "heap": np.empty(3 * 1024), "meta": np.zeros(3, np.int64),
            "episode_expansions": 0,
        }
        if cost[s] == inf or cost[t] == inf:
            self._state = None
            return None
        st["rhs"][t] = 0.0
        st["heap"] = _update_vertex(t, t, s, 0.0, width, self._kind, cost, st["g"], st["rhs"], st["k1"],
                                    st["k2"], st["inopen"], st["heap"], st["meta"], offsets, lengths,
                                    side_a, side_b)
        args = (t, s, 0.0, width, self._kind, st["cost"], st["g"], st["rhs"], st["k1"], st["k2"], st["inopen"])
        st["meta"][1] = 0
        st["heap"] = _compute(*args, st["heap"], st["meta"], offsets, lengths, side_a, side_b)
        if st["meta"][2]:
            outcome = _NO_CONVERGENCE
        elif st["g"][s] == inf:
            outcome, flat, total = _NO_PATH, None, inf
        else:
            flat, total = _extract(s, t, st["cost"], st["g"], offsets, lengths, side_a, side_b)
            outcome = _OK if len(flat) else _STUCK
        return self._answer(outcome, 0.0, s, width, flat, total, 0, rebuilt=True)

    def _answer(self, outcome: int, km: float, s: int, width: int, flat: Any, total: float, count: int,
                rebuilt: bool = False) -> Path | None:
        """The call's result from its search outcome; keeps the moved start and key modifier on success."""
        st = self._state
        if outcome == _BAD_CODE:
            self._state = None
            raise ValueError(BAD_CODES)
        if outcome == _WALLED:
            self._state = None  # start or goal became a wall: no path, and the next call starts over
            return None
        if outcome == _NO_CONVERGENCE:
            self._state = None  # the next call starts over from scratch
            raise RuntimeError("D* Lite: the search did not converge within its iteration cap; state reset")
        st["km"], st["start"] = km, s
        expansions = int(st["meta"][1])
        st["episode_expansions"] += expansions
        if outcome == _NO_PATH:
            return None
        if outcome == _STUCK:
            raise RuntimeError("D* Lite: the path extraction got stuck (inconsistent search state)")
        return Path(cells=cells_of(flat, width), cost=float(total),
                    info={"expansions": expansions, "episode_expansions": st["episode_expansions"],
                          "changed_cells": int(count), "rebuilt": bool(rebuilt)})


def _int64(tiles: np.ndarray) -> np.ndarray:
    # values kept: an out-of-range code stays out of range
    return tiles if tiles.dtype == np.int64 else tiles.astype(np.int64)


def _block(changed: Any, h: int, w: int) -> tuple[int, int, int, int]:
    """A change hint ``(r0, r1, c0, c1)`` clipped to the map (row and column slices, ends exclusive)."""
    try:
        r0, r1, c0, c1 = (int(x) for x in changed)
    except (TypeError, ValueError):
        raise ValueError(f"changed must be None or a block (r0, r1, c0, c1) of ints, got {changed!r}") from None
    r0, c0 = max(r0, 0), max(c0, 0)
    return r0, max(r0, min(r1, h)), c0, max(c0, min(c1, w))


def _h_py(a: int, b: int, width: int, connectivity: int) -> float:
    """:func:`_h` in Python (the key modifier's increments)."""
    ar, br = divmod(a, width), divmod(b, width)
    dr, dc = abs(ar[0] - br[0]), abs(ar[1] - br[1])
    if connectivity == 4:
        return float(dr + dc)
    big, small = max(dr, dc), min(dr, dc)
    return (big - small) + small * _DIAGONAL_Q
