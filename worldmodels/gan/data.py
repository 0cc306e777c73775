"""Training data by the paper's procedure (Supplemental Materials, Training Data Generation).

(1) a random 10x10 world (here: at a randomness level drawn uniformly from the
protocol's five), (2) the robot at the start with vision radius 2, (3) 10-20
random exploration steps, sensing after each move, (4) the input (memory
one-hot + current-view one-hot [+ LiDAR]) and the target (one-hot true world).

Readings: a "random exploration step" moves to a uniformly chosen in-bounds
non-wall neighbour (``train_exploration = "random"``) or takes one step of the
seeded history-avoiding fallback (``"fallback"``); the walk does not stop at
the goal; the observation channels are the view from the final position.

Each block of samples (block 0 = the initial 500, block r = the r-th refresh)
has its own seed, ``derive_seed(base, GAN_TRAIN, seed, "data", r)``, so a resumed
run rebuilds exactly the dataset of an uninterrupted one.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np

from prism_plan.core.encoding import encode_input
from prism_plan.core.exploration import Explorer
from prism_plan.core.memory import Memory
from prism_plan.core.seeds import GAN_TRAIN, derive_seed
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.tiles import GOAL, WALL, neighbours
from prism_plan.core.worlds import WorldConfig, generate_world
from worldmodels.gan.config import GANConfig


@dataclass
class Samples:
    """A block of training pairs, flat: inputs (N, C*H*W) float32, targets (N, H*W) int64 classes,
    known (N, H*W) bool (cell known in memory), goal_known (N,) bool."""

    inputs: np.ndarray
    targets: np.ndarray
    known: np.ndarray
    goal_known: np.ndarray

    def __len__(self) -> int:
        return len(self.targets)

    @staticmethod
    def concat(blocks: list[Samples]) -> Samples:
        return Samples(*(np.concatenate([getattr(b, f) for b in blocks])
                         for f in ("inputs", "targets", "known", "goal_known")))


def random_walk(tiles: np.ndarray, start, steps: int, rng: np.random.Generator, mode: str):
    """Yield every position of a ``steps``-move walk from ``start`` (start first)."""
    pos = start
    yield pos
    explorer = Explorer(random.Random(int(rng.integers(2**63)))) if mode == "fallback" else None
    for _ in range(steps):
        if explorer is not None:
            explorer.record(pos)
            nxt = explorer.choose(tiles, pos)
        else:
            valid = [c for c in neighbours(pos, tiles.shape) if tiles[c] != WALL]
            nxt = valid[int(rng.integers(len(valid)))] if valid else None
        if nxt is None:
            return
        pos = nxt
        yield pos


def make_samples(n: int, rng: np.random.Generator, gan: GANConfig, levels: tuple[float, ...],
                 world: WorldConfig | None = None, sensors: SensorConfig | None = None) -> Samples:
    """``n`` training pairs drawn with ``rng``."""
    world = world or WorldConfig()
    sensors = sensors or SensorConfig()
    inputs, targets, known, goal_known = [], [], [], []
    for _ in range(n):
        level = float(levels[int(rng.integers(len(levels)))])
        w = generate_world(world.size, level, rng, world)
        memory = Memory(w.tiles.shape)
        steps = int(rng.integers(gan.explore_steps_min, gan.explore_steps_max + 1))
        obs = None
        for pos in random_walk(w.tiles, w.start, steps, rng, gan.train_exploration):
            obs = sense(w.tiles, pos, sensors, rng)
            memory.update(obs)
        inputs.append(encode_input(memory.tiles, obs.tiles, obs.lidar).reshape(-1))
        targets.append(w.tiles.reshape(-1))
        known.append(memory.known.reshape(-1))
        goal_known.append(bool((memory.tiles == GOAL).any()))
    return Samples(np.stack(inputs).astype(np.float32), np.stack(targets).astype(np.int64),
                   np.stack(known), np.array(goal_known, dtype=bool))


def block_seed(base: int, seed: int, block: int) -> int:
    return derive_seed(base, GAN_TRAIN, int(seed), "data", int(block))


def dataset_for_epoch(epoch: int, base: int, seed: int, gan: GANConfig, levels: tuple[float, ...],
                      world: WorldConfig | None = None, sensors: SensorConfig | None = None,
                      cache: list[Samples] | None = None) -> Samples:
    """The dataset seen in ``epoch`` (0-based): the initial block plus one block per refresh so far.

    Refreshes happen at the start of epochs refresh_every, 2*refresh_every, ... ``cache``
    (a list of blocks already made) is extended in place.
    """
    blocks = cache if cache is not None else []
    wanted = 1 + epoch // gan.refresh_every
    while len(blocks) < wanted:
        r = len(blocks)
        n = gan.initial_samples if r == 0 else gan.refresh_samples
        blocks.append(make_samples(n, np.random.default_rng(block_seed(base, seed, r)), gan, levels,
                                   world, sensors))
    return Samples.concat(blocks[:wanted])
