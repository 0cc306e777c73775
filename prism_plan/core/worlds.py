"""Procedural worlds: the paper's biased random walk plus random openings.

Environment Configuration: start from all walls; carve a path from a random
start to the goal with a directional bias toward the goal and a 30 % chance of a
perpendicular or backward deviation per step; carved cells turn slippery with
probability 0.1; then every remaining wall opens with probability 0.3, and 10 %
of opened cells are slippery.  The carved walk guarantees start-goal
connectivity.

Readings where the paper is silent (calibrated once on memory-only A*, see the
README): the "toward" move follows the axis with more distance left (a random
axis on ties); a deviation is uniform over the other three directions; a move
that would leave the grid is redrawn; the goal lies within a square of
half-width ``int(randomness * (size // 2 - 1))`` around the centre cell
``(size // 2, size // 2)``, and anywhere on the grid at randomness 1.0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, WALL, Cell


@dataclass(frozen=True)
class World:
    """A true world: tile codes (no unknowns), start and goal cells."""

    tiles: np.ndarray
    start: Cell
    goal: Cell
    randomness: float = 0.0

    @property
    def size(self) -> int:
        return int(self.tiles.shape[0])


@dataclass(frozen=True)
class WorldConfig:
    """World-generator parameters; defaults are the paper's."""

    size: int = 10
    """Grid side length (paper: 10)."""
    deviation_prob: float = 0.3
    """Chance that a walk step deviates (perpendicular or backward) instead of heading to the goal."""
    path_slippery_prob: float = 0.1
    """Chance that a carved path cell is slippery."""
    open_prob: float = 0.3
    """Chance that each remaining wall is opened after carving."""
    open_slippery_prob: float = 0.1
    """Chance that an opened cell is slippery."""
    deviations: str = "perpendicular-or-backward"
    """Directions a deviation may take: "perpendicular-or-backward" (the paper's text) or "perpendicular"."""
    goal_anywhere_at_full_randomness: bool = True
    """At randomness 1.0 the goal may be anywhere (the paper's text); false keeps the offset rule there too."""
    # -- the grid and where worlds come from (prism_plan.core.sources; not the paper's) ----------
    connectivity: int = 4
    """Grid moves: 4 (the paper's) or 8 (MovingAI's: diagonals cost √2, no corner cutting)."""
    source: str = "generated"
    """Where worlds come from: "generated" (the paper's generator), "movingai" (a map and its scenarios), a world family ("rooms", "maze", "random", "warehouse", "caves") or any source registered in the entry-point group prism_plan.worlds (`prism-plan list`)."""
    map: str = ""
    """source = "movingai": the .map file (relative to the config file or absolute; empty: the one the scenarios name). Without world.scenarios: a .map file or a folder of .map files of one shape, on which seeded start/goal pairs are drawn as MovingAI makes them (10 per bucket, bucket = floor(optimal length / 4); test and tune pairs disjoint; prism_plan.core.drawn_pairs)."""
    scenarios: str = ""
    """source = "movingai": the .scen file whose scenarios give every episode's start and goal (scenarios whose start is their goal are skipped, with a warning that counts them); empty: pairs drawn on world.map."""
    scenario_cap_factor: float = 4.0
    """source = "movingai": step cap = ceil(factor x the scenario's optimal length) + scenario_cap_extra."""
    scenario_cap_extra: int = 20
    """source = "movingai": the constant of the step cap (see scenario_cap_factor)."""
    scenario_goal_known: bool = True
    """source = "movingai": the agent knows the goal cell from the start (a query's goal is given; the terrain is not); false: the goal is a tile to find, as on generated worlds."""
    family_goal_known: bool = False
    """source = a world family: the agent knows the goal cell from the start; false (the paper's setting): the goal is a tile to find."""

    def __post_init__(self) -> None:
        if self.deviations not in DEVIATION_MODES:
            raise ValueError(f"world.deviations = {self.deviations!r}; accepted: {', '.join(DEVIATION_MODES)}")
        if isinstance(self.connectivity, bool) or self.connectivity not in (4, 8):
            raise ValueError(f"world.connectivity = {self.connectivity!r}; accepted: 4, 8")
        if self.source == "movingai" and not self.scenarios and not self.map:
            raise ValueError('world.source = "movingai" needs world.scenarios = "FILE.scen", or world.map = '
                             '"FILE.map" or "FOLDER" to draw start/goal pairs in buckets')


