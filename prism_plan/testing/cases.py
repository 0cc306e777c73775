"""The small cases :mod:`prism_plan.testing` runs plug-ins on, and its two stand-in partners.

Cases are few and small (a check runs over every registered plug-in in the test
suite): generated worlds at three randomness levels, two hand-drawn maps that
are not square (a plug-in without ``supports_size`` claims every shape), one map
whose goal is walled off, and views taken along a walk of the agent.  A check of
a planner needs a world model to run episodes with, and a check of a world
model needs a planner: :class:`MemoryModel` and :class:`BreadthFirstPlanner`
are the simplest honest ones, written here so that the core imports no plug-in.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from prism_plan.core.dynamics import legal_move
from prism_plan.contracts.interfaces import MapHypothesis, View
from prism_plan.core.connectivity import MOVES
from prism_plan.core.memory import Memory, nearest_unknown_to_centre
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL, Cell
from prism_plan.core.worlds import WorldConfig, protocol_world

__all__ = ["BreadthFirstPlanner", "Case", "GoalGuessModel", "MemoryModel", "bfs_path", "known_cases", "render", "walk_views"]

#: Base seed of the check's generated worlds (a run's protocol seed plays no part in a check).
CASE_SEED = 20_260_101
LEVELS = (0.0, 0.5, 1.0)
_CHARS = {UNKNOWN: "?", EMPTY: ".", WALL: "#", SLIPPERY: "~", GOAL: "G"}
_CODES = {ch: code for code, ch in _CHARS.items()}


@dataclass(frozen=True)
class Case:
    """A fully known map, a start and a goal; ``reachable`` says whether a path exists."""

    tiles: np.ndarray
    start: Cell
    goal: Cell
    reachable: bool
    label: str


def parse(rows: Sequence[str]) -> np.ndarray:
    return np.array([[_CODES[ch] for ch in row] for row in rows], dtype=np.int64)


def render(tiles: np.ndarray, start: Cell | None = None, goal: Cell | None = None,
           marks: np.ndarray | None = None) -> str:
    """A map as text rows (``S`` start, ``G`` goal, ``*`` marked cells), for the examples in errors."""
    lines = []
    for r, row in enumerate(np.asarray(tiles)):
        chars = []
        for c, code in enumerate(row):
            ch = _CHARS.get(int(code), "!")
            if marks is not None and marks[r, c]:
                ch = "*"
            if (r, c) == tuple(start or (-1, -1)):
                ch = "S"
            chars.append(ch)
        lines.append("  " + "".join(chars))
    return "\n".join(lines) + (f"\n  start {tuple(start)}, goal {tuple(goal)}" if start is not None else "")


_DRAWN = [
    (["..#...",
      "..#.#.",
      "~.#.#.",
      "....#G",
      ".####."], (0, 0), (3, 5)),
    (["...~...",
      ".#####.",
      "...G#..",
      "#.###.~"], (3, 1), (2, 3)),
]
_WALLED = (["...#.",
            "...#.",
            "####.",
            ".....",
            "..#G#"], (0, 0), (4, 3))  # the goal is sealed off


def known_cases(size: int, world: WorldConfig | None = None, episodes: int = 2) -> list[Case]:
    """Generated worlds of side ``size`` at :data:`LEVELS`, the drawn maps and the walled-off goal."""
    cfg = world or WorldConfig(size=size)
    if cfg.size != size or cfg.source != "generated":
        from dataclasses import replace
        cfg = replace(cfg, size=size, source="generated", map="", scenarios="")
    out = []
    for level in LEVELS:
        for e in range(episodes):
            w = protocol_world(level, e, CASE_SEED, cfg)
            out.append(Case(w.tiles, w.start, w.goal, True, f"generated {size}x{size}, level {level}, case {e}"))
    for i, (rows, start, goal) in enumerate(_DRAWN):
        out.append(Case(parse(rows), start, goal, True, f"drawn map {i + 1}"))
    rows, start, goal = _WALLED
    out.append(Case(parse(rows), start, goal, False, "walled-off goal"))
    return out


def _moves(tiles: np.ndarray, cell: Cell, connectivity: int):
    r, c = cell
    for dr, dc in MOVES[connectivity]:
        nxt = (r + dr, c + dc)
        if legal_move(tiles, cell, nxt):  # unknown cells are passable, corners are not cut
            yield nxt


def bfs_path(tiles: np.ndarray, start: Cell, goal: Cell, connectivity: int = 4) -> list[Cell] | None:
    """A fewest-moves path (unknown cells passable), first-found on ties; None when none exists."""
    parent: dict[Cell, Cell | None] = {tuple(start): None}
    queue = deque([tuple(start)])
    while queue:
        cell = queue.popleft()
        if cell == tuple(goal):
            path = [cell]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])
            return path[::-1]
        for nxt in _moves(tiles, cell, connectivity):
            if nxt not in parent:
                parent[nxt] = cell
                queue.append(nxt)
    return None


class BreadthFirstPlanner:
    """The check's partner planner for world models: fewest moves on the overlaid map."""

    name = "breadth-first (check partner)"
    connectivities = (4, 8)

    def __init__(self, connectivity: int = 4) -> None:
        self.connectivity = connectivity

    @classmethod
    def from_context(cls, context) -> BreadthFirstPlanner:
        return cls(context.config.world.connectivity)

    def plan(self, tiles, start, goal, costs=None):
        return bfs_path(np.asarray(tiles), start, goal, self.connectivity)


