"""``hindsight``: hindsight optimisation over sampled maps (Eyerich, Keller & Helmert, AAAI 2010).

For each legal first move ``m`` (a 4-neighbour of the start, in bounds and not a
wall of the overlaid tiles) the planner scores

    Q(m) = mean over samples k of [ c_k(m) + d_k(m) ]

where ``c_k(m)`` is the cost of entering ``m`` on sample ``k`` and ``d_k(m)`` the
shortest-path cost from ``m`` to that sample's goal on that sample, and takes the
argmin (ties: the exploration order E, W, S, N).  Where ``m`` is a wall of sample
``k`` (possible only for an unseen neighbour) the move costs that sample a wasted
step: ``1 + d_k(start)``.  Each sample is solved as if
it were the truth -- the "hindsight" -- so the rule values information it does
not gather; it is the classic cheap approximation of planning in the belief.

All ``d_k`` come from one call of :func:`scipy.sparse.csgraph.dijkstra`: the K
samples form one block-diagonal graph with edges reversed (the edge b -> a
weighs the cost of entering b), and a multi-source search from the K goals
with ``min_only=True`` gives every cell its cost to its own sample's goal, since
the blocks are disconnected.  Samples whose goal the start cannot reach (maps
drawn cell by cell need not be connected) are left out; if none is left, the one
sample is the freespace map (cells the belief is certain of as they are, every
other cell open, the most likely reachable goal; ``info["samples_used"]`` is then
0), and with no reachable goal cell the planner answers None (explore).

Samples are the first ``belief.hindsight_samples`` (default 64) of ``belief.samples``
when the world model supplies them (they are independent draws); otherwise that
many maps are drawn from ``belief.probs``
(:func:`planners.belief.beliefs.draw_samples`) with a generator seeded per
episode through :meth:`HindsightPlanner.for_episode`.  With neither, the tiles
are the only sample (the shortest path to their goal cells).

Only the first move is the decision.  The returned path is that move followed by
the shortest path on the sample that is cheapest from it, cut before the first
cell the overlaid tiles call a wall (the harness rejects a path through one).
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from planners.belief.beliefs import (
    belief_probs,
    check_belief,
    cut_at_walls,
    draw_samples,
    flat_neighbours,
    freespace_tiles,
    goal_distribution,
    reachable,
)
from planners.belief.config import BeliefConfig, belief_config
from prism_plan.contracts.interfaces import MapHypothesis, PluginContext
from prism_plan.core.paths import Path
from prism_plan.core.tiles import DEFAULT_COSTS, EMPTY, GOAL, WALL, Cell, TraversalCosts


@cache
def _reverse_graph(k: int, h: int, w: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSR structure (indices, indptr) of K stacked h×w grids with every 4-neighbour edge
    reversed, and for each edge of one block the cell whose entry cost it weighs."""
    nbrs = flat_neighbours(h, w)
    n = h * w
    # Row b of the reversed graph holds the edges b -> a for every neighbour a of b.
    cols = np.array([a for b in range(n) for a in nbrs[b]], dtype=np.int32)
    weighs = np.array([b for b in range(n) for _ in nbrs[b]], dtype=np.int64)
    counts = np.array([len(nbrs[b]) for b in range(n)])
    indices = (cols[None, :] + (np.arange(k, dtype=np.int32) * n)[:, None]).ravel()
    indptr = np.concatenate([[0], np.cumsum(np.tile(counts, k))]).astype(np.int32)
    return indices, indptr, weighs


def costs_to_goal(samples: np.ndarray, costs: TraversalCosts) -> tuple[np.ndarray, np.ndarray]:
    """(entry cost K×N, cost-to-goal K×N) of every cell of every sample (N = H·W; inf = none).

    Every edge is present; an edge out of a wall weighs inf, so no path leaves one
    (walls themselves are set to inf afterwards).
    """
    k, h, w = samples.shape
    n = h * w
    enter = costs.grid(samples).reshape(k, n)
    indices, indptr, weighs = _reverse_graph(k, h, w)
    graph = csr_matrix((enter[:, weighs].ravel(), indices, indptr), shape=(k * n, k * n))
    goals = np.flatnonzero(samples.reshape(-1) == GOAL)
    if len(goals) == 0:
        return enter, np.full((k, n), np.inf)
    dist = dijkstra(graph, directed=True, indices=goals, min_only=True).reshape(k, n)
    dist[~np.isfinite(enter)] = np.inf
    return enter, dist


