"""Centre prior: a world model with no learning, the control a learned model must beat.

Unknown cells are assumed empty.  While the real goal is unseen, the unknown
cell nearest the grid's centre cell ``(H // 2, W // 2)`` (where the generator
puts the goal at randomness 0) is taken as the goal: Euclidean distance, ties
broken in row-major order.  Once the goal is in memory the prior adds none.

``nearest_unknown_to_centre`` lives in :mod:`prism_plan.core.memory` (Table 2's centre-goal row uses it too).
"""

from __future__ import annotations

import numpy as np

from prism_plan.contracts.interfaces import MapHypothesis, View
from prism_plan.core.memory import nearest_unknown_to_centre
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN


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
