"""The grid seen as a continuous plane, and continuous paths turned back into cell paths.

Cell ``(r, c)`` is the unit square ``[c, c+1) x [r, r+1)``: a point ``(x, y)``
lies in cell ``(floor(y), floor(x))``.  A segment is *traversed* as the
4-connected sequence of cells it crosses (a grid traversal in the manner of
Amanatides and Woo).  Where a segment passes exactly through a cell corner it
moves diagonally; the traversal then inserts one of the two side cells,
preferring a free one, so the sequence stays 4-connected.

OMPL's own motion checks sample a segment at a resolution and can cut a wall
corner between two samples; nothing here trusts them.  :func:`to_cells`
rasterises every segment, then checks the cells on the grid and repairs any
stretch through a wall (or a non-adjacent jump) with a grid search between the
last good cell and the next good one, restricted to free cells.
"""

from __future__ import annotations

from collections.abc import Sequence
from heapq import heappop, heappush
from itertools import pairwise
from math import floor, inf

from prism_plan.core.tiles import Cell


def traverse(x0: float, y0: float, x1: float, y1: float, free: bytearray | None, width: int,
             height: int) -> list[Cell]:
    """Cells crossed by the segment (x0, y0)->(x1, y1), in order, 4-connected.

    ``free`` (row-major, 1 = passable) only chooses the side cell at exact corner
    crossings; pass None to always step in x first.  Endpoints are clamped into
    the grid, so a point on the far border (x == width) reads as the last column.
    """
    c, r = _clamp(floor(x0), width), _clamp(floor(y0), height)
    c1, r1 = _clamp(floor(x1), width), _clamp(floor(y1), height)
    cells = [(r, c)]
    if c == c1 and r == r1:
        return cells
    dx, dy = x1 - x0, y1 - y0
    step_c = 1 if dx > 0 else -1
    step_r = 1 if dy > 0 else -1
    # Parameter t in [0, 1] at which the segment next crosses a vertical / horizontal cell line.
    if dx != 0.0:
        t_max_x = ((c + (step_c > 0)) - x0) / dx
        t_dx = abs(1.0 / dx)
    else:
        t_max_x, t_dx = inf, inf
    if dy != 0.0:
        t_max_y = ((r + (step_r > 0)) - y0) / dy
        t_dy = abs(1.0 / dy)
    else:
        t_max_y, t_dy = inf, inf
    limit = abs(c1 - c) + abs(r1 - r) + 2  # cells a 4-connected traversal can take
    while (r != r1 or c != c1) and limit:
        limit -= 1
        if t_max_x < t_max_y:
            c += step_c
            t_max_x += t_dx
        elif t_max_y < t_max_x:
            r += step_r
            t_max_y += t_dy
        else:  # exactly through a corner: go round it by a free side cell if there is one
            cx, ry = c + step_c, r + step_r
            x_in, y_in = 0 <= cx < width, 0 <= ry < height
            y_free = y_in and (free is None or free[ry * width + c])
            if x_in and (free is None or free[r * width + cx] or not y_free):
                cells.append((r, cx))
            elif y_in:
                cells.append((ry, c))
            else:  # a corner of the grid itself: the segment is leaving it
                break
            c += step_c
            r += step_r
            t_max_x += t_dx
            t_max_y += t_dy
        if not (0 <= r < height and 0 <= c < width):
            break  # numerical overshoot past the clamped endpoint
        cells.append((r, c))
    if cells[-1] != (r1, c1):
        # Floating-point drift: finish with a staircase, which keeps 4-connectivity.
        r, c = cells[-1]
        while c != c1:
            c += 1 if c1 > c else -1
            cells.append((r, c))
        while r != r1:
            r += 1 if r1 > r else -1
            cells.append((r, c))
    return cells


def _clamp(v: int, n: int) -> int:
    return 0 if v < 0 else (n - 1 if v >= n else v)


def segment_free(x0: float, y0: float, x1: float, y1: float, free: bytearray, width: int,
                 height: int) -> bool:
    """True when every cell :func:`traverse` crosses is free (no wall, no corner cut)."""
    for r, c in traverse(x0, y0, x1, y1, free, width, height):
        if not free[r * width + c]:
            return False
    return True


