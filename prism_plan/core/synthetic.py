"""Large benchmark maps made here, deterministic in a seed: rooms joined by doors, with clutter.

:func:`rooms_map` builds the 512×512-style maps that D* Lite and the A*
speed benchmarks run on (no map is downloaded).  The layout: a lattice of
square rooms ``room`` cells wide separated by one-cell walls, each wall
segment between two neighbouring rooms pierced by one to three doors, a
fraction ``clutter`` of the free cells turned into wall blocks and a fraction
``slippery`` into slippery cells.  Every cell of the result keeps a tile code
of :mod:`prism_plan.core.tiles`.
"""

from __future__ import annotations

import numpy as np

from prism_plan.core.tiles import EMPTY, SLIPPERY, WALL


def rooms_map(size: int, seed: int, room: int = 24, clutter: float = 0.12,
              slippery: float = 0.05) -> np.ndarray:
    """A ``size``×``size`` tile map of doored rooms with random wall clutter (see module doc)."""
    if size < 8 or room < 3:
        raise ValueError(f"rooms_map needs size >= 8 and room >= 3, got size={size}, room={room}")
    rng = np.random.default_rng(seed)
    tiles = np.full((size, size), EMPTY, dtype=np.int64)
    lines = list(range(room, size - 1, room + 1))
    for k in lines:
        tiles[k, :] = WALL
        tiles[:, k] = WALL
    bounds = [0, *[k + 1 for k in lines], size + 1]
    spans = [(bounds[i], bounds[i + 1] - 1) for i in range(len(bounds) - 1)]  # [lo, hi) of each room
    for k in lines:  # doors through every wall line, in every room span it crosses
        for lo, hi in spans:
            hi = min(hi, size)
            if hi - lo < 1:
                continue
            for _ in range(int(rng.integers(1, 4))):
                d = int(rng.integers(lo, hi))
                tiles[k, d] = EMPTY
                tiles[d, k] = EMPTY
    free = tiles == EMPTY
    blocks = rng.random(tiles.shape) < clutter / 4  # 2x2 blocks: about ``clutter`` of the cells
    grown = blocks.copy()
    grown[1:, :] |= blocks[:-1, :]
    grown[:, 1:] |= blocks[:, :-1]
    grown[1:, 1:] |= blocks[:-1, :-1]
    tiles[free & grown] = WALL
    tiles[(tiles == EMPTY) & (rng.random(tiles.shape) < slippery)] = SLIPPERY
    return tiles


def largest_component(tiles: np.ndarray) -> np.ndarray:
    """Boolean mask of the largest 4-connected set of non-wall cells."""
    from scipy.ndimage import label

    labels, count = label(tiles != WALL)
    if count == 0:
        return np.zeros(tiles.shape, dtype=bool)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels == int(sizes.argmax())