DEVIATION_MODES = ("perpendicular-or-backward", "perpendicular")


def goal_offset(size: int, randomness: float, anywhere_at_full: bool = True) -> int | None:
    """Half-width of the goal square around the centre; ``None`` means anywhere."""
    if randomness >= 1.0 and anywhere_at_full:
        return None
    return int(randomness * (size // 2 - 1))


def place_goal(size: int, randomness: float, rng: np.random.Generator,
               anywhere_at_full: bool = True) -> Cell:
    offset = goal_offset(size, randomness, anywhere_at_full)
    if offset is None:
        return int(rng.integers(size)), int(rng.integers(size))
    centre = size // 2
    lo, hi = max(0, centre - offset), min(size - 1, centre + offset)
    return int(rng.integers(lo, hi + 1)), int(rng.integers(lo, hi + 1))


def _toward(pos: Cell, goal: Cell, rng: np.random.Generator) -> Cell:
    dr, dc = goal[0] - pos[0], goal[1] - pos[1]
    if abs(dr) > abs(dc) or (abs(dr) == abs(dc) and rng.random() < 0.5):
        return (1 if dr > 0 else -1, 0)
    return (0, 1 if dc > 0 else -1)


_DIRECTIONS: tuple[Cell, ...] = ((-1, 0), (1, 0), (0, 1), (0, -1))


def generate_world(size: int, randomness: float, rng: np.random.Generator,
                   config: WorldConfig | None = None) -> World:
    """Generate one solvable world.  All randomness comes from ``rng``."""
    if not isinstance(size, (int, np.integer)) or size < 3:
        raise ValueError(f"world size must be an integer >= 3, got {size!r}")
    if not 0.0 <= randomness <= 1.0:
        raise ValueError(f"randomness must lie in [0, 1], got {randomness!r}")
    cfg = config or WorldConfig()
    size = int(size)
    tiles = np.full((size, size), WALL, dtype=np.int64)
    goal = place_goal(size, randomness, rng, cfg.goal_anywhere_at_full_randomness)
    perpendicular_only = cfg.deviations == "perpendicular"
    while True:
        start = (int(rng.integers(size)), int(rng.integers(size)))
        if start != goal:
            break

    carved = np.zeros((size, size), dtype=bool)

    def carve(cell: Cell) -> None:
        if not carved[cell]:
            carved[cell] = True
            tiles[cell] = SLIPPERY if rng.random() < cfg.path_slippery_prob else EMPTY

    pos = start
    tiles[pos] = EMPTY
    carved[pos] = True
    while pos != goal:
        toward = _toward(pos, goal, rng)
        while True:
            if rng.random() < cfg.deviation_prob:
                others = [d for d in _DIRECTIONS if d != toward
                          and not (perpendicular_only and d == (-toward[0], -toward[1]))]
                move = others[int(rng.integers(len(others)))]
            else:
                move = toward
            nxt = (pos[0] + move[0], pos[1] + move[1])
            if 0 <= nxt[0] < size and 0 <= nxt[1] < size:
                break
        pos = nxt
        carve(pos)

    for cell in zip(*np.nonzero(~carved)):
        if rng.random() < cfg.open_prob:
            tiles[cell] = SLIPPERY if rng.random() < cfg.open_slippery_prob else EMPTY
    tiles[start] = EMPTY
    tiles[goal] = GOAL
    return World(tiles=tiles, start=start, goal=goal, randomness=float(randomness))


def protocol_world(randomness: float, episode: int, base_seed: int = 0, config: WorldConfig | None = None) -> World:
    """The held-out case ``episode`` of a randomness level: the same world for every condition and estimate."""
    from prism_plan.core.seeds import world_seed

    cfg = config or WorldConfig()
    return generate_world(cfg.size, randomness, np.random.default_rng(world_seed(base_seed, randomness, episode)),
                          cfg)
