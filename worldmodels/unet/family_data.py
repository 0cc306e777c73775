"""Training batches from world families (:mod:`prism_plan.core.families`), drawn from their train split only.

``prism-plan train unet --worlds rooms,maze --size 32`` trains on these in place
of the paper's generator (:mod:`worldmodels.unet.data`, unchanged).  Each example:

* a family uniform over the listed ones, a level uniform over the five, and a
  world seed uniform over the family's **train** seed range; the world is
  :func:`prism_plan.core.families.draw` with that seed's generator, so a training
  world is by construction never a validation or test world;
* the agent at the start, with the goal cell in memory from the first step when
  the goal is given (``goal_known``, as a MovingAI query and the navigation loop
  of a goal-known world do), sensing with the run's sensors after each of ``m``
  moves, ``m`` uniform in 0..``explore_steps_max * size / 10`` (the unet
  setting is sized for the paper's 10 x 10 worlds; a 32 x 32 episode walks
  three times as far);
* one of three walks (shares ``unet.walk_weights``): ``random`` and
  ``fallback`` as on paper worlds, and ``seek``, which heads for the goal --
  the true one when it is given, else a guessed free-looking cell -- either
  greedily by Manhattan distance (as a memory-only planner does until a wall
  stops it) or down the true distance field (as an agent with a good model
  does), each with a random move with probability 0.2.

Everything is drawn from the batch generator, so a batch is a function of
(base seed, checkpoint seed, step) and resumed runs see the same batches.
"""

from __future__ import annotations

import random
from collections import deque
from dataclasses import dataclass

import numpy as np

from prism_plan.core.encoding import encode_input
from prism_plan.core.exploration import Explorer
from prism_plan.core.families import LEVELS, check_size, draw, family, world_rng
from prism_plan.core.memory import Memory
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.tiles import GOAL, WALL, Cell, neighbours
from worldmodels.unet.config import UNetConfig
from worldmodels.unet.data import WALKS, Batch

RANDOM_MOVE = 0.2


@dataclass(frozen=True)
class FamilyData:
    """What a family-trained checkpoint was trained on (written to its sidecar)."""

    families: tuple[str, ...]
    size: int
    goal_known: bool = True
    split: str = "train"

    def __post_init__(self) -> None:
        if not self.families:
            raise ValueError("--worlds names no family; accepted: a comma-separated list of family names")
        for name in self.families:
            family(name)
        check_size(self.size)

    def meta(self) -> dict:
        return {"families": list(self.families), "size": self.size, "split": self.split,
                "goal_known": self.goal_known, "levels": list(LEVELS),
                "seed_ranges": {f: [family(f).splits.of(self.split).start, family(f).splits.of(self.split).stop]
                                for f in self.families}}


def distance_field(tiles: np.ndarray, goal: Cell) -> np.ndarray:
    """4-connected BFS moves from every cell to ``goal`` (-1: unreachable or wall)."""
    h, w = tiles.shape
    dist = np.full((h, w), -1, dtype=np.int64)
    dist[goal] = 0
    queue = deque([goal])
    while queue:
        r, c = queue.popleft()
        for nr, nc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if 0 <= nr < h and 0 <= nc < w and dist[nr, nc] < 0 and tiles[nr, nc] != WALL:
                dist[nr, nc] = dist[r, c] + 1
                queue.append((nr, nc))
    return dist


def _walk(tiles: np.ndarray, start: Cell, goal: Cell, moves: int, kind: str, rng: np.random.Generator,
          goal_known: bool):
    """Every position of the walk, start first."""
    pos = start
    yield pos
    explorer = Explorer(random.Random(int(rng.integers(2**63)))) if kind == "fallback" else None
    field = distance_field(tiles, goal) if kind == "seek" and goal_known and rng.random() < 0.5 else None
    target = goal if goal_known else None
    for _ in range(moves):
        valid = [c for c in neighbours(pos, tiles.shape) if tiles[c] != WALL]
        if not valid:
            return
        if explorer is not None:
            explorer.record(pos)
            nxt = explorer.choose(tiles, pos)
        elif kind == "seek" and rng.random() >= RANDOM_MOVE:
            while target is None or target == pos:
                target = (int(rng.integers(tiles.shape[0])), int(rng.integers(tiles.shape[1])))
            score = [field[c] if field is not None else abs(c[0] - target[0]) + abs(c[1] - target[1])
                     for c in valid]
            best = [c for c, d in zip(valid, score) if d == min(score)]
            nxt = best[int(rng.integers(len(best)))]
        else:
            nxt = valid[int(rng.integers(len(valid)))]
        if nxt is None:
            return
        pos = nxt
        yield pos


def make_family_batch(n: int, rng: np.random.Generator, cfg: UNetConfig, data: FamilyData,
                      sensors: SensorConfig | None = None) -> Batch:
    """``n`` fresh examples from ``data``'s families, drawn with ``rng`` (train-split worlds only)."""
    sensors = sensors or SensorConfig()
    weights = np.asarray(cfg.walk_weights, dtype=float)
    weights = weights / weights.sum()
    max_moves = round(cfg.explore_steps_max * data.size / 10)
    inputs, truth, memories = [], [], []
    for _ in range(n):
        name = data.families[int(rng.integers(len(data.families)))]
        level = LEVELS[int(rng.integers(len(LEVELS)))]
        seeds = family(name).splits.of(data.split)
        seed = int(rng.integers(seeds.start, seeds.stop))
        w = draw(name, data.size, level, world_rng(name, data.size, level, seed))
        kind = WALKS[int(rng.choice(len(WALKS), p=weights))]
        moves = int(rng.integers(max_moves + 1))
        memory = Memory(w.tiles.shape)
        if data.goal_known:
            memory.tiles[w.goal] = GOAL
        obs = None
        for pos in _walk(w.tiles, w.start, w.goal, moves, kind, rng, data.goal_known):
            obs = sense(w.tiles, pos, sensors, rng)
            memory.update(obs)
        inputs.append(encode_input(memory.tiles, obs.tiles, obs.lidar))
        truth.append(w.tiles)
        memories.append(memory.tiles.copy())
    return Batch(np.stack(inputs).astype(np.float32), np.stack(truth), np.stack(memories))


__all__ = ["FamilyData", "distance_field", "make_family_batch"]
