"""The packed-key A* kernel: whole-number costs, unit-length moves, its moves written out one by one.

:func:`astar_packed` is :func:`planners.gridsearch.astar` for whole-number entry
costs and moves of length 1 (4-connected, or 8-connected with unit diagonals, the
rules of pyastar2d and tcod in the benchmarks): one int64 key per 4-ary heap
entry, ``f << (hbits + vbits) | h << vbits | v``, which orders entries exactly
like ``(f, h, v)``, so it returns what :func:`~planners.gridsearch.astar` returns.

Each move is written out (N, S, E, W, then NE, NW, SE, SW) rather than looped
over from move tables: the compiler then sees each move's offset and row/column
change as constants, and each move's tests get their own branch site (moving
east, the west neighbour is nearly always reached already).  On 512x512 maps this
made the kernel 1.55x (4-connected) and 1.8x (8-connected) faster than the loop,
with the same paths and expansions (``tests/test_astar_connectivity.py``).
The order of the moves does not change the result: keys are unique (a cell is
pushed again only at a smaller g), so the pop order does not depend on it.

A cell's search state is one int64, ``mark << 32 | g`` (``mark`` as in
:class:`planners.gridsearch.Workspace`), so a neighbour costs two loads (its
int32 cost, walls -1, and its state).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planners.gridsearch import INF, walk_back


@njit(cache=True, inline="always")
def _push(keys, size, x):
    """Push key ``x`` onto the 4-ary min-heap ``keys[:size]`` (the caller made room); the new size."""
    i = size
    while i > 0:
        parent = (i - 1) >> 2
        if keys[parent] <= x:
            break
        keys[i] = keys[parent]
        i = parent
    keys[i] = x
    return size + 1


@njit(cache=True, inline="always")
def _pop_fill(keys, size):
    """Move the last entry of ``keys[:size + 1]`` into the root and sift it down (``size`` entries left)."""
    x = keys[size]
    i = 0
    while True:
        c = 4 * i + 1
        if c >= size:
            break
        m = c
        km = keys[c]
        last = min(c + 4, size)
        for j in range(c + 1, last):
            kj = keys[j]
            if kj < km:
                km = kj
                m = j
        if km >= x:
            break
        keys[i] = km
        i = m
    keys[i] = x


@njit(cache=True)
def astar_packed(cost, width, start, goal, eight, corner_cut, manhattan, weight, vbits, hbits, state, came, keys,
                 stamp):
    """A* over padded int32 entry costs (walls -1); returns (flat path, cost, expansions, heap).

    ``eight``: the 8 moves (else the 4 straight ones); ``corner_cut``: a diagonal
    need not have both orthogonal neighbours passable (benchmarks only);
    ``manhattan`` False is Chebyshev; ``weight`` 0 or 1 (Dijkstra or A*).  The
    caller guarantees that every f fits the key's bits and every g 31 bits.  An
    empty path means no path.
    """
    reached = np.int64(2 * stamp)
    done = reached + 1
    low = (np.int64(1) << 32) - 1
    vmask = (np.int64(1) << vbits) - 1
    fshift = hbits + vbits
    iweight = np.int64(weight)
    gr = goal // width
    gc = goal - gr * width
    state[start] = reached << 32
    keys[0] = start
    size = 1
    expansions = 0
    while size > 0:
        u = keys[0] & vmask
        size -= 1
        if size > 0:
            _pop_fill(keys, size)
        if u == goal:
            return walk_back(came, start, goal), float(state[goal] & low), expansions, keys
        su = state[u]
        if su >> 32 == done:
            continue
        state[u] = (done << 32) | (su & low)
        expansions += 1
        gu = su & low
        ur = u // width
        uc = u - ur * width
        if size + 8 > keys.shape[0]:  # room for every move's push
            grown = np.empty(2 * keys.shape[0] + 8, np.int64)
            grown[:size] = keys[:size]
            keys = grown
        # N
        v = u - width
        cv = cost[v]
        if cv >= 0:
            ng = gu + cv
            sv = state[v]
            if sv >> 32 < reached or ng < sv & low:
                state[v] = (reached << 32) | ng
                came[v] = u
                ar, ac = abs(ur - 1 - gr), abs(uc - gc)
                hv = iweight * (ar + ac if manhattan else max(ar, ac))
                size = _push(keys, size, ((ng + hv) << fshift) | (hv << vbits) | v)
        # S
        v = u + width
        cv = cost[v]
        if cv >= 0:
            ng = gu + cv
            sv = state[v]
            if sv >> 32 < reached or ng < sv & low:
                state[v] = (reached << 32) | ng
                came[v] = u
                ar, ac = abs(ur + 1 - gr), abs(uc - gc)
                hv = iweight * (ar + ac if manhattan else max(ar, ac))
                size = _push(keys, size, ((ng + hv) << fshift) | (hv << vbits) | v)
        # E
        v = u + 1
        cv = cost[v]
        if cv >= 0:
            ng = gu + cv
            sv = state[v]
            if sv >> 32 < reached or ng < sv & low:
                state[v] = (reached << 32) | ng
                came[v] = u
                ar, ac = abs(ur - gr), abs(uc + 1 - gc)
                hv = iweight * (ar + ac if manhattan else max(ar, ac))
                size = _push(keys, size, ((ng + hv) << fshift) | (hv << vbits) | v)
        # W
        v = u - 1
        cv = cost[v]
        if cv >= 0:
            ng = gu + cv
            sv = state[v]
            if sv >> 32 < reached or ng < sv & low:
                state[v] = (reached << 32) | ng
                came[v] = u
                ar, ac = abs(ur - gr), abs(uc - 1 - gc)
                hv = iweight * (ar + ac if manhattan else max(ar, ac))
                size = _push(keys, size, ((ng + hv) << fshift) | (hv << vbits) | v)
        if eight:
            # NE
            v = u - width + 1
            cv = cost[v]
            if cv >= 0 and (corner_cut or (cost[u - width] >= 0 and cost[u + 1] >= 0)):
                ng = gu + cv
                sv = state[v]
                if sv >> 32 < reached or ng < sv & low:
                    state[v] = (reached << 32) | ng
                    came[v] = u
                    ar, ac = abs(ur - 1 - gr), abs(uc + 1 - gc)
                    hv = iweight * (ar + ac if manhattan else max(ar, ac))
                    size = _push(keys, size, ((ng + hv) << fshift) | (hv << vbits) | v)
            # NW
            v = u - width - 1
            cv = cost[v]
            if cv >= 0 and (corner_cut or (cost[u - width] >= 0 and cost[u - 1] >= 0)):
                ng = gu + cv
                sv = state[v]
                if sv >> 32 < reached or ng < sv & low:
                    state[v] = (reached << 32) | ng
                    came[v] = u
                    ar, ac = abs(ur - 1 - gr), abs(uc - 1 - gc)
                    hv = iweight * (ar + ac if manhattan else max(ar, ac))
                    size = _push(keys, size, ((ng + hv) << fshift) | (hv << vbits) | v)
            # SE
            v = u + width + 1
            cv = cost[v]
            if cv >= 0 and (corner_cut or (cost[u + width] >= 0 and cost[u + 1] >= 0)):
                ng = gu + cv
                sv = state[v]
                if sv >> 32 < reached or ng < sv & low:
                    state[v] = (reached << 32) | ng
                    came[v] = u
                    ar, ac = abs(ur + 1 - gr), abs(uc + 1 - gc)
                    hv = iweight * (ar + ac if manhattan else max(ar, ac))
                    size = _push(keys, size, ((ng + hv) << fshift) | (hv << vbits) | v)
            # SW
            v = u + width - 1
            cv = cost[v]
            if cv >= 0 and (corner_cut or (cost[u + width] >= 0 and cost[u - 1] >= 0)):
                ng = gu + cv
                sv = state[v]
                if sv >> 32 < reached or ng < sv & low:
                    state[v] = (reached << 32) | ng
                    came[v] = u
                    ar, ac = abs(ur + 1 - gr), abs(uc - 1 - gc)
                    hv = iweight * (ar + ac if manhattan else max(ar, ac))
                    size = _push(keys, size, ((ng + hv) << fshift) | (hv << vbits) | v)

    return np.empty(0, np.int64), INF, expansions, keys
