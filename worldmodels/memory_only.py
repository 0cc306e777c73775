"""Memory-only: the memory map itself is the hypothesis (the paper's memory-only A* baseline).

Unknown cells stay unknown (-1); the planner treats them as passable at unit
cost, as the paper's A* filters only walls.  A goal exists in the hypothesis
only once it has been seen, so the agent plans exactly when "the goal has been
directly observed and appears exactly once in memory", and explores otherwise.
"""

from __future__ import annotations

import numpy as np

from prism_plan.contracts.interfaces import MapHypothesis, View


class MemoryOnlyWorldModel:
    name = "memory"
    stochastic = False
    #: The hypothesis is the memory: it changes only where sensing wrote (the harness may hint changes).
    hypothesis_follows_evidence = True

    def predict(self, view: View, rng: np.random.Generator) -> MapHypothesis:
        return MapHypothesis(tiles=view.memory.copy())
