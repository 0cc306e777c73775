"""``goal-commit``: head for one goal guess until the evidence or the belief turns against it.

Planning to the argmax goal of a fresh belief at every step dithers: two cells of
nearly equal goal probability swap places with each small change and the agent
walks back and forth between them.  This rule keeps its current guess until

* the evidence rules it out -- the cell has been seen and is not the goal (its
  goal probability is then zero), the goal has been seen elsewhere, or the cell
  cannot be reached through cells that are not known walls -- or
* its goal probability falls below ``belief.commit_ratio`` times the best cell's;

and then takes the most likely reachable cell.  "Its probability" is read from a
running goal distribution, ``a * newest + (1 - a) * running`` with ``a =
belief.commit_smoothing`` (default 0.5): a stochastic model such as the GAN gives
a fresh draw each step, whose goal mass jumps between cells, and the running mean
estimates the model's own marginal.  Zeros of the newest belief (evidence) are
zeros at once.  It plans with the reference A*
under the freespace assumption: cells the belief is certain of keep their class
(known memory is one-hot), every other cell is unknown and costs
``costs.unknown``; the model's guessed walls are ignored.  The returned path
stops before the first cell the overlaid tiles call a wall (the harness rejects
a path through one); if the first move is such a cell, A* reruns with those
walls impassable.

The guess is per-episode state: the harness calls :meth:`GoalCommitPlanner.for_episode`
at each episode start and uses the returned instance for that episode only.
With samples but no probabilities the probabilities are the samples' class
frequencies; with neither, the rule commits among the tiles' goal cells and
plans on the tiles (the reference A*).
"""

from __future__ import annotations

import numpy as np

from planners.astar import AStarPlanner, warm_for
from planners.belief.beliefs import (
    belief_probs,
    check_belief,
    cut_at_walls,
    freespace_tiles,
    goal_distribution,
    reachable,
)
from planners.belief.config import BeliefConfig, belief_config
from prism_plan.contracts.interfaces import MapHypothesis, PluginContext
from prism_plan.core.paths import Path
from prism_plan.core.tiles import DEFAULT_COSTS, GOAL, UNKNOWN, WALL, Cell, TraversalCosts


class GoalCommitPlanner:
    """Freespace A* to a goal guess that changes only when it is ruled out or far behind."""

    name = "goal-commit"
    uses_belief = True

    def __init__(self, config: BeliefConfig | None = None) -> None:
        self.config = config or BeliefConfig()
        self._astar = AStarPlanner()
        #: The current goal guess (None until the first call of an episode).
        self.goal: Cell | None = None
        #: How often the guess changed this episode (the first choice not counted).
        self.switches = 0
        self._running: np.ndarray | None = None

    @classmethod
    def from_context(cls, ctx: PluginContext) -> GoalCommitPlanner:
        """Built with the run's ``[belief]`` section; its inner A*'s kernels warmed when the maps need them."""
        warm_for(ctx.config)
        return cls(belief_config(ctx))

    def for_episode(self, seed: int) -> GoalCommitPlanner:
        """A fresh instance with no goal guess, for one episode (the rule draws no randomness)."""
        return type(self)(self.config)

    def smoothed(self, g: np.ndarray) -> np.ndarray:
        """The running goal distribution: the newest belief weighted ``commit_smoothing``, zeros kept.

        A cell the newest belief gives zero (seen and not the goal, the goal seen
        elsewhere, cut off by known walls) is zero at once: smoothing never delays evidence.
        """
        a = self.config.commit_smoothing
        if self._running is None or self._running.shape != g.shape or a >= 1.0:
            self._running = g
        else:
            self._running = np.where(g > 0, (1.0 - a) * self._running + a * g, 0.0)
        return self._running

    def choose_goal(self, g: np.ndarray) -> Cell | None:
        """Keep or replace the guess given the goal distribution ``g`` (zero where ruled out)."""
        if not g.any():
            self.goal = None
            return None
        best = np.unravel_index(int(np.argmax(g)), g.shape)
        best = (int(best[0]), int(best[1]))
        if self.goal is None:
            self.goal = best
        elif g[self.goal] <= 0 or g[self.goal] < self.config.commit_ratio * g[best]:
            self.goal = best
            self.switches += 1
        return self.goal

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell | None,
             costs: TraversalCosts | None = None, belief: MapHypothesis | None = None) -> Path | None:
        """A freespace A* path from ``start`` toward the committed goal guess."""
        tiles = np.asarray(tiles)
        costs = costs or DEFAULT_COSTS
        start = (int(start[0]), int(start[1]))
        check_belief(belief, tiles)
        probs = belief_probs(belief)
        if probs is None:
            grid = tiles
            g = (tiles == GOAL).astype(np.float64)
        else:
            grid = freespace_tiles(probs)
            g = goal_distribution(probs)
        g = self.smoothed(g * reachable(grid != WALL, start))
        target = self.choose_goal(g)
        if target is None:
            return None
        grid = grid.copy()
        grid[grid == GOAL] = UNKNOWN  # only the committed goal is a goal cell
        grid[target] = GOAL
        path = self._astar.plan(grid, start, target, costs)
        if path is not None and len(path.cells) > 1 and tiles[path.cells[1]] == WALL:
            path = self._astar.plan(np.where(tiles == WALL, WALL, grid), start, target, costs)
        if path is None:
            return None
        return Path(cells=cut_at_walls(path.cells, tiles), cost=path.cost,
                    info={"target": target, "p_goal": float(g[target]), "switches": self.switches})
