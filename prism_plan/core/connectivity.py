"""Grid connectivity: which moves exist and what each costs (4 = the paper's, 8 = MovingAI's).

* **4-connected** (the paper's, the default): one step north, south, east or
  west; a move costs the entry cost of the cell it enters
  (:class:`~prism_plan.core.tiles.TraversalCosts`).
* **8-connected** with the rules of the MovingAI benchmarks (Sturtevant 2012):
  the four straight moves plus the four diagonals; a diagonal move costs
  :data:`SQRT2` times a straight one and is allowed only when both orthogonal
  neighbours it passes are passable (no corner cutting; out of bounds is not
  passable).

Slippery cells and diagonals: a move's cost is **the entry cost of the target
cell times the move's length** (1 straight, √2 diagonal).  So a diagonal step
into a slippery cell costs 3√2 with the paper's costs, into an empty cell √2;
the cells whose corners are passed are only checked for walls, never charged.
Unknown cells are passable at their entry cost (the freespace assumption).

Move order (:data:`MOVES`): N, S, E, W, then NE, NW, SE, SW.  A* and D* Lite
break ties by the priority key alone, so the order does not change their paths.

Heuristics: Manhattan for 4, octile (``max + (√2 - 1) · min`` of the row and
column distances) for 8; both are admissible because every entry cost is >= 1.
"""

from __future__ import annotations

import math
from itertools import pairwise

from prism_plan.core.tiles import Cell

SQRT2 = math.sqrt(2.0)
#: Straight moves first (the paper's A* order N, S, E, W), then the diagonals.
STRAIGHT: tuple[Cell, ...] = ((-1, 0), (1, 0), (0, 1), (0, -1))
DIAGONAL: tuple[Cell, ...] = ((-1, 1), (-1, -1), (1, 1), (1, -1))
MOVES: dict[int, tuple[Cell, ...]] = {4: STRAIGHT, 8: STRAIGHT + DIAGONAL}
CONNECTIVITIES = (4, 8)


def check_connectivity(value: object) -> int:
    """``value`` as 4 or 8; anything else raises ``ValueError`` saying what is accepted."""
    if isinstance(value, bool) or value not in CONNECTIVITIES:
        raise ValueError(f"connectivity must be 4 or 8, got {value!r}")
    return int(value)  # type: ignore[arg-type]


def step_length(dr: int, dc: int) -> float:
    """Length of one move: 1 straight, √2 diagonal."""
    return SQRT2 if dr and dc else 1.0


def heuristic(dr: int, dc: int, connectivity: int) -> float:
    """Admissible distance estimate for a row/column offset: Manhattan (4) or octile (8)."""
    dr, dc = abs(dr), abs(dc)
    if connectivity == 4:
        return float(dr + dc)
    return max(dr, dc) + (SQRT2 - 1.0) * min(dr, dc)



def bfs_moves(tiles, start: Cell, goal: Cell, connectivity: int, wall: int) -> int:
    """Fewest moves from ``start`` to ``goal`` (-1: unreachable) under ``connectivity``'s rules.

    Moves are counted, not weighted: a diagonal is one move (an episode's
    "steps" count moves too).  Passable means not ``wall``.
    """
    from collections import deque

    import numpy as np

    h, w = tiles.shape
    width = w + 2  # a wall border: no bounds checks in the loop
    free = np.zeros((h + 2, width), dtype=bool)
    free[1:-1, 1:-1] = np.asarray(tiles) != wall
    free = free.ravel().tolist()
    steps = [(dr * width + dc, dr * width, dc) for dr, dc in MOVES[check_connectivity(connectivity)]]
    s, g = (start[0] + 1) * width + start[1] + 1, (goal[0] + 1) * width + goal[1] + 1
    dist = {s: 0}
    queue = deque([s])
    while queue:
        i = queue.popleft()
        if i == g:
            return dist[i]
        d = dist[i] + 1
        for off, row, col in steps:
            j = i + off
            if free[j] and j not in dist and (not (row and col) or (free[i + row] and free[i + col])):
                dist[j] = d
                queue.append(j)
    return -1


def travelled(cells) -> float:
    """Length of an executed cell path: 1 per straight move, √2 per diagonal, 0 where the agent stayed (a bump).

    Step counts ("steps") count moves; this is the metric that weighs them.
    """
    total = 0.0
    for (r, c), (nr, nc) in pairwise(cells):
        if r != nr and c != nc:
            total += SQRT2
        elif r != nr or c != nc:
            total += 1.0
    return total
