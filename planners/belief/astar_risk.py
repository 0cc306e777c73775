"""``astar-risk``: A* on the expected cost of the belief, to the most likely goal.

Every cell costs what entering it is expected to cost under the world model's
class probabilities, plus a penalty for the chance that it is a wall::

    cost(cell) = E[entry cost | not wall] + lambda * P(wall) / (1 - P(wall))

with ``E[entry cost | not wall] = (P(empty) c_empty + P(slippery) c_slippery +
P(goal) c_goal + P(unknown channel) c_empty) / (1 - P(wall))``.  The penalty is
the odds of a wall: zero on cells known to be open, lambda at even odds, and
unbounded as P(wall) -> 1; cells the belief is certain are walls are
impassable.  Every cost is >= 1, so the Manhattan heuristic stays admissible and
the search is the reference A*'s (:func:`planners.astar.search`).  lambda is
``belief.risk_wall_penalty``.

The goal is the most likely goal cell the agent can still reach (argmax of the
goal channel over cells connected to the start through cells that are not
certain walls; the known goal once it is seen, since its channel is then
one-hot).  The plan ignores the argmax map's walls (they are only probable), so
the returned path stops before the first cell the overlaid tiles call a wall --
the harness rejects a path through one; the agent takes the first move and
replans.  Should the first move itself be such a cell (possible only when a
neighbour is unseen), the search is rerun with the tiles' walls impassable.

With samples but no probabilities, the probabilities are the samples' class
frequencies.  With neither, this is the reference A* on the tiles to ``goal``.
"""

from __future__ import annotations

from functools import cache
from math import inf

import numpy as np

from planners.astar import AStarPlanner, search, warm_for
from planners.belief.beliefs import (
    belief_probs,
    certain_walls,
    check_belief,
    cut_at_walls,
    goal_distribution,
    reachable,
)
from planners.belief.config import BeliefConfig, belief_config
from prism_plan.contracts.interfaces import MapHypothesis, PluginContext
from prism_plan.core.paths import Path
from prism_plan.core.tiles import (
    DEFAULT_COSTS,
    EMPTY,
    GOAL,
    SLIPPERY,
    UNKNOWN_CHANNEL,
    WALL,
    Cell,
    TraversalCosts,
)


def expected_costs(probs: np.ndarray, costs: TraversalCosts, wall_penalty: float) -> np.ndarray:
    """H×W expected entry cost plus the wall-odds penalty; ``inf`` on certain walls."""
    p_wall = np.clip(probs[WALL], 0.0, 1.0)
    open_mass = probs[EMPTY] + probs[SLIPPERY] + probs[GOAL] + probs[UNKNOWN_CHANNEL]
    safe = np.where(open_mass > 0, open_mass, 1.0)
    cost = (probs[EMPTY] * costs.empty + probs[SLIPPERY] * costs.slippery + probs[GOAL] * costs.goal
            + probs[UNKNOWN_CHANNEL] * costs.empty) / safe
    penalty = wall_penalty * p_wall / safe
    out = np.maximum(cost, 1.0) + penalty  # >= 1 despite float rounding: keeps A* admissible
    out[certain_walls(probs) | (open_mass <= 0)] = inf
    return out


@cache
def _rows_cols(h: int, w: int) -> tuple[list[int], list[int], int]:
    """Row and column of every flat index of the one-cell-padded (h+2)×(w+2) grid."""
    width = w + 2
    n = (h + 2) * width
    return [i // width - 1 for i in range(n)], [i % width - 1 for i in range(n)], width


def plan_on_costs(cost: np.ndarray, start: Cell, goal: Cell) -> tuple[list[Cell], float] | None:
    """Reference A* over an H×W entry-cost grid (inf = impassable); (cells, cost) or None."""
    h, w = cost.shape
    rows, cols, width = _rows_cols(h, w)
    padded = np.full((h + 2, w + 2), inf)
    padded[1:-1, 1:-1] = cost
    flat = padded.ravel().tolist()
    s = (start[0] + 1) * width + start[1] + 1
    g = (goal[0] + 1) * width + goal[1] + 1
    if flat[s] == inf or flat[g] == inf:
        return None
    found = search(flat, width, rows, cols, s, g)
    if found is None:
        return None
    cells, total = found
    return [(rows[i], cols[i]) for i in cells], float(total)


class AStarRiskPlanner:
    """A* on expected cost with a wall-odds penalty, to the most likely reachable goal."""

    name = "astar-risk"
    uses_belief = True

    def __init__(self, config: BeliefConfig | None = None) -> None:
        self.config = config or BeliefConfig()
        self._astar = AStarPlanner()

    @classmethod
    def from_context(cls, ctx: PluginContext) -> AStarRiskPlanner:
        """Built with the run's ``[belief]`` section; its inner A*'s kernels warmed when the maps need them."""
        warm_for(ctx.config)
        return cls(belief_config(ctx))

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell | None,
             costs: TraversalCosts | None = None, belief: MapHypothesis | None = None) -> Path | None:
        """A path from ``start`` toward the most likely goal (cut before the first tile wall)."""
        tiles = np.asarray(tiles)
        costs = costs or DEFAULT_COSTS
        check_belief(belief, tiles)
        probs = belief_probs(belief)
        if probs is None:  # no belief beyond the tiles: the reference planner
            return None if goal is None else self._astar.plan(tiles, start, goal, costs)
        cost = expected_costs(probs, costs, self.config.risk_wall_penalty)
        g = goal_distribution(probs) * reachable(np.isfinite(cost), tuple(start))
        if not g.any():
            return None  # no reachable cell may hold the goal: explore
        target = np.unravel_index(int(np.argmax(g)), g.shape)
        target = (int(target[0]), int(target[1]))
        found = plan_on_costs(cost, tuple(start), target)
        if found is not None and len(found[0]) > 1 and tiles[found[0][1]] == WALL:
            # The first move is a wall on the overlaid map (an unseen neighbour): avoid those walls.
            found = plan_on_costs(np.where(tiles == WALL, inf, cost), tuple(start), target)
        if found is None:
            return None
        cells, total = found
        kept = cut_at_walls(cells, tiles)
        return Path(cells=kept, cost=total, info={"target": target, "expected_cost": total,
                                                  "p_goal": float(g[target])})