class HindsightPlanner:
    """Hindsight optimisation: the first move best on average over sampled maps."""

    name = "hindsight"
    uses_belief = True

    def __init__(self, config: BeliefConfig | None = None, seed: int = 0) -> None:
        self.config = config or BeliefConfig()
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_context(cls, ctx: PluginContext) -> HindsightPlanner:
        """Built with the run's ``[belief]`` section."""
        return cls(belief_config(ctx))

    def for_episode(self, seed: int) -> HindsightPlanner:
        """A fresh instance whose sample draws come from ``seed`` (used for one episode)."""
        return type(self)(self.config, seed)

    def samples_for(self, tiles: np.ndarray, belief: MapHypothesis | None) -> np.ndarray | None:
        """The maps to optimise over (K×H×W), or None when there is nothing to aim for."""
        if belief is not None and belief.samples is not None:
            return np.asarray(belief.samples[:self.config.hindsight_samples], dtype=np.int64)
        probs = belief_probs(belief)
        if probs is not None:
            return draw_samples(probs, self.config.hindsight_samples, self.rng)
        return np.asarray(tiles, dtype=np.int64)[None] if (np.asarray(tiles) == GOAL).any() else None

    @staticmethod
    def freespace_sample(tiles: np.ndarray, start: Cell, belief: MapHypothesis | None) -> np.ndarray | None:
        """The fallback map: certain cells as known, the rest open, the most likely reachable goal."""
        probs = belief_probs(belief)
        if probs is None:
            return np.asarray(tiles, dtype=np.int64) if (np.asarray(tiles) == GOAL).any() else None
        grid = freespace_tiles(probs)
        g = goal_distribution(probs) * reachable(grid != WALL, start)
        if not g.any():
            return None
        grid[grid == GOAL] = EMPTY
        grid.flat[int(np.argmax(g))] = GOAL
        return grid

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell | None,
             costs: TraversalCosts | None = None, belief: MapHypothesis | None = None) -> Path | None:
        """The argmin-Q first move, then a shortest path on the cheapest sample."""
        tiles = np.asarray(tiles)
        costs = costs or DEFAULT_COSTS
        check_belief(belief, tiles)
        samples = self.samples_for(tiles, belief)
        if samples is None:
            return None
        h, w = tiles.shape
        s = int(start[0]) * w + int(start[1])
        enter, dist = costs_to_goal(samples, costs)
        usable = np.isfinite(dist[:, s])
        fallback = not usable.any()
        if fallback:  # no sample connects start and goal: the freespace map is the one sample
            one = self.freespace_sample(tiles, (int(start[0]), int(start[1])), belief)
            if one is None:
                return None
            enter, dist = costs_to_goal(one[None], costs)
            usable = np.isfinite(dist[:, s])
        if not usable.any():
            return None
        enter, dist = enter[usable], dist[usable]
        moves = [m for m in flat_neighbours(h, w)[s] if tiles.flat[m] != WALL]
        if not moves:
            return None
        # A move into a wall of a sample wastes the step there: 1 + that sample's cost from the start.
        to_go = enter[:, moves] + dist[:, moves]
        q = np.where(np.isfinite(enter[:, moves]), to_go, 1.0 + dist[:, [s]]).mean(axis=0)
        best = int(np.argmin(q))
        if not np.isfinite(q[best]):
            return None
        move = moves[best]
        k = int(np.argmin(dist[:, move] + enter[:, move]))
        flat = [s] + (_descend(enter[k], dist[k], move, h, w) if np.isfinite(enter[k, move]) else [move])
        cells = cut_at_walls([divmod(i, w) for i in flat], tiles)
        return Path(cells=cells, cost=float(q[best]),
                    info={"q": {divmod(m, w): float(v) for m, v in zip(moves, q)},
                          "samples_used": 0 if fallback else int(usable.sum()), "samples": len(samples)})


def _descend(enter: np.ndarray, dist: np.ndarray, cell: int, h: int, w: int) -> list[int]:
    """Flat cells from ``cell`` down the cost-to-goal field of one sample to its goal."""
    out = [cell]
    nbrs = flat_neighbours(h, w)
    while dist[cell] > 0:
        cell = min(nbrs[cell], key=lambda b: enter[b] + dist[b])
        out.append(cell)
    return out
