"""Centre prior: a world model with no learning, the control a learned model must beat.

Unknown cells are assumed empty.  While the real goal is unseen, the unknown
cell nearest the grid's centre cell ``(H // 2, W // 2)`` (where the generator
puts the goal at randomness 0) is taken as the goal: Euclidean distance, ties
broken in row-major order.  Once the goal is in memory the prior adds none.
"""

from __future__ import annotations

import numpy as np

from prism_plan.interfaces import MapHypothesis, View
from prism_plan.tiles import EMPTY, GOAL, UNKNOWN, Cell


def nearest_unknown_to_centre(memory: np.ndarray) -> Cell | None:
    h, w = memory.shape
    unknown = np.argwhere(memory == UNKNOWN)
    if len(unknown) == 0:
        return None
    d2 = (unknown[:, 0] - h // 2) ** 2 + (unknown[:, 1] - w // 2) ** 2
    r, c = unknown[int(np.argmin(d2))]  # argmin keeps the first (row-major) on ties
    return int(r), int(c)


class CentrePriorWorldModel:
    name = "centre-prior"
    stochastic = False

    def predict(self, view: View, rng: np.random.Generator) -> MapHypothesis:
        memory = view.memory
        tiles = np.where(memory == UNKNOWN, EMPTY, memory)
        if not (memory == GOAL).any():
            guess = nearest_unknown_to_centre(memory)
            if guess is not None:
                tiles[guess] = GOAL
        return MapHypothesis(tiles=tiles)