class MemoryModel:
    """The check's partner world model for planners and policies: the memory is the hypothesis."""

    name = "memory (check partner)"
    stochastic = False

    def predict(self, view: View, rng: np.random.Generator) -> MapHypothesis:
        return MapHypothesis(tiles=np.array(view.memory, copy=True))


class GoalGuessModel(MemoryModel):
    """The check's partner world model for planners: the memory, with the goal guessed at the unknown
    cell nearest the centre until it is seen, so that the planner plans at every step, across unknown
    ground (with the memory alone it would plan only in the last steps, next to the seen goal)."""

    name = "memory with a guessed goal (check partner)"

    def predict(self, view: View, rng: np.random.Generator) -> MapHypothesis:
        tiles = np.array(view.memory, copy=True)
        if not (tiles == GOAL).any():
            cell = nearest_unknown_to_centre(tiles)
            if cell is not None:
                tiles[cell] = GOAL
        return MapHypothesis(tiles=tiles)


def walk_views(case: Case, sensors: SensorConfig, connectivity: int = 4, steps: int = 6) -> list[View]:
    """The views an agent gets walking the first ``steps`` moves of a shortest path (arrays read-only)."""
    path = bfs_path(case.tiles, case.start, case.goal, connectivity) or [case.start]
    memory = Memory(case.tiles.shape)
    rng = np.random.default_rng(0)
    views = []
    for i, pos in enumerate(path[:steps + 1]):
        obs = sense(case.tiles, pos, sensors, rng)
        memory.update(obs)
        arrays = [memory.tiles.copy(), obs.tiles, obs.visible, obs.lidar]
        for a in arrays:
            if a is not None:
                a.flags.writeable = False
        views.append(View(memory=arrays[0], observation=arrays[1], visible=arrays[2], lidar=arrays[3],
                          position=pos, visits=tuple(path[:i + 1]), step=i))
    return views


def writable_copy(view: View) -> View:
    """The view with writable copies of its arrays (to find a plug-in that writes into its inputs)."""
    def copy(a):
        return None if a is None else np.array(a, copy=True)
    return View(memory=copy(view.memory), observation=copy(view.observation), visible=copy(view.visible),
                lidar=copy(view.lidar), position=view.position, visits=view.visits, step=view.step)


def same_view(a: View, b: View) -> bool:
    return all((x is None and y is None) or (x is not None and y is not None and np.array_equal(x, y))
               for x, y in ((a.memory, b.memory), (a.observation, b.observation), (a.visible, b.visible),
                            (a.lidar, b.lidar)))


def goal_count(tiles: np.ndarray) -> int:
    return int((np.asarray(tiles) == GOAL).sum())

