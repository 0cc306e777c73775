"""The paper's exploration fallback: a seeded recent-history-avoiding walk.

Navigation with Planning: a history of at most 20 recent positions; the current
position is appended before every move decision (planned or not).  At each
exploration step the directions E, W, S, N are shuffled by Python's seeded RNG;
the first in-bounds, non-wall neighbour not in the history is taken; failing
that, the first in-bounds non-wall neighbour in the same order; failing that,
the episode ends.  Whether a neighbour is unknown is not considered.
"""

from __future__ import annotations

import random
from collections import deque

import numpy as np

from prism_plan.tiles import EXPLORATION_ORDER, WALL, Cell


class Explorer:
    def __init__(self, rng: random.Random, history: int = 20) -> None:
        self.rng = rng
        self.history: deque[Cell] = deque(maxlen=history)

    def record(self, position: Cell) -> None:
        """Append the current position; call before every move decision."""
        self.history.append(position)

    def choose(self, tiles: np.ndarray, position: Cell) -> Cell | None:
        """The next cell to move to, or ``None`` when no neighbour is valid."""
        directions = list(EXPLORATION_ORDER)
        self.rng.shuffle(directions)
        h, w = tiles.shape
        valid = []
        for dr, dc in directions:
            r, c = position[0] + dr, position[1] + dc
            if 0 <= r < h and 0 <= c < w and tiles[r, c] != WALL:
                valid.append((r, c))
        for cell in valid:
            if cell not in self.history:
                return cell
        return valid[0] if valid else None
