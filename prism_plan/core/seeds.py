"""Seed derivation: one base seed, an independent stream per purpose and key.

Every (condition, estimate, level, episode) gets its own seed, so results do
not depend on which conditions run together, in what order, or on how many
workers run them.  Worlds depend only on (level, episode): every condition and
estimate sees the same held-out cases, as in the paper.  Training and
evaluation use disjoint streams (different tags in the spawn key).
"""

from __future__ import annotations

import zlib
from functools import lru_cache

import numpy as np

#: Stream tags.  Distinct tags give statistically independent streams.
WORLD = "world"
AGENT = "agent"
WORLDMODEL_EVAL = "worldmodel-eval"
GAN_TRAIN = "gan-train"
UNET_TRAIN = "unet-train"
DQN_TRAIN = "dqn-train"


def _key(part: str | float) -> int:
    if isinstance(part, str):
        return zlib.crc32(part.encode("utf-8"))
    if isinstance(part, float):
        return int(round(part * 1_000_000))
    return int(part)


def derive_seed(base: int, *parts: str | float) -> int:
    """A 63-bit seed for ``parts`` (strings, ints, or floats such as a randomness level)."""
    seq = np.random.SeedSequence(entropy=int(base), spawn_key=tuple(_key(p) for p in parts))
    return int(seq.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


@lru_cache(maxsize=8192)  # a unit asks twice per episode: for its world and for its row
def world_seed(base: int, randomness: float, episode: int) -> int:
    return derive_seed(base, WORLD, float(randomness), episode)


def agent_seed(base: int, condition: str, estimate: int, randomness: float, episode: int) -> int:
    return derive_seed(base, AGENT, condition, estimate, float(randomness), episode)


def rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)