def rasterise(points: Sequence[tuple[float, float]], free: bytearray | None, width: int,
              height: int) -> list[Cell]:
    """The 4-connected cell sequence of a polyline, consecutive duplicates removed."""
    cells: list[Cell] = []
    for (x0, y0), (x1, y1) in pairwise(points):
        seg = traverse(x0, y0, x1, y1, free, width, height)
        cells.extend(seg[1:] if cells and seg[0] == cells[-1] else seg)
    if not cells and points:
        x, y = points[0]
        cells.append((_clamp(floor(y), height), _clamp(floor(x), width)))
    return cells


def _grid_search(cost: Sequence[float], width: int, height: int, a: Cell, b: Cell) -> list[Cell] | None:
    """Cheapest 4-connected path a->b over finite-cost cells (A*, Manhattan heuristic)."""
    start, goal = a[0] * width + a[1], b[0] * width + b[1]
    gr, gc = b
    g = {start: 0.0}
    parent = {start: -1}
    frontier = [(0.0, start)]
    while frontier:
        _, u = heappop(frontier)
        if u == goal:
            out = []
            while u != -1:
                out.append((u // width, u % width))
                u = parent[u]
            out.reverse()
            return out
        ur, uc = divmod(u, width)
        gu = g[u]
        for vr, vc in ((ur - 1, uc), (ur + 1, uc), (ur, uc + 1), (ur, uc - 1)):
            if 0 <= vr < height and 0 <= vc < width:
                v = vr * width + vc
                ng = gu + cost[v]
                if ng < g.get(v, inf):
                    g[v] = ng
                    parent[v] = u
                    heappush(frontier, (ng + abs(vr - gr) + abs(vc - gc), v))
    return None


def remove_loops(cells: list[Cell]) -> list[Cell]:
    """Cut every loop out of a cell path (a revisited cell drops what lay between)."""
    out: list[Cell] = []
    index: dict[Cell, int] = {}
    for cell in cells:
        i = index.get(cell)
        if i is not None:
            for dropped in out[i + 1:]:
                del index[dropped]
            del out[i + 1:]
            continue
        index[cell] = len(out)
        out.append(cell)
    return out


def repair(cells: list[Cell], cost: Sequence[float], width: int, height: int) -> tuple[list[Cell], int] | None:
    """Make a cell sequence a valid 4-connected path over finite-cost cells.

    ``cost`` is the row-major entry cost (inf = wall).  Every stretch that enters
    a wall or leaves 4-adjacency is replaced by a grid search between the last
    good cell and the next free cell of the sequence (or the last cell, when that
    free cell is cut off).  Returns the repaired path
    (loops removed) and the number of stretches repaired, or None when a stretch
    cannot be bridged (or the first cell itself is a wall).
    """
    if not cells or cost[cells[0][0] * width + cells[0][1]] == inf:
        return None
    out = [cells[0]]
    repairs = 0
    i, n = 1, len(cells)
    while i < n:
        r, c = cells[i]
        pr, pc = out[-1]
        ok = cost[r * width + c] != inf
        if ok and abs(r - pr) + abs(c - pc) == 1:
            out.append((r, c))
            i += 1
            continue
        if ok and (r, c) == (pr, pc):
            i += 1
            continue
        # A bad stretch: find the next free cell, bridge to it on the grid.
        j = i
        while j < n and cost[cells[j][0] * width + cells[j][1]] == inf:
            j += 1
        if j == n:
            return None  # the sequence ends in a wall: the goal itself is not free
        bridge = _grid_search(cost, width, height, out[-1], cells[j])
        if bridge is None:
            # cells[j] lies in a pocket cut off from us: bridge to the end instead.
            j = n - 1
            bridge = _grid_search(cost, width, height, out[-1], cells[j])
            if bridge is None:
                return None
        out.extend(bridge[1:])
        repairs += 1
        i = j + 1
    return remove_loops(out), repairs


def reachable(free: bytearray, width: int, height: int, start: Cell, goal: Cell) -> bool:
    """Whether a 4-connected path of free cells joins start and goal (breadth-first flood)."""
    s, g = start[0] * width + start[1], goal[0] * width + goal[1]
    if not (free[s] and free[g]):
        return False
    seen = bytearray(len(free))
    seen[s] = 1
    todo = [s]
    n = len(free)
    while todo:
        u = todo.pop()
        if u == g:
            return True
        c = u % width
        for v in (u - width, u + width, u + 1 if c + 1 < width else -1, u - 1 if c else -1):
            if 0 <= v < n and free[v] and not seen[v]:
                seen[v] = 1
                todo.append(v)
    return False
