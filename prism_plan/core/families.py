"""World families: five kinds of procedural worlds beyond the paper's generator, each with named levels.

The paper evaluates on one procedural distribution only and names that as its
limit.  A *family* is a documented generator of square worlds (sizes 8..256)
whose five levels mean something in it; they stand for the protocol's five
randomness levels 0, 0.25, 0.5, 0.75 and 1 (see :data:`LEVELS`).  Each family
loosely follows a map kind of the MovingAI / MAPF benchmarks:

* ``rooms`` -- a k x k grid of rooms separated by one-cell walls; every pair of
  neighbouring rooms that a random spanning tree joins has a one-cell door, the
  others one with probability 1/2 (loops), like room-32-32-4.  Level: rooms per side.
* ``maze`` -- a perfect maze (randomised depth-first search) with corridors
  ``w`` cells wide and walls one cell thick, like maze-32-32-4.  Level: the width.
* ``random`` -- every cell a wall independently with probability ``d``, like
  random-32-32-20 and POGEMA's random maps.  Level: the density.
* ``warehouse`` -- a border aisle, then a regular grid of 2 x L shelf blocks
  with one-cell aisles between rows and two-cell cross aisles between columns;
  the grid's phase is random and each block is missing with probability 0.1.
  Level: the shelf length L.
* ``caves`` -- a cellular automaton: fill at ``p``, four rounds of the 4-5 rule
  (a wall stays a wall with >= 4 wall neighbours of 8, a floor turns wall with
  >= 5; off-grid counts as wall), then only the largest 4-connected cavern is
  kept.  Level: the fill (0.45 is the classic value, level 0.5).

Where a level's parameter does not fit a small world it is clipped to what fits
(:func:`parameters`), so every size 8..256 draws at every level.

Worlds hold only empty and wall tiles plus the goal tile (no slippery cells:
the benchmark maps have none).  Start and goal are drawn uniformly among the
free cells with the passed generator; a pair without a 4-connected path (BFS)
is redrawn, at most :data:`PAIR_TRIES` times per map and :data:`MAP_TRIES`
maps.  A family world is a function of (family, size, level, seed):
:func:`world_rng` derives the generator, and :class:`Splits` says which seeds
train, validate and test.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from prism_plan.core.connectivity import bfs_moves
from prism_plan.core.seeds import derive_seed
from prism_plan.core.tiles import EMPTY, GOAL, WALL
from prism_plan.core.worlds import World

#: The protocol's five randomness levels; on a family each stands for one parameter value.
LEVELS: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)
MIN_SIZE, MAX_SIZE = 8, 256
PAIR_TRIES, MAP_TRIES = 200, 50
#: Stream tag of family worlds (beside prism_plan.core.seeds' tags).
FAMILY_WORLD = "family-world"


@dataclass(frozen=True)
class Splits:
    """Disjoint seed ranges of one family: ``train`` for learning, ``validation`` for choosing, ``test`` for rows.

    A world's seed enters :func:`world_rng` with the family, size and level, so a
    seed names a different world in every family; the ranges are disjoint within
    one family, and training draws only from ``train``, so no test world is ever
    seen in training, in any family.
    """

    train: range = range(100_000_000)
    validation: range = range(100_000_000, 100_100_000)
    test: range = range(200_000_000, 200_100_000)

    NAMES = ("train", "validation", "test")

    def __post_init__(self) -> None:
        ranges = [self.train, self.validation, self.test]
        for i, a in enumerate(ranges):
            for b in ranges[i + 1:]:
                if a.start < b.stop and b.start < a.stop:
                    raise ValueError(f"splits overlap: {a} and {b}")

    def of(self, split: str) -> range:
        if split not in self.NAMES:
            raise ValueError(f"split {split!r} is not one of: {', '.join(self.NAMES)}")
        return getattr(self, split)

    def split_of(self, seed: int) -> str | None:
        """The split that holds ``seed`` (``None``: none does)."""
        return next((name for name in self.NAMES if int(seed) in self.of(name)), None)


@dataclass(frozen=True)
class FamilySpec:
    """One family: its generator, the parameter its levels set, and what each level means."""

    name: str
    parameter: str
    values: tuple[float, ...]
    """The parameter at levels 0, 0.25, 0.5, 0.75, 1 (before clipping to the size)."""
    meaning: str
    generate: Callable[[int, float, np.random.Generator], np.ndarray]
    """(size, parameter value, rng) -> bool array, True where a wall stands."""
    fit: Callable[[int, float], float]
    """(size, value) -> the value clipped to what fits that size."""
    splits: Splits = Splits()

    @property
    def doc(self) -> str:
        return (self.generate.__doc__ or "").strip()


# -- the generators: each returns a wall mask ---------------------------------------------------
def _random(size: int, density: float, rng: np.random.Generator) -> np.ndarray:
    """I.i.d. obstacles: each cell a wall with probability ``density``."""
    return rng.random((size, size)) < density


def _spans(size: int, parts: int) -> list[tuple[int, int]]:
    """``parts`` intervals [lo, hi) of near-equal length tiling 0..size with one-cell gaps between them."""
    free = size - (parts - 1)
    cuts = [round(i * free / parts) for i in range(parts + 1)]
    return [(cuts[i] + i, cuts[i + 1] + i) for i in range(parts)]


def _rooms(size: int, per_side: float, rng: np.random.Generator) -> np.ndarray:
    """A k x k grid of rooms; one-cell walls; a door (one cell) between rooms a spanning tree joins, and
    between any other neighbours with probability 1/2."""
    k = int(per_side)
    spans = _spans(size, k)
    walls = np.zeros((size, size), dtype=bool)
    for _lo, hi in spans[:-1]:
        walls[hi, :] = True
        walls[:, hi] = True
    edges = [((r, c), (r, c + 1)) for r in range(k) for c in range(k - 1)]
    edges += [((r, c), (r + 1, c)) for r in range(k - 1) for c in range(k)]
    order = rng.permutation(len(edges))
    parent = {(r, c): (r, c) for r in range(k) for c in range(k)}

    def root(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for i in order:  # Kruskal on random order: a uniform-ish random spanning tree, plus loops
        a, b = edges[i]
        joined = root(a) != root(b)
        if joined:
            parent[root(a)] = root(b)
        if joined or rng.random() < 0.5:
            if a[0] == b[0]:  # side by side: a door in the vertical wall at column spans[a[1]].hi
                lo, hi = spans[a[0]]
                walls[int(rng.integers(lo, hi)), spans[a[1]][1]] = False
            else:
                lo, hi = spans[a[1]]
                walls[spans[a[0]][1], int(rng.integers(lo, hi))] = False
    return walls


def _maze(size: int, width: float, rng: np.random.Generator) -> np.ndarray:
    """A perfect maze by randomised depth-first search: cells ``w`` x ``w`` at pitch ``w + 1``, one-cell walls;
    cells that do not fit at the right and bottom edges stay wall."""
    w = int(width)
    pitch = w + 1
    m = (size + 1) // pitch
    walls = np.ones((size, size), dtype=bool)
    for r in range(m):
        for c in range(m):
            walls[r * pitch:r * pitch + w, c * pitch:c * pitch + w] = False
    seen = np.zeros((m, m), dtype=bool)
    stack = [(int(rng.integers(m)), int(rng.integers(m)))]
    seen[stack[0]] = True
    while stack:
        r, c = stack[-1]
        nxt = [(r + dr, c + dc) for dr, dc in ((-1, 0), (1, 0), (0, 1), (0, -1))
               if 0 <= r + dr < m and 0 <= c + dc < m and not seen[r + dr, c + dc]]
        if not nxt:
            stack.pop()
            continue
        nr, nc = nxt[int(rng.integers(len(nxt)))]
        seen[nr, nc] = True
        if nr != r:  # knock out the wall row between the two cells, over the corridor's width
            walls[max(r, nr) * pitch - 1, c * pitch:c * pitch + w] = False
        else:
            walls[r * pitch:r * pitch + w, max(c, nc) * pitch - 1] = False
        stack.append((nr, nc))
    return walls


def _warehouse(size: int, length: float, rng: np.random.Generator) -> np.ndarray:
    """2 x L shelf blocks inside a one-cell border aisle: one-cell aisles between block rows, two-cell
    cross aisles between block columns, a random phase, each block missing with probability 0.1."""
    length = int(length)
    walls = np.zeros((size, size), dtype=bool)
    pitch_r, pitch_c = 3, length + 2
    # the phase never pushes the first block past the grid (a small world keeps one block)
    r0 = 1 + int(rng.integers(min(pitch_r, size - 3)))
    c0 = 1 + int(rng.integers(min(pitch_c, size - length - 1)))
    for r in range(r0, size - 1 - 2 + 1, pitch_r):
        for c in range(c0, size - 1 - length + 1, pitch_c):
            if rng.random() >= 0.1:
                walls[r:r + 2, c:c + length] = True
    return walls


def _caves(size: int, fill: float, rng: np.random.Generator) -> np.ndarray:
    """Cellular-automaton caverns: fill, four rounds of the 4-5 rule (off-grid counts as wall), then every
    cell outside the largest 4-connected cavern becomes wall."""
    walls = rng.random((size, size)) < fill
    for _ in range(4):
        padded = np.pad(walls, 1, constant_values=True).astype(np.int8)
        around = sum(padded[1 + dr:1 + dr + size, 1 + dc:1 + dc + size]
                     for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc)
        walls = np.where(walls, around >= 4, around >= 5)
    labels = components(~walls)
    if labels.max() > 0:
        counts = np.bincount(labels.ravel())
        counts[0] = 0
        walls = labels != int(np.argmax(counts))
    return walls


def components(free: np.ndarray) -> np.ndarray:
    """4-connected components of ``free``: labels 1..n, 0 on blocked cells."""
    labels = np.zeros(free.shape, dtype=np.int64)
    h, w = free.shape
    n = 0
    for r0, c0 in zip(*np.nonzero(free)):
        if labels[r0, c0]:
            continue
        n += 1
        labels[r0, c0] = n
        queue = deque([(int(r0), int(c0))])
        while queue:
            r, c = queue.popleft()
            for nr, nc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
                if 0 <= nr < h and 0 <= nc < w and free[nr, nc] and not labels[nr, nc]:
                    labels[nr, nc] = n
                    queue.append((nr, nc))
    return labels


FAMILIES: dict[str, FamilySpec] = {spec.name: spec for spec in (
    FamilySpec("rooms", "rooms per side", (2, 3, 4, 6, 8), "more, smaller rooms: more doors to find",
               _rooms, lambda size, k: min(k, (size + 1) // 3)),
    FamilySpec("maze", "corridor width", (5, 4, 3, 2, 1), "narrower corridors: more junctions and dead ends",
               _maze, lambda size, w: max(1, min(w, (size + 1) // 3 - 1))),
    FamilySpec("random", "obstacle density", (0.10, 0.15, 0.20, 0.25, 0.30),
               "denser obstacles: longer detours", _random, lambda size, d: d),
    FamilySpec("warehouse", "shelf length", (2, 4, 6, 8, 10), "longer shelves: longer detours around them",
               _warehouse, lambda size, n: max(1, min(n, size - 4))),
    FamilySpec("caves", "fill fraction", (0.40, 0.425, 0.45, 0.475, 0.50),
               "more initial fill: narrower, more winding caverns", _caves, lambda size, p: p),
)}


def family(name: str) -> FamilySpec:
    if name not in FAMILIES:
        raise ValueError(f"world family {name!r} is unknown; accepted: {', '.join(FAMILIES)}")
    return FAMILIES[name]


def check_size(size: object) -> int:
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not MIN_SIZE <= int(size) <= MAX_SIZE:
        raise ValueError(f"world size {size!r} is not accepted; accepted: an integer {MIN_SIZE}..{MAX_SIZE}")
    return int(size)


def level_index(level: object) -> int:
    for i, value in enumerate(LEVELS):
        if isinstance(level, (int, float, np.floating)) and not isinstance(level, bool) and abs(level - value) < 1e-9:
            return i
    raise ValueError(f"family level {level!r} is not accepted; accepted: {', '.join(str(v) for v in LEVELS)}")


def parameters(name: str, size: int, level: float) -> float:
    """The value of the family's parameter at ``level`` on a ``size`` x ``size`` world (clipped to fit)."""
    spec = family(name)
    return spec.fit(check_size(size), spec.values[level_index(level)])


