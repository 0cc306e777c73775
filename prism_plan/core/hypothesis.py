"""What the agent knows and what a world model believes: the records plug-ins exchange with the loop.

:class:`View` is everything the agent knows at one step; :class:`MapHypothesis` is a world
model's belief about the whole map.  They live in the core because memory builds and overlays
them; the plug-in protocols that consume them are in :mod:`prism_plan.contracts.interfaces`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prism_plan.core.tiles import Cell

__all__ = ["MapHypothesis", "View"]


@dataclass(frozen=True)
class View:
    """Everything the agent knows at one step; handed to world models and policies (arrays read-only)."""

    memory: np.ndarray            # H×W int, -1 where unknown
    observation: np.ndarray       # H×W int, the current field of view, -1 outside it
    visible: np.ndarray           # H×W bool, the current field of view
    lidar: np.ndarray | None      # 2×H×W float (free-ray, hit) or None when LiDAR is off
    position: Cell
    visits: Sequence[Cell]        # every cell stood on so far this episode, in order
    step: int

    @property
    def shape(self) -> tuple[int, int]:
        return self.memory.shape  # type: ignore[return-value]


@dataclass(frozen=True)
class MapHypothesis:
    """A world model's belief: a full tile map, optionally with probabilities and samples.

    ``probs`` (5×H×W float, channels as in :mod:`prism_plan.core.tiles`: empty, wall,
    slippery, goal, unknown) are per-cell class probabilities; the goal channel
    is the goal posterior (it sums to 1 over the grid when the model has one).
    ``samples`` (K×H×W int tile codes) are complete maps drawn from the belief,
    each with exactly one goal cell, for decision rules that use samples.
    ``info`` carries diagnostics (e.g. an effective sample size).

    The harness always overlays known memory cells on ``tiles`` before planning
    (and, for planners that read the belief, on ``probs`` and ``samples``): a
    hypothesis never overrides evidence.
    """

    tiles: np.ndarray
    probs: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)
    samples: np.ndarray | None = None
