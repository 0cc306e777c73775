"""The path record planners return, and the harness's validation of any path."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from prism_plan.core.connectivity import SQRT2, check_connectivity
from prism_plan.core.tiles import DEFAULT_COSTS, WALL, Cell, TraversalCosts


@dataclass(frozen=True)
class Path:
    """A cell path from start to goal, both inclusive (4- or 8-connected), and its cost."""

    cells: list[Cell]
    cost: float
    #: Free-form planner diagnostics (expansions, solve time, ...).
    info: dict = field(default_factory=dict, compare=False)

    def __len__(self) -> int:
        return len(self.cells)

    @property
    def moves(self) -> int:
        return len(self.cells) - 1


class InvalidPathError(ValueError):
    """A planner returned something that is not a usable path."""


def path_cost(tiles: np.ndarray, cells: Sequence[Cell], costs: TraversalCosts = DEFAULT_COSTS) -> float:
    """Traversal cost of a path: the entry cost of every cell after the first.

    A diagonal step costs √2 times the entry cost of the cell it enters (see
    :mod:`prism_plan.core.connectivity`); a 4-connected path has none.
    """
    if len(cells) < 2:
        return 0.0
    # The entry costs of the path's cells only (costs.grid of the whole map is O(H x W) per call).
    rows, cols = zip(*cells[1:])
    entry = costs.grid(np.asarray(tiles)[list(rows), list(cols)])
    total = 0.0
    prev = cells[0]
    for (r, c), step in zip(cells[1:], entry):
        if r != prev[0] and c != prev[1]:
            step = step * SQRT2
        total += step
        prev = (r, c)
    return float(total)


def validate_path(
    candidate: object,
    tiles: np.ndarray,
    start: Cell,
    goal: Cell | None,
    costs: TraversalCosts = DEFAULT_COSTS,
    connectivity: int = 4,
) -> Path:
    """Check a planner's answer and return it as a :class:`Path`.

    Accepts a :class:`Path` or any sequence of ``(row, col)`` pairs.  Raises
    :class:`InvalidPathError` saying what is wrong: not a sequence of pairs,
    empty, wrong start or end (``goal=None``: any end cell), a jump that is not
    one move of the given ``connectivity`` (4, the paper's, or 8), a diagonal
    that cuts a wall's corner, a cell out of bounds, or a wall cell.
    """
    cells = check_path(candidate, tiles, start, goal, connectivity)
    return Path(cells=cells, cost=path_cost(tiles, cells, costs),
                info=candidate.info if isinstance(candidate, Path) else {})


def check_path(candidate: object, tiles: np.ndarray, start: Cell, goal: Cell | None,
               connectivity: int = 4) -> list[Cell]:
    """:func:`validate_path`'s checks alone: the path's cells, or :class:`InvalidPathError`.

    The navigation loop needs only the cells (it takes the first move), not the cost.
    """
    connectivity = check_connectivity(connectivity)
    raw = candidate.cells if isinstance(candidate, Path) else candidate
    if isinstance(raw, (str, bytes)) or not isinstance(raw, Sequence):
        raise InvalidPathError(f"expected a Path or a sequence of (row, col), got {type(candidate).__name__}")
    cells: list[Cell] = []
    for i, item in enumerate(raw):
        try:
            r, c = item
            cell = (int(r), int(c))
        except (TypeError, ValueError):
            raise InvalidPathError(f"element {i} is {item!r}, not a (row, col) pair") from None
        if cell != (r, c):
            raise InvalidPathError(f"element {i} is {item!r}, not an integer cell")
        cells.append(cell)
    if not cells:
        raise InvalidPathError("path is empty")
    if cells[0] != tuple(start):
        raise InvalidPathError(f"path starts at {cells[0]}, not at the agent's cell {tuple(start)}")
    if goal is not None and cells[-1] != tuple(goal):
        raise InvalidPathError(f"path ends at {cells[-1]}, not at the goal {tuple(goal)}")
    h, w = tiles.shape
    for i, (r, c) in enumerate(cells):
        if not (0 <= r < h and 0 <= c < w):
            raise InvalidPathError(f"cell {i} {(r, c)} is out of bounds for a {h}x{w} grid")
        if tiles[r, c] == WALL:
            raise InvalidPathError(f"cell {i} {(r, c)} is a wall")
        if not i:
            continue
        pr, pc = cells[i - 1]
        dr, dc = abs(r - pr), abs(c - pc)
        if connectivity == 4 or dr + dc < 2:
            if dr + dc != 1:
                raise InvalidPathError(f"step {i - 1}->{i} {cells[i - 1]}->{(r, c)} is not one "
                                       f"{connectivity}-connected move")
        elif dr != 1 or dc != 1:
            raise InvalidPathError(f"step {i - 1}->{i} {cells[i - 1]}->{(r, c)} is not one 8-connected move")
        else:
            for corner in ((pr, c), (r, pc)):
                if tiles[corner] == WALL:
                    raise InvalidPathError(f"step {i - 1}->{i} {cells[i - 1]}->{(r, c)} cuts the corner "
                                           f"of the wall {corner}")
    return cells
