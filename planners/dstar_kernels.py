"""D* Lite's compiled kernels (numba): UpdateVertex, ComputeShortestPath, the map diff, the repair,
the path extraction, and one repairing call in one compiled call (:func:`advance`).

Used by :class:`planners.dstar_lite.DStarLitePlanner`, which keeps the arrays
between calls: on the wall-padded flat grid of :mod:`planners.gridsearch`,
``cost`` (entry costs), ``g``, ``rhs``, the two key parts ``k1``, ``k2``,
``inopen`` (queued with its current key) and ``heap`` (lazy deletion), ``meta``
(heap size, expansions, the iteration cap's flag, the last path's length).

The kernels are compiled with bounds checks: compiled code cannot be
interrupted by the harness, and an index error must raise, not corrupt memory.
(A rebuild after many changed cells once repaired from an unfilled change list
and crashed the process on the GAN's hypotheses; fixed, with a test.)  Should a
kernel still raise IndexError, :meth:`DStarLitePlanner.plan` starts the search
over from scratch once (``Path.info["recovered"]``).

Exact keys.  Internally every move weight and heuristic value is rounded to a
multiple of 2**-30, so g, rhs, the keys and the key modifier are sums of such
multiples and exact (up to 2**23 of cost), and keys that are equal in exact
arithmetic compare equal.  With plain floats, a vertex whose key tied the
start's but rounded a few ulps above it kept a stale g that the path extraction
then followed (seen on a 512x512 map).  The rounding moves a diagonal's weight
by at most 2**-31; with whole-number entry costs no two paths of fewer than
about 10**5 moves differ by so little, so the path found is optimal for the
unrounded costs too, and its cost is reported unrounded.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planners.gridsearch import INF, MANHATTAN, heap_pop, heap_push
from prism_plan.core.connectivity import SQRT2

#: Every move weight and heuristic value is rounded to a multiple of 2**-30 (see the module doc).
_GRID = 2.0**30
DIAGONAL_Q = float(np.floor(SQRT2 * _GRID + 0.5) / _GRID)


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
    return (big - small) + small * DIAGONAL_Q


@njit(cache=True, inline="always")
def _key_less(a1, a2, b1, b2):
    return a1 < b1 or (a1 == b1 and a2 < b2)


@njit(cache=True, boundscheck=True)
def update_vertex(u, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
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
def compute(goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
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
                    heap = update_vertex(p, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap,
                                          meta, offsets, lengths, side_a, side_b)
    return heap


@njit(cache=True)
def sync_box(block, r0, c0, w, previous, table, cost, changed):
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
def repair(changed, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
            offsets, lengths, side_a, side_b):
    """UpdateVertex on every changed cell (costs already applied) and on its neighbours."""
    for x in changed:
        heap = update_vertex(x, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                              offsets, lengths, side_a, side_b)
        for k in range(offsets.shape[0]):
            y = x - offsets[k]
            if cost[y] == INF and g[y] == INF:
                continue
            heap = update_vertex(y, goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                                  offsets, lengths, side_a, side_b)
    return heap


@njit(cache=True, boundscheck=True)
def extract(start, goal, cost, g, offsets, lengths, side_a, side_b, path):
    """Follow argmin c(s, s') + g(s') from start to goal; (flat path, its cost), empty when stuck.

    ``path`` is a buffer of one entry per cell (kept by the planner: a fresh 512x512 one each
    call would cost more than the walk); the flat path returned is a view of it.
    """
    n = path.shape[0]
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


#: :func:`advance`'s outcomes.
OK, NO_PATH, BAD_CODE, REBUILD, WALLED, NO_CONVERGENCE, STUCK = range(7)


@njit(cache=True)
def advance(block, r0, c0, w, limit, previous, table, changed, goal, start, km, width, kind, cost, g, rhs, k1, k2,
            inopen, heap, meta, offsets, lengths, side_a, side_b, route):
    """One repairing call in one compiled call (its parts would each pay the dispatch): sync the
    block, repair, ComputeShortestPath, extract.  Returns (outcome, changed count, heap, flat path,
    cost); outcome :data:`REBUILD` (more than ``limit`` cells changed) and :data:`WALLED` (start or
    goal is a wall) stop after the sync, the others are the planner's answer or error."""
    empty = np.empty(0, np.int64)
    count, ok = sync_box(block, r0, c0, w, previous, table, cost, changed)
    if not ok:
        return BAD_CODE, count, heap, empty, INF
    if count > limit:
        return REBUILD, count, heap, empty, INF
    if cost[start] == INF or cost[goal] == INF:
        return WALLED, count, heap, empty, INF
    meta[1] = 0
    if count:
        heap = repair(changed[:count], goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                       offsets, lengths, side_a, side_b)
    heap = compute(goal, start, km, width, kind, cost, g, rhs, k1, k2, inopen, heap, meta,
                    offsets, lengths, side_a, side_b)
    if meta[2]:
        return NO_CONVERGENCE, count, heap, empty, INF
    if g[start] == INF:
        return NO_PATH, count, heap, empty, INF
    flat, total = extract(start, goal, cost, g, offsets, lengths, side_a, side_b, route)
    return (OK if len(flat) else STUCK), count, heap, flat, total


@njit(cache=True)
def keep_route(flat, last, meta):
    """Whether ``flat`` is the last call's path less its first cell; then keeps ``flat`` as the last
    path (``last``, its length in ``meta[3]``).  Mostly it is (the agent took the path's first move
    and nothing on it changed): the caller then reuses the last path's cells."""
    m = flat.shape[0]
    same = m + 1 == meta[3]
    if same:
        for i in range(m):
            if flat[i] != last[i + 1]:
                same = False
                break
    last[:m] = flat
    meta[3] = m
    return same
