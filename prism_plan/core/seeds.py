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

from prism_plan.errors import UserError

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


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """``"1-5"``, ``"1,3,5"`` or ``"1-3,7"`` -> the listed checkpoint numbers (distinct, >= 1), in order."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if lo > hi:
                    raise ValueError
                seeds.extend(range(lo, hi + 1))
            elif part:
                seeds.append(int(part))
        except ValueError:
            raise UserError(f"{option} {text!r}: expected positive integers, ranges and lists such as "
                            "'1-5' or '1,3,5'") from None
    if not seeds or min(seeds) < 1:
        raise UserError(f"{option} {text!r}: expected positive integers such as '1-5' or '1,3,5'")
    if len(set(seeds)) != len(seeds):
        raise UserError(f"{option} {text!r}: a seed is listed twice; list each once")
    return seeds
