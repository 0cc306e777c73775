"""Pictures of one environment state for ``render_mode="rgb_array"``: world | memory [| completed map].

Each panel is the grid at ``CELL`` pixels per cell, panels side by side with a
white gap.  Colours: empty white, wall near-black, slippery light blue, goal
green, unknown grey; the agent is a red disc on every panel, and on the world
panel the current field of view is outlined in yellow.
"""

from __future__ import annotations

import numpy as np

from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL, Cell
from prism_plan.core.worlds import World

CELL = 16
GAP = 8
COLOURS = {
    UNKNOWN: (150, 150, 150),
    EMPTY: (250, 250, 250),
    WALL: (35, 35, 45),
    SLIPPERY: (150, 200, 240),
    GOAL: (40, 170, 70),
}
AGENT = (220, 40, 40)
VIEW_EDGE = (240, 200, 0)


def _panel(tiles: np.ndarray, agent: Cell, visible: np.ndarray | None = None) -> np.ndarray:
    h, w = tiles.shape
    lut = np.zeros((5, 3), dtype=np.uint8)
    for code, colour in COLOURS.items():
        lut[code + 1] = colour
    img = np.repeat(np.repeat(lut[np.asarray(tiles, dtype=np.int64) + 1], CELL, 0), CELL, 1)
    # Thin grid lines.
    img[::CELL, :] = img[::CELL, :] * 0.8
    img[:, ::CELL] = img[:, ::CELL] * 0.8
    if visible is not None:
        for r, c in zip(*np.nonzero(visible)):
            for dr, dc, rows, cols in ((-1, 0, slice(r * CELL, r * CELL + 2), slice(c * CELL, (c + 1) * CELL)),
                                       (1, 0, slice((r + 1) * CELL - 2, (r + 1) * CELL), slice(c * CELL, (c + 1) * CELL)),
                                       (0, -1, slice(r * CELL, (r + 1) * CELL), slice(c * CELL, c * CELL + 2)),
                                       (0, 1, slice(r * CELL, (r + 1) * CELL), slice((c + 1) * CELL - 2, (c + 1) * CELL))):
                nr, nc = r + dr, c + dc
                if not (0 <= nr < h and 0 <= nc < w) or not visible[nr, nc]:
                    img[rows, cols] = VIEW_EDGE
    yy, xx = np.mgrid[:CELL, :CELL]
    disc = (yy - (CELL - 1) / 2) ** 2 + (xx - (CELL - 1) / 2) ** 2 <= (CELL * 0.35) ** 2
    r, c = agent
    img[r * CELL:(r + 1) * CELL, c * CELL:(c + 1) * CELL][disc] = AGENT
    return img


def draw(world: World, memory: np.ndarray, agent: Cell, completed: np.ndarray | None = None,
         visible: np.ndarray | None = None) -> np.ndarray:
    """(H*CELL, panels*W*CELL + gaps, 3) uint8: the true world, the memory, the completed map."""
    panels = [_panel(world.tiles, agent, visible), _panel(memory, agent)]
    if completed is not None:
        panels.append(_panel(completed, agent))
    gap = np.full((panels[0].shape[0], GAP, 3), 255, dtype=np.uint8)
    out = [panels[0]]
    for p in panels[1:]:
        out += [gap, p]
    return np.ascontiguousarray(np.concatenate(out, axis=1), dtype=np.uint8)