def draw(name: str, size: int, level: float, rng: np.random.Generator) -> World:
    """One world of family ``name``: tiles (empty, wall, one goal), start and goal joined by a path."""
    spec, value = family(name), parameters(name, size, level)
    size = int(size)
    for _ in range(MAP_TRIES):
        walls = spec.generate(size, value, rng)
        free = np.flatnonzero(~walls)
        if free.size < 2:
            continue
        tiles = np.where(walls, WALL, EMPTY).astype(np.int64)
        for _ in range(PAIR_TRIES):
            a, b = rng.choice(free.size, size=2, replace=False)
            start, goal = divmod(int(free[a]), size), divmod(int(free[b]), size)
            if bfs_moves(tiles, start, goal, 4, WALL) > 0:
                tiles[goal] = GOAL
                return World(tiles=tiles, start=start, goal=goal, randomness=float(LEVELS[level_index(level)]))
    raise RuntimeError(f"family {name!r} drew no solvable world at size {size}, level {level} "
                       f"in {MAP_TRIES} maps x {PAIR_TRIES} start/goal pairs")


def world_rng(name: str, size: int, level: float, seed: int) -> np.random.Generator:
    """The generator of world ``seed`` of (family, size, level): one independent stream each."""
    family(name)
    return np.random.default_rng(derive_seed(0, FAMILY_WORLD, name, check_size(size),
                                             float(LEVELS[level_index(level)]), int(seed)))


def split_world(name: str, size: int, level: float, split: str, index: int) -> World:
    """World ``index`` of a split: the world of seed ``splits.<split>.start + index``."""
    seeds = family(name).splits.of(split)
    if not 0 <= int(index) < len(seeds):
        raise ValueError(f"{split} split of {name!r} holds {len(seeds)} seeds; index {index} is outside it")
    return draw(name, size, level, world_rng(name, size, level, seeds[int(index)]))


__all__ = ["FAMILIES", "LEVELS", "FamilySpec", "Splits", "components", "draw", "family", "parameters",
           "split_world", "world_rng"]
