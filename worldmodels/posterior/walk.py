"""The generator's prior over (randomness level, goal, carved walk), as arrays.

Read off :func:`prism_plan.core.worlds.generate_world`:

* the goal is uniform on the square of half-width ``goal_offset(size, level)``
  around ``(size // 2, size // 2)`` (anywhere at full randomness when the world
  config says so), the level uniform over the protocol's levels;
* the start is uniform over the cells other than the goal (redrawn while equal),
  so a known start only rules the goal out of its own cell: ``P(start | goal)``
  is ``1 / (N - 1)`` for every other goal;
* each walk step first fixes the "toward" direction (the axis with more
  distance left, a fair coin on ties), then draws ``toward`` with probability
  ``1 - deviation_prob`` or one of the other directions uniformly, redrawing
  (with the same toward direction) while the move would leave the grid.  Given
  the goal the walk is therefore a Markov chain on cells whose step law is the
  in-grid renormalisation of that mixture, averaged over the tie coin.

Cells are indexed row-major (``r * size + c``); directions in the generator's
order north, south, east, west.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from prism_plan.core.worlds import WorldConfig, goal_offset
from worldmodels.posterior.smc import WalkTables

#: (dr, dc) of the generator's ``_DIRECTIONS``: north, south, east, west.
DIRECTIONS = np.array([(-1, 0), (1, 0), (0, 1), (0, -1)])
NORTH, SOUTH, EAST, WEST = range(4)
#: Grids with more cells than this have no cached step table (it grows as cells squared).
MAX_TABLE_CELLS = 1024


def goal_prior(size: int, levels: tuple[float, ...], anywhere_at_full: bool = True) -> np.ndarray:
    """``P(goal = cell | level)`` as an (L, N) array, one row per level."""
    out = np.zeros((len(levels), size, size))
    centre = size // 2
    for i, level in enumerate(levels):
        offset = goal_offset(size, float(level), anywhere_at_full)
        if offset is None:
            out[i] = 1.0
        else:
            lo, hi = max(0, centre - offset), min(size - 1, centre + offset)
            out[i, lo:hi + 1, lo:hi + 1] = 1.0
        out[i] /= out[i].sum()
    return out.reshape(len(levels), size * size)


def _step_law_given_toward(toward: np.ndarray, valid: np.ndarray, deviation_prob: float,
                           perpendicular_only: bool) -> np.ndarray:
    """(M, 4) move probabilities for toward directions ``toward`` (M,), off-grid moves redrawn."""
    m = len(toward)
    dirs = np.arange(4)
    is_toward = dirs[None, :] == toward[:, None]
    other = ~is_toward
    if perpendicular_only:
        other &= dirs[None, :] != (toward ^ 1)[:, None]  # N<->S, E<->W are 0<->1, 2<->3
    n_other = other.sum(1, keepdims=True)
    raw = np.where(is_toward, 1.0 - deviation_prob, 0.0) + np.where(other, deviation_prob / n_other, 0.0)
    raw = raw * valid
    total = raw.sum(1, keepdims=True)
    return np.divide(raw, total, out=np.zeros((m, 4)), where=total > 0)


def step_law(pos: np.ndarray, goal: np.ndarray, size: int, deviation_prob: float,
             perpendicular_only: bool = False) -> np.ndarray:
    """(M, 4) probability of each move from cells ``pos`` toward goals ``goal`` (cell indices).

    Rows with ``pos == goal`` are all zero (the walk has stopped).
    """
    pr, pc = np.divmod(np.asarray(pos), size)
    gr, gc = np.divmod(np.asarray(goal), size)
    dr, dc = gr - pr, gc - pc
    nr, nc = pr[:, None] + DIRECTIONS[:, 0], pc[:, None] + DIRECTIONS[:, 1]
    valid = (nr >= 0) & (nr < size) & (nc >= 0) & (nc < size)
    row_toward = np.where(dr > 0, SOUTH, NORTH)
    col_toward = np.where(dc > 0, EAST, WEST)
    by_row = _step_law_given_toward(row_toward, valid, deviation_prob, perpendicular_only)
    by_col = _step_law_given_toward(col_toward, valid, deviation_prob, perpendicular_only)
    a, b = np.abs(dr)[:, None], np.abs(dc)[:, None]
    law = np.where(a > b, by_row, np.where(a < b, by_col, 0.5 * by_row + 0.5 * by_col))
    law[(dr == 0) & (dc == 0)] = 0.0
    return law


def neighbour_table(size: int) -> np.ndarray:
    """(N, 4) neighbour cell index per direction; ``N`` (a sentinel cell) where off the grid."""
    n = size * size
    r, c = np.divmod(np.arange(n), size)
    nr, nc = r[:, None] + DIRECTIONS[:, 0], c[:, None] + DIRECTIONS[:, 1]
    valid = (nr >= 0) & (nr < size) & (nc >= 0) & (nc < size)
    return np.where(valid, nr * size + nc, n)


def walk_tables(size: int, deviation_prob: float, perpendicular_only: bool) -> tuple[np.ndarray, np.ndarray]:
    """Step law and successors for every (goal, position) state, indexed ``goal * N + pos``.

    Returns ``(probs, successor)``, both (N * N, 4).  A walk that has reached its
    goal is absorbed: its row moves to the goal itself with probability 1, so
    finished walks may keep stepping in lockstep without changing anything.
    """
    n = size * size
    if n > MAX_TABLE_CELLS:
        raise ValueError(f"the posterior world model supports grids of up to {MAX_TABLE_CELLS} cells; "
                         f"got {size}x{size}")
    goal, pos = np.divmod(np.arange(n * n), n)
    probs = step_law(pos, goal, size, deviation_prob, perpendicular_only)
    successor = np.tile(neighbour_table(size), (n, 1))
    done = pos == goal
    probs[done] = (1.0, 0.0, 0.0, 0.0)
    successor[done] = n
    successor[done, 0] = pos[done]
    return probs, successor.astype(np.intp)


@lru_cache(maxsize=4)
def _flat_tables(size: int, deviation_prob: float, perpendicular_only: bool) -> WalkTables:
    return WalkTables.from_arrays(*walk_tables(size, deviation_prob, perpendicular_only))


def tables_for(config: WorldConfig, size: int) -> WalkTables:
    """The walk tables of a world configuration, laid out for :func:`~.smc.run_smc`."""
    return _flat_tables(int(size), float(config.deviation_prob), config.deviations == "perpendicular")
