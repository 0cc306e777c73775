"""Configuration section ``[unet]``: the U-Net world model's architecture, training and inference.

The paper has no U-Net: every default here is this project's choice (issue 12), sized so
that five seeded checkpoints train in at most 20 CPU-minutes in all on a 2-core machine.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar


@dataclass(frozen=True)
class UNetConfig:
    """The ``unet`` world model (not in the paper; defaults are this project's)."""

    width: int = 16
    """Channels of the first U-Net level; each coarser level doubles them."""
    depth: int = 2
    """Number of 2x downsamplings (inputs are zero-padded to a multiple of 2**depth)."""
    steps: int = 5000
    """Optimiser steps per checkpoint, each on a freshly generated batch (the shipped checkpoints:
    5,000, about 4 CPU-minutes each; 2,000 steps left the goal head undertrained at high randomness)."""
    batch_size: int = 64
    """Worlds per batch (one exploration snapshot each)."""
    lr: float = 2e-3
    """Adam learning rate at the start; cosine decay to ``lr * lr_final_fraction``."""
    lr_final_fraction: float = 0.05
    """Learning rate at the last step, as a fraction of ``lr``."""
    goal_weight: float = 3.0
    """Weight of the goal cross-entropy beside the tile cross-entropy (1: the joint likelihood;
    3 speeds up the goal head, whose signal is one term per world against ~75 tile terms)."""
    explore_steps_max: int = 20
    """Most exploration moves before a training snapshot (the number is uniform in 0..max)."""
    walk_weights: tuple[float, ...] = (1.0, 1.0, 1.0)
    """Relative shares of the three training walks: uniform random moves, the navigation fallback
    explorer, and goal-seeking moves toward a guessed goal (see :mod:`worldmodels.unet.data`)."""
    samples: int = 16
    """Complete maps drawn per prediction for decision rules that use samples (0: none)."""
    checkpoint_every: int = 250
    """Steps between resumable training-state saves."""
    checkpoint_dir: str = ""
    """Directory of seed-<k>.safetensors checkpoints; empty = the ``checkpoints`` selection."""
    checkpoints: str = ""
    """Which shipped checkpoints: paper, general, a family name, or a folder; empty = follow the world source
    (in-family where shipped, else general where shipped, else paper; see worldmodels.unet.selection)."""

    RANGES: ClassVar[dict[str, tuple[float | None, float | None]]] = {
        "width": (1, 512), "depth": (0, 6), "steps": (1, None), "batch_size": (1, None),
        "lr": (0.0, None), "lr_final_fraction": (0.0, 1.0), "goal_weight": (0.0, None), "explore_steps_max": (0, None),
        "walk_weights": (0.0, None), "samples": (0, None), "checkpoint_every": (1, None),
    }
    PROFILES: ClassVar[dict[str, dict[str, Any]]] = {
        "quick": {"steps": 800},
        "smoke": {"steps": 6, "batch_size": 8, "width": 4, "checkpoint_every": 3},
    }

    def __post_init__(self) -> None:
        if len(self.walk_weights) != 3 or sum(self.walk_weights) <= 0:
            raise ValueError(f"unet.walk_weights = {self.walk_weights!r}: expected three non-negative "
                             "weights (random, fallback, goal-seeking) with a positive sum")


def unet_config(config: Any) -> UNetConfig:
    """The ``[unet]`` section of a root ``Config``."""
    return config.section("unet")
