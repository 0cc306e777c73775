"""Tile codes, traversal costs and grid moves: defined once, used everywhere.

The codes are the paper's (Supplemental Materials, Memory Representation):
unknown -1, empty 0, wall 1, slippery 2, goal 3.  Unknown appears only in the
agent's memory, never in a true world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UNKNOWN = -1
EMPTY = 0
WALL = 1
SLIPPERY = 2
GOAL = 3

#: Known tile classes, in one-hot channel order.
KNOWN_TILES = (EMPTY, WALL, SLIPPERY, GOAL)

#: The paper encodes memory "into five channels ... with unknown cells
#: represented as all-zero vectors".  Four known classes fill channels 0-3; the
#: fifth channel (index 4, "unknown") is therefore always zero in inputs and
#: targets.  A generator may still put probability mass on it; an argmax there is
#: read as EMPTY (see ``decode_classes``).  This is documented in the README.
NUM_CHANNELS = 5
UNKNOWN_CHANNEL = 4

Cell = tuple[int, int]

#: The four moves in the paper's exploration order: east, west, south, north.
EAST: Cell = (0, 1)
WEST: Cell = (0, -1)
SOUTH: Cell = (1, 0)
NORTH: Cell = (-1, 0)
EXPLORATION_ORDER: tuple[Cell, ...] = (EAST, WEST, SOUTH, NORTH)
#: Action order of the DQN's four outputs (paper: north, south, east, west).
ACTIONS: tuple[Cell, ...] = (NORTH, SOUTH, EAST, WEST)


@dataclass(frozen=True)
class TraversalCosts:
    """Cost of entering a cell of each type (paper: slippery 3.0, all else 1.0)."""

    empty: float = 1.0
    """Cost of entering an empty cell (paper: 1.0; every cost must be >= 1.0, for A*'s heuristic)."""
    slippery: float = 3.0
    """Cost of entering a slippery cell (paper: 3.0; MovingAI's optimal lengths need 1.0)."""
    goal: float = 1.0
    """Cost of entering the goal cell (paper: 1.0)."""
    #: Unknown cells are passable for the planner: the paper's A* filters only
    #: walls and out-of-bounds cells, and charges "1.0 for all other tile types".
    unknown: float = 1.0

    def __post_init__(self) -> None:
        for name in ("empty", "slippery", "goal", "unknown"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value >= 1.0):
                raise ValueError(
                    f"traversal cost {name}={value!r} must be a number >= 1.0 "
                    "(A*'s Manhattan heuristic is admissible only for costs >= 1)"
                )

    def grid(self, tiles: np.ndarray) -> np.ndarray:
        """Per-cell entry cost as a float array; walls are ``inf``."""
        table = np.array([self.unknown, self.empty, np.inf, self.slippery, self.goal])
        return table[np.asarray(tiles, dtype=np.int64) + 1]


DEFAULT_COSTS = TraversalCosts()


def in_bounds(cell: Cell, shape: tuple[int, int]) -> bool:
    r, c = cell
    return 0 <= r < shape[0] and 0 <= c < shape[1]


def neighbours(cell: Cell, shape: tuple[int, int]) -> list[Cell]:
    """In-bounds 4-neighbours in exploration order (E, W, S, N)."""
    r, c = cell
    out = []
    for dr, dc in EXPLORATION_ORDER:
        nxt = (r + dr, c + dc)
        if in_bounds(nxt, shape):
            out.append(nxt)
    return out


def decode_classes(class_index: np.ndarray) -> np.ndarray:
    """Map one-hot channel indices (0-4) to tile codes; channel 4 reads as EMPTY."""
    idx = np.asarray(class_index)
    return np.where(idx == UNKNOWN_CHANNEL, EMPTY, idx).astype(np.int64)
