"""World model ``unet``: per-cell class probabilities and a goal posterior from one U-Net forward.

``predict`` returns a :class:`~prism_plan.contracts.interfaces.MapHypothesis` with

* ``probs`` (5 x H x W): the factorised belief of :mod:`worldmodels.unet.belief`
  (known cells one-hot, goal channel = goal posterior, fifth channel 0);
* ``tiles``: known cells as remembered; every unknown cell its most likely
  class among empty, wall and slippery; exactly one goal -- the known one, or
  the most likely unknown cell;
* ``samples`` (K x H x W, ``unet.samples``; none when 0): complete maps drawn
  from the factorisation with the ``rng`` given -- the goal cell from the goal
  posterior, then every other unknown cell independently from its class
  distribution given it is not the goal.

The network is deterministic (``stochastic = False``); only samples use the
rng.  ``predict_batch`` runs one forward for all views and draws each view's
samples from its own rng exactly as ``predict`` would.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from prism_plan.core.encoding import encode_input, input_channels
from prism_plan.core.sensing import SensorConfig
from prism_plan.files import checkpoint_provenance
from prism_plan.contracts.interfaces import MapHypothesis, PluginContext, View
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN
from worldmodels.unet.belief import TILE_CLASSES, class_probs
from worldmodels.unet.checkpoints import checkpoint_path, load_checkpoint
from worldmodels.unet.config import UNetConfig, unet_config
from worldmodels.unet.network import UNet


def hard_tiles(probs: np.ndarray, memory: np.ndarray) -> np.ndarray:
    """The most likely map: argmax of empty/wall/slippery per unknown cell, one goal, memory overlaid."""
    tiles = np.where(memory == UNKNOWN, probs[:TILE_CLASSES].argmax(0) + EMPTY, memory).astype(np.int64)
    if not (memory == GOAL).any() and (memory == UNKNOWN).any():
        score = np.where(memory == UNKNOWN, probs[GOAL], -np.inf)
        tiles[np.unravel_index(int(np.argmax(score)), memory.shape)] = GOAL
    return tiles


def draw_samples(probs: np.ndarray, memory: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` complete maps (k, H, W) from the factorised belief; memory written over each."""
    h, w = memory.shape
    unknown = memory == UNKNOWN
    goal_seen = bool((memory == GOAL).any())
    tile = probs[:TILE_CLASSES].astype(np.float64)
    tile = tile / np.clip(tile.sum(0, keepdims=True), 1e-30, None)  # p(class | not goal)
    cdf = np.cumsum(tile, axis=0)
    u = rng.random((k, h, w))
    drawn = (u[:, None] > cdf[None, :-1]).sum(1).astype(np.int64) + EMPTY
    out = np.where(unknown[None], drawn, memory[None])
    if not goal_seen and unknown.any():
        post = np.where(unknown, probs[GOAL], 0.0).astype(np.float64).ravel()
        goals = rng.choice(h * w, size=k, p=post / post.sum())
        out.reshape(k, -1)[np.arange(k), goals] = GOAL
    return out


class UNetWorldModel:
    """One trained U-Net checkpoint."""

    name = "unet"
    stochastic = False
    overlay_source = "memory"

    def __init__(self, net: UNet, cfg: UNetConfig | None = None, *, lidar: bool = False,
                 meta: dict[str, Any] | None = None) -> None:
        self.net = net.eval()
        self.cfg = cfg or UNetConfig()
        self.lidar = lidar
        self.meta = meta or {}
        self.provenance: dict[str, Any] = {}

    @classmethod
    def load(cls, path: str | Path, config: Any = None) -> UNetWorldModel:
        """Load ``path`` (a seed-<k>.safetensors) for a root ``Config`` (default: the paper's)."""
        lidar = SensorConfig().lidar if config is None else config.sensors.lidar
        net, meta, sha = load_checkpoint(path, input_channels(lidar))
        model = cls(net, UNetConfig() if config is None else unet_config(config), lidar=lidar, meta=meta)
        model.provenance = checkpoint_provenance(path, "U-Net", sha256=sha, steps_done=meta.get("steps_done"))
        return model

    @staticmethod
    def checkpoint_selections() -> list[str]:
        """Every shipped ``[unet] checkpoints`` selection: each family set, then general, then paper."""
        from worldmodels.unet.selection import GENERAL, PAPER, shipped

        names = list(shipped())
        return [n for n in names if n not in (GENERAL, PAPER)] + [n for n in (GENERAL, PAPER) if n in names]

    @staticmethod
    def check_selection(selection: str, source: str, size: int) -> object:
        """The checkpoint folder ``selection`` names for a run on ``source`` at ``size``; one error if none."""
        from worldmodels.unet.selection import resolve

        return resolve(selection, source, size)

    @classmethod
    def from_context(cls, ctx: PluginContext) -> UNetWorldModel:
        """Checkpoint ``estimate + 1`` of the ``[unet] checkpoints`` selection (:mod:`worldmodels.unet.selection`)."""
        from worldmodels.unet.selection import checkpoint_folder

        return cls.load(checkpoint_path(checkpoint_folder(ctx.config), ctx.estimate + 1), ctx.config)

    @torch.no_grad()
    def probabilities(self, memory: np.ndarray, observation: np.ndarray,
                      lidar: np.ndarray | None = None) -> np.ndarray:
        """(N, 5, H, W) class probabilities for N snapshots (N, H, W), one forward."""
        memory = np.asarray(memory)
        x = np.stack([encode_input(memory[i], observation[i], None if lidar is None or not self.lidar
                                   else lidar[i]) for i in range(len(memory))])
        logits = self.net(torch.from_numpy(x))
        return class_probs(logits, torch.from_numpy(memory.astype(np.int64))).numpy()

    def _hypothesis(self, probs: np.ndarray, memory: np.ndarray, rng: np.random.Generator) -> MapHypothesis:
        samples = draw_samples(probs, memory, self.cfg.samples, rng) if self.cfg.samples else None
        return MapHypothesis(tiles=hard_tiles(probs, memory), probs=probs.astype(np.float32),
                             info={"model": self.name}, samples=samples)

    def predict(self, view: View, rng: np.random.Generator) -> MapHypothesis:
        return self.predict_batch([view], [rng])[0]

    def predict_batch(self, views: Sequence[View], rngs: Sequence[np.random.Generator]) -> list[MapHypothesis]:
        """One forward per grid shape for all ``views``; view i draws its samples from ``rngs[i]``."""
        out: list[MapHypothesis | None] = [None] * len(views)
        by_shape: dict[tuple[int, int], list[int]] = {}
        for i, v in enumerate(views):
            by_shape.setdefault(tuple(v.memory.shape), []).append(i)
        for idx in by_shape.values():
            memory = np.stack([views[i].memory for i in idx])
            obs = np.stack([views[i].observation for i in idx])
            lidar = None
            if self.lidar:
                lidar = np.stack([views[i].lidar for i in idx])
            probs = self.probabilities(memory, obs, lidar)
            for j, i in enumerate(idx):
                out[i] = self._hypothesis(probs[j], memory[j], rngs[i])
        return out  # type: ignore[return-value]
