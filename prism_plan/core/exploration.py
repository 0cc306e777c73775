"""The paper's exploration fallback: a seeded recent-history-avoiding walk.

Navigation with Planning: a history of at most 20 recent positions; the current
position is appended before every move decision (planned or not).  At each
exploration step the directions E, W, S, N are shuffled by Python's seeded RNG;
the first in-bounds, non-wall neighbour not in the history is taken; failing
that, the first in-bounds non-wall neighbour in the same order; failing that,
the episode ends.  Whether a neighbour is unknown is not considered.

On an 8-connected grid the list shuffled is E, W, S, N, NE, NW, SE, SW (the
straight directions in the paper's order, then the diagonals in
:data:`prism_plan.core.connectivity.DIAGONAL`'s order), and a diagonal
neighbour counts as valid only when both orthogonal cells it passes are
non-wall on the map too (no corner cutting).  The 4-connected walk is the
paper's, draw for draw.
"""

from __future__ import annotations

import random
from collections import deque

import numpy as np

from prism_plan.core.connectivity import DIAGONAL, check_connectivity
from prism_plan.core.tiles import EXPLORATION_ORDER, WALL, Cell


class Explorer:
    def __init__(self, rng: random.Random, history: int = 20, connectivity: int = 4) -> None:
        self.rng = rng
        self.history: deque[Cell] = deque(maxlen=history)
        self.order = EXPLORATION_ORDER + (DIAGONAL if check_connectivity(connectivity) == 8 else ())

    def record(self, position: Cell) -> None:
        """Append the current position; call before every move decision."""
        self.history.append(position)

    def choose(self, tiles: np.ndarray, position: Cell) -> Cell | None:
        """The next cell to move to, or ``None`` when no neighbour is valid."""
        directions = list(self.order)
        self.rng.shuffle(directions)
        h, w = tiles.shape
        valid = []
        for dr, dc in directions:
            r, c = position[0] + dr, position[1] + dc
            if 0 <= r < h and 0 <= c < w and tiles[r, c] != WALL:
                if dr and dc and (tiles[r, position[1]] == WALL or tiles[position[0], c] == WALL):
                    continue  # a diagonal that cuts a wall's corner
                valid.append((r, c))
        for cell in valid:
            if cell not in self.history:
                return cell
        return valid[0] if valid else None
