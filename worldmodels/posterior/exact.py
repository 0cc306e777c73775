"""Brute-force exact posterior for tiny grids: the oracle the sampler is tested against.

For every goal the walk's distribution over *final carved sets* is computed
exactly by dynamic programming over (visited set, cell): the visited set only
grows, so sets are processed in order of size; within one set the walk moves
among visited cells (a linear system for the expected visits) and leaves it
by carving a new cell, or stops on reaching the goal.  Each final (goal, set)
is then weighted by the goal prior and the likelihood of the memory computed
cell by cell from the world config - not from the sampler's ratio factors.
The cost grows with the number of connected cell sets: fine up to about 4x4.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import numpy as np

from prism_plan.core.tiles import EMPTY, GOAL, NUM_CHANNELS, SLIPPERY, UNKNOWN, WALL
from prism_plan.core.worlds import WorldConfig
from worldmodels.posterior.walk import goal_prior, neighbour_table, step_law


def final_sets(size: int, start: int, goal: int, config: WorldConfig,
               forbidden: frozenset[int] = frozenset()) -> dict[int, float]:
    """``P(carved set = V | goal)`` for every bitmask V, walks never carving ``forbidden`` cells.

    Mass of walks that would carve a forbidden cell is dropped (those sets have
    likelihood 0), so the values sum to at most 1.
    """
    n = size * size
    neighbours = neighbour_table(size)
    law = step_law(np.arange(n), np.full(n, goal), size, config.deviation_prob,
                   config.deviations == "perpendicular")
    entry: dict[int, dict[int, float]] = defaultdict(lambda: defaultdict(float))
    entry[1 << start][start] = 1.0
    out: dict[int, float] = defaultdict(float)
    by_size: dict[int, list[int]] = defaultdict(list)
    by_size[1].append(1 << start)
    seen = {1 << start}
    for k in range(1, n + 1):
        for visited in by_size.get(k, []):
            cells = [c for c in range(n) if visited >> c & 1]
            pos_index = {c: i for i, c in enumerate(cells)}
            q = np.zeros((len(cells), len(cells)))
            for c in cells:
                for d in range(4):
                    nxt = neighbours[c, d]
                    if law[c, d] > 0 and nxt in pos_index:
                        q[pos_index[c], pos_index[nxt]] += law[c, d]
            a = np.zeros(len(cells))
            for c, mass in entry.pop(visited).items():
                a[pos_index[c]] = mass
            visits = np.linalg.solve((np.eye(len(cells)) - q).T, a)
            for c in cells:
                for d in range(4):
                    nxt = int(neighbours[c, d])
                    p = visits[pos_index[c]] * law[c, d]
                    if p <= 0 or nxt in pos_index or nxt in forbidden:
                        continue
                    grown = visited | (1 << nxt)
                    if nxt == goal:
                        out[grown] += p
                        continue
                    entry[grown][nxt] += p
                    if grown not in seen:
                        seen.add(grown)
                        by_size[k + 1].append(grown)
    return dict(out)


def memory_likelihood(memory: np.ndarray, start: int, goal: int, carved: int, config: WorldConfig) -> float:
    """``P(observed cells | goal, carved set)``, straight from the generator's cell rules."""
    flat = memory.reshape(-1)
    ps, po, pos = config.path_slippery_prob, config.open_prob, config.open_slippery_prob
    out = 1.0
    for x in np.nonzero(flat != UNKNOWN)[0]:
        x, tile = int(x), int(flat[x])
        if x == goal:
            p = float(tile == GOAL)
        elif x == start:
            p = float(tile == EMPTY)
        elif carved >> x & 1:
            p = {EMPTY: 1 - ps, SLIPPERY: ps}.get(tile, 0.0)
        else:
            p = {EMPTY: po * (1 - pos), SLIPPERY: po * pos, WALL: 1 - po}.get(tile, 0.0)
        out *= p
        if out == 0:
            break
    return out


def exact_posterior(memory: np.ndarray, start: tuple[int, int], config: WorldConfig,
                    levels: Sequence[float]) -> np.ndarray:
    """(5, H, W) exact per-cell class probabilities (goal channel: the goal posterior)."""
    memory = np.asarray(memory)
    size = memory.shape[0]
    n = size * size
    s = start[0] * size + start[1]
    prior = goal_prior(size, tuple(levels), config.goal_anywhere_at_full_randomness).mean(0)
    forbidden = frozenset(int(x) for x in np.nonzero(memory.reshape(-1) == WALL)[0])
    ps, po, pos = config.path_slippery_prob, config.open_prob, config.open_slippery_prob
    probs = np.zeros((NUM_CHANNELS, n))
    total = 0.0
    for g in range(n):
        if g == s or prior[g] == 0:
            continue
        for carved, p in final_sets(size, s, g, config, forbidden).items():
            w = prior[g] * p * memory_likelihood(memory, s, g, carved, config)
            if w == 0:
                continue
            total += w
            on = np.array([carved >> x & 1 for x in range(n)], dtype=bool)
            cell = np.zeros((NUM_CHANNELS, n))
            cell[EMPTY] = np.where(on, 1 - ps, po * (1 - pos))
            cell[SLIPPERY] = np.where(on, ps, po * pos)
            cell[WALL] = np.where(on, 0.0, 1 - po)
            cell[:, g] = 0.0
            cell[GOAL, g] = 1.0
            cell[:, s] = 0.0
            cell[EMPTY, s] = 1.0
            probs += w * cell
    if total == 0:
        raise ValueError("the memory has probability 0 under the generator")
    probs /= total
    flat = memory.reshape(-1)
    known = np.nonzero(flat != UNKNOWN)[0]
    probs[:, known] = 0.0
    probs[flat[known], known] = 1.0
    return probs.reshape(NUM_CHANNELS, size, size)
