"""What the belief planners read from a :class:`~prism_plan.contracts.interfaces.MapHypothesis`.

One place for the readings all three planners share: class probabilities from
whatever the world model supplies (its ``probs``; else the frequencies of its
``samples``), the goal distribution, which cells count as certain, complete maps
drawn from probabilities, and the cut that keeps a returned path inside what
the harness accepts (it rejects a path through a wall of the overlaid map).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import numpy as np
from scipy import ndimage

from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.core.tiles import (
    EMPTY,
    GOAL,
    KNOWN_TILES,
    NUM_CHANNELS,
    SLIPPERY,
    UNKNOWN,
    UNKNOWN_CHANNEL,
    WALL,
    Cell,
)

#: A cell whose most likely class has at least this probability counts as known.
#: Known memory cells are exactly one-hot; a model that sure is read as knowing.
CERTAIN = 1.0 - 1e-6


def check_belief(belief: MapHypothesis | None, tiles: np.ndarray) -> None:
    """Raise ValueError naming what is wrong when the belief's arrays do not fit ``tiles``."""
    if belief is None:
        return
    shape = tuple(np.shape(tiles))
    if belief.probs is not None and tuple(np.shape(belief.probs)) != (NUM_CHANNELS, *shape):
        raise ValueError(f"belief.probs has shape {np.shape(belief.probs)}; "
                         f"expected ({NUM_CHANNELS}, {shape[0]}, {shape[1]}) for these tiles")
    if belief.samples is not None:
        s = np.shape(belief.samples)
        if len(s) != 3 or tuple(s[1:]) != shape or s[0] < 1:
            raise ValueError(f"belief.samples has shape {s}; expected (K, {shape[0]}, {shape[1]}), K >= 1")


def probs_from_samples(samples: np.ndarray) -> np.ndarray:
    """Per-cell class frequencies (5×H×W) of K sampled maps; the fifth channel is zero."""
    samples = np.asarray(samples)
    out = np.zeros((NUM_CHANNELS, *samples.shape[1:]))
    for code in KNOWN_TILES:
        out[code] = (samples == code).mean(axis=0)
    return out


def belief_probs(belief: MapHypothesis | None) -> np.ndarray | None:
    """The belief's class probabilities as float64 (its ``probs``, else its samples' frequencies)."""
    if belief is None:
        return None
    if belief.probs is not None:
        return np.asarray(belief.probs, dtype=np.float64)
    if belief.samples is not None:
        return probs_from_samples(belief.samples)
    return None


def goal_distribution(probs: np.ndarray) -> np.ndarray:
    """The goal channel normalised over the grid (H×W; all zero when the channel is).

    A goal posterior already sums to one; a per-cell softmax such as the GAN's does not.
    """
    g = np.clip(probs[GOAL], 0.0, None)
    total = g.sum()
    return g / total if total > 0 else g


def certain_walls(probs: np.ndarray) -> np.ndarray:
    """Cells the belief is sure are walls (H×W bool)."""
    return probs[WALL] >= CERTAIN


def freespace_tiles(probs: np.ndarray) -> np.ndarray:
    """Certain cells as their class, every other cell UNKNOWN (-1): the freespace assumption's map."""
    known = probs.max(axis=0) >= CERTAIN
    cls = probs.argmax(axis=0)
    cls = np.where(cls == UNKNOWN_CHANNEL, EMPTY, cls)
    return np.where(known, cls, UNKNOWN).astype(np.int64)


_FOUR_CONNECTED = ndimage.generate_binary_structure(2, 1)


def reachable(passable: np.ndarray, start: Cell) -> np.ndarray:
    """Cells 4-connected to ``start`` through ``passable`` cells (H×W bool)."""
    if not passable[start]:
        return np.zeros_like(passable, dtype=bool)
    labels, _ = ndimage.label(passable, structure=_FOUR_CONNECTED)
    return labels == labels[start]


def draw_samples(probs: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """K complete maps (K×H×W tile codes) drawn from per-cell probabilities, one goal each.

    The goal cell is drawn from :func:`goal_distribution`; every other cell's class
    independently from its non-goal probabilities renormalised (the fifth channel
    reads as empty, as in :func:`prism_plan.core.tiles.decode_classes`).  Cells are
    independent given the probabilities: a drawn map need not connect start and goal.
    """
    h, w = probs.shape[1:]
    g = goal_distribution(probs).ravel()
    goals = rng.choice(h * w, size=k, p=g / g.sum()) if g.sum() > 0 else None
    rest = np.clip(np.stack([probs[EMPTY] + probs[UNKNOWN_CHANNEL], probs[WALL], probs[SLIPPERY]]), 0, None)
    mass = rest.sum(axis=0)
    rest = np.where(mass > 0, rest / np.where(mass > 0, mass, 1.0), np.array([1.0, 0.0, 0.0])[:, None, None])
    cum = np.cumsum(rest, axis=0)
    u = rng.random((k, h, w))
    codes = np.array([EMPTY, WALL, SLIPPERY])
    maps = codes[(u >= cum[0]).astype(np.intp) + (u >= cum[1])]
    if goals is not None:
        maps.reshape(k, -1)[np.arange(k), goals] = GOAL
    return maps.astype(np.int64)


def cut_at_walls(cells: Sequence[Cell], tiles: np.ndarray) -> list[Cell]:
    """``cells`` up to (not including) the first wall of ``tiles``: the part the harness accepts.

    The harness validates a path against the walls of the overlaid map but not
    where it ends, so a plan through a cell the argmax map calls a wall is
    returned up to that cell; the agent walks on and replans as it sees more.
    """
    rows = np.asarray(tiles).tolist()
    out: list[Cell] = []
    for r, c in cells:
        if rows[r][c] == WALL:
            break
        out.append((int(r), int(c)))
    return out


@cache
def flat_neighbours(h: int, w: int) -> tuple[tuple[int, ...], ...]:
    """In-bounds 4-neighbours (E, W, S, N, the exploration order) of every flat index."""
    out = []
    for i in range(h * w):
        r, c = divmod(i, w)
        out.append(tuple(r2 * w + c2 for r2, c2 in ((r, c + 1), (r, c - 1), (r + 1, c), (r - 1, c))
                         if 0 <= r2 < h and 0 <= c2 < w))
    return tuple(out)
