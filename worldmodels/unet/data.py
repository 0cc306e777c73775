"""Training data, generated fresh for every batch: the true world and one snapshot of what the agent knows.

Each example: a randomness level drawn uniformly from the protocol's levels, a
world from :func:`prism_plan.core.worlds.generate_world`, the agent at the start
sensing with the run's sensors, then ``m`` moves (``m`` uniform in
0..``explore_steps_max``; ``m = 0`` is the start-only view) sensing after each,
by one of three walks (shares ``unet.walk_weights``):

* ``random`` -- a uniformly chosen non-wall neighbour (the GAN's training walk);
* ``fallback`` -- the navigation loop's seeded history-avoiding explorer
  (history 20), the walk the Table 2 snapshots use;
* ``seek`` -- what a planning agent does: head for a guessed goal (drawn from
  the generator's goal prior at a random level, redrawn when reached or seen
  to be a wall), taking the neighbour that most reduces the Manhattan distance,
  a random neighbour with probability 0.2.  Walls the agent cannot enter stop
  it as they stop the real agent.

The walk does not stop at the goal (snapshots with the goal seen train the
tile head only).  The input is the paper's encoding of memory and the current
view (:func:`prism_plan.core.encoding.encode_input`, 10 or 12 channels).  Batch
``step`` of seed ``k`` is drawn with ``derive_seed(base, UNET_TRAIN, k, "batch",
step)``, so a resumed run sees exactly the batches of an uninterrupted one,
and no batch shares a stream with the Table 2 or navigation worlds.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np

from prism_plan.core.encoding import encode_input
from prism_plan.core.exploration import Explorer
from prism_plan.core.memory import Memory
from prism_plan.core.seeds import UNET_TRAIN, derive_seed
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.tiles import WALL, Cell, neighbours
from prism_plan.core.worlds import WorldConfig, generate_world, place_goal
from worldmodels.unet.config import UNetConfig

WALKS = ("random", "fallback", "seek")


@dataclass
class Batch:
    """inputs (N, C, H, W) float32; truth (N, H, W) int64 tile codes; memory (N, H, W) int64."""

    inputs: np.ndarray
    truth: np.ndarray
    memory: np.ndarray


def _walk(tiles: np.ndarray, start: Cell, moves: int, kind: str, rng: np.random.Generator,
          randomness_levels: tuple[float, ...], world: WorldConfig):
    """Every position of the walk, start first (it ends early only where no move is possible)."""
    pos = start
    yield pos
    explorer = Explorer(random.Random(int(rng.integers(2**63)))) if kind == "fallback" else None
    size = tiles.shape[0]
    target = None
    for _ in range(moves):
        valid = [c for c in neighbours(pos, tiles.shape) if tiles[c] != WALL]
        if not valid:
            return
        if explorer is not None:
            explorer.record(pos)
            nxt = explorer.choose(tiles, pos)
        elif kind == "seek" and rng.random() >= 0.2:
            while target is None or target == pos or tiles[target] == WALL:
                level = float(randomness_levels[int(rng.integers(len(randomness_levels)))])
                target = place_goal(size, level, rng, world.goal_anywhere_at_full_randomness)
            dist = [abs(c[0] - target[0]) + abs(c[1] - target[1]) for c in valid]
            best = [c for c, d in zip(valid, dist) if d == min(dist)]
            nxt = best[int(rng.integers(len(best)))]
        else:
            nxt = valid[int(rng.integers(len(valid)))]
        if nxt is None:
            return
        pos = nxt
        yield pos


def make_batch(n: int, rng: np.random.Generator, cfg: UNetConfig, levels: tuple[float, ...],
               world: WorldConfig | None = None, sensors: SensorConfig | None = None) -> Batch:
    """``n`` fresh examples drawn with ``rng``."""
    world, sensors = world or WorldConfig(), sensors or SensorConfig()
    weights = np.asarray(cfg.walk_weights, dtype=float)
    weights = weights / weights.sum()
    inputs, truth, memories = [], [], []
    for _ in range(n):
        level = float(levels[int(rng.integers(len(levels)))])
        w = generate_world(world.size, level, rng, world)
        kind = WALKS[int(rng.choice(len(WALKS), p=weights))]
        moves = int(rng.integers(cfg.explore_steps_max + 1))
        memory = Memory(w.tiles.shape)
        obs = None
        for pos in _walk(w.tiles, w.start, moves, kind, rng, levels, world):
            obs = sense(w.tiles, pos, sensors, rng)
            memory.update(obs)
        inputs.append(encode_input(memory.tiles, obs.tiles, obs.lidar))
        truth.append(w.tiles)
        memories.append(memory.tiles.copy())
    return Batch(np.stack(inputs).astype(np.float32), np.stack(truth), np.stack(memories))


def batch_seed(base: int, seed: int, step: int) -> int:
    return derive_seed(base, UNET_TRAIN, int(seed), "batch", int(step))


__all__ = ["WALKS", "Batch", "batch_seed", "make_batch"]
