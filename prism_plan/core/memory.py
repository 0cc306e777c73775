"""The agent's persistent memory: overwrite on sight, never forget (Memory Module)."""

from __future__ import annotations

import numpy as np

from prism_plan.core.hypothesis import MapHypothesis
from prism_plan.core.sensing import Observation
from prism_plan.core.tiles import EMPTY, GOAL, NUM_CHANNELS, UNKNOWN, Cell


class Memory:
    """An H×W integer map, -1 where never seen."""

    def __init__(self, shape: tuple[int, int]) -> None:
        self.tiles = np.full(shape, UNKNOWN, dtype=np.int64)

    def update(self, observation: Observation) -> None:
        self.tiles[observation.visible] = observation.tiles[observation.visible]

    @property
    def known(self) -> np.ndarray:
        return self.tiles != UNKNOWN

    def goal_cells(self) -> list[Cell]:
        return goal_cells(self.tiles)


def goal_cells(tiles: np.ndarray) -> list[Cell]:
    """Every goal cell of a map, in row-major order."""
    flat = np.flatnonzero(tiles == GOAL)
    width = tiles.shape[1]
    return [(int(i) // width, int(i) % width) for i in flat]


def nearest_unknown_to_centre(memory: np.ndarray) -> Cell | None:
    """The unknown cell nearest the centre cell ``(H // 2, W // 2)`` (Euclidean; row-major on ties)."""
    h, w = memory.shape
    unknown = np.argwhere(memory == UNKNOWN)
    if len(unknown) == 0:
        return None
    d2 = (unknown[:, 0] - h // 2) ** 2 + (unknown[:, 1] - w // 2) ** 2
    r, c = unknown[int(np.argmin(d2))]  # argmin keeps the first (row-major) on ties
    return int(r), int(c)


def overlay(hypothesis: np.ndarray, memory: np.ndarray) -> np.ndarray:
    """The hypothesis with every known memory cell written over it (a new array)."""
    return np.where(memory != UNKNOWN, memory, hypothesis)


def overlay_belief(hypothesis: MapHypothesis, tiles: np.ndarray, evidence: np.ndarray) -> MapHypothesis:
    """The belief a planner reads: ``tiles`` already overlaid, evidence written into probs and samples.

    Known cells become one-hot in ``probs`` (channel = tile code).  Once the goal
    is known, no unknown cell keeps goal probability (its other classes are
    renormalised), and a sample's goal elsewhere reads as empty.
    """
    known = evidence != UNKNOWN
    goal_known = bool((evidence == GOAL).any())
    probs = hypothesis.probs
    if probs is not None:
        probs = np.array(probs, dtype=np.float64, copy=True)
        if goal_known:
            probs[GOAL][~known] = 0.0
            total = probs.sum(axis=0)
            probs = np.divide(probs, total, out=np.zeros_like(probs), where=total > 0)
        onehot = np.zeros((NUM_CHANNELS, *evidence.shape))
        rows, cols = np.nonzero(known)
        onehot[evidence[rows, cols], rows, cols] = 1.0
        probs = np.where(known[None], onehot, probs)
    samples = hypothesis.samples
    if samples is not None:
        samples = np.where(known[None], evidence[None], samples)
        if goal_known:
            samples = np.where((samples == GOAL) & ~known[None], EMPTY, samples)
    return MapHypothesis(tiles=tiles, probs=probs, info=hypothesis.info, samples=samples)
