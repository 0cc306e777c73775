"""GAN world models for navigation: ``gan`` (memory + current view) and ``no-memory`` (the ablation).

Inference, as the paper describes it: encode the input, draw N(0, 1) noise,
run the generator, add Gaussian jitter (SD 0.05) to the logits, apply the hard
goal clamp when the goal is known (goal logit +1e4 on the known goal cells,
-1e4 everywhere else), take the per-cell argmax (a fifth-channel argmax reads
as empty) and overlay every known cell.  ``MapHypothesis.probs`` carries the
per-cell softmax probabilities after jitter and clamp, with known cells set to
the one-hot of what was observed (the overlay applies to probabilities too).

Noise: every draw is one ``rng.standard_normal((noise_dim + 5*H*W,), float32)``
from the episode's own NumPy generator (the ``rng`` passed in): the generator
noise, then the logit jitter.  ``predict_batch(views, rngs)`` draws from
``rngs[i]`` exactly as ``predict(views[i], rngs[i])`` would and runs one
generator forward for all views, so an episode's hypotheses never depend on
which episodes share its batch (entries agree up to float rounding of the
batched matrix products).  Backtrack resamples (the navigation loop calls
``predict`` again with the same ``rng``) get fresh noise, reproducibly.  This
replaced a ``torch.Generator`` seeded per call from ``rng``: the same model, a
different random stream, so GAN episodes differ one by one from runs made
before the change (not in distribution).

``gan.belief_samples = K > 0`` also fills ``MapHypothesis.samples`` (K x H x W):
draw 0 (the one the tiles and probs come from) and K - 1 further draws from the
same ``rng``, each read as a complete map with exactly one goal (the most
probable goal cell of that draw; every other cell its most probable non-goal
class) and the known cells written over it.  K = 0 (default) draws once.

``no-memory`` (A*+GAN without memory): "the generator receives only the current
field of view rather than accumulated spatial memory".  The same checkpoints
are used; the input is the current view's one-hot in *both* the memory slot and
the observation slot (what a robot that has only its view would hold; it is
also what the trained generator sees after its first sensing), the goal clamp
and the overlay use only the current view, and ``overlay_source =
"observation"`` tells the navigation loop that only the current view should be
overlaid (the agent has no memory to overlay).

The direct evaluation (:mod:`worldmodels.gan.evaluation`) keeps its own
``torch.Generator`` stream through :meth:`GANWorldModel.sample_probs`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from prism_plan.core.encoding import encode_input, input_channels
from prism_plan.core.sensing import SensorConfig
from prism_plan.core.worlds import WorldConfig
from prism_plan.files import checkpoint_provenance
from prism_plan.contracts.interfaces import MapHypothesis, PluginContext, View
from prism_plan.core.tiles import GOAL, NUM_CHANNELS, UNKNOWN, decode_classes
from worldmodels.gan.checkpoints import SHIPPED_DIR, generator_path, load_generator, read_json
from worldmodels.gan.config import GANConfig
from worldmodels.gan.networks import generator_forward, generator_shapes


def clamp_goal(logits: torch.Tensor, known: np.ndarray, value: float) -> torch.Tensor:
    """Hard goal clamp on (…, 5, H, W) logits for every map in ``known`` (…, H, W) holding a goal."""
    goal = torch.from_numpy(np.asarray(known) == GOAL)
    has_goal = goal.flatten(-2).any(-1)
    if not bool(has_goal.any()):
        return logits
    logits = logits.clone()
    clamped = torch.where(goal, torch.tensor(value), torch.tensor(-value))
    g = logits[..., GOAL, :, :]
    logits[..., GOAL, :, :] = torch.where(has_goal[..., None, None], clamped, g)
    return logits


#: Names how inference draws its noise (recorded in the provenance; see the module docstring).
NOISE_STREAM = "numpy-episode-rng-v1"

#: Row ``code + 1`` is the one-hot (5 channels) of tile ``code``; unknown (-1) is all zero.
_ONE_HOT = np.vstack([np.zeros((1, NUM_CHANNELS), np.float32), np.eye(NUM_CHANNELS, dtype=np.float32)[:4]])


#: Bit weights of the five classes (class 0 highest) and, by the sum of a cell's set bits, its first class.
_CLASS_BITS = np.array([16, 8, 4, 2, 1], dtype=np.uint8)[None, :, None]
_FIRST_SET = np.array([0] + [4 - (v.bit_length() - 1) for v in range(1, 32)], dtype=np.int64)


def class_argmax(probs: np.ndarray) -> np.ndarray:
    """``probs.argmax(1)`` for (N, 5, M) arrays (the first maximal class), several times faster.

    NumPy's argmax over a short middle axis loops over every cell; here the
    maximum is one reduction and the first class equal to it one table lookup.
    Falls back to argmax where a cell has no maximum equal to itself (NaN).
    """
    equal = probs == probs.max(1, keepdims=True)
    code = (equal.view(np.uint8) * _CLASS_BITS).sum(1, dtype=np.uint8)
    if not code.all():
        return probs.argmax(1)
    return _FIRST_SET[code]


class _FastInputs:
    """The generator's input from tile codes by table lookup, with ``w1`` reordered to match.

    ``encode_input`` lays channels out channel-major (channel, cell); looking
    codes up in :data:`_ONE_HOT` gives cell-major (cell, channel) rows, so the
    memory and observation blocks of ``w1`` are permuted once to that order
    (the LiDAR block keeps its layout).  The same product up to the order of its
    float sums, without per-call one-hot loops.
    """

    def __init__(self, params: dict[str, torch.Tensor], size: int, lidar: bool) -> None:
        hw = size * size
        w1 = params["w1"]
        block = w1[: 2 * NUM_CHANNELS * hw].view(2, NUM_CHANNELS, hw, -1).permute(0, 2, 1, 3)
        w1 = torch.cat([block.reshape(2 * hw * NUM_CHANNELS, -1), w1[2 * NUM_CHANNELS * hw:]])
        self.params = dict(params, w1=w1.contiguous())
        self.hw, self.lidar = hw, lidar

    def encode(self, known: np.ndarray, obs: np.ndarray, lidar: np.ndarray | None) -> torch.Tensor:
        """(N, d_in) float32 inputs for (N, H*W) memory-slot and observation-slot codes."""
        n, hw = known.shape
        width = 2 * hw * NUM_CHANNELS + (2 * hw if self.lidar else 0)
        x = np.empty((n, width), dtype=np.float32)
        cells = x[:, :2 * hw * NUM_CHANNELS].reshape(n, 2, hw, NUM_CHANNELS)
        np.take(_ONE_HOT, known + 1, axis=0, out=cells[:, 0])
        np.take(_ONE_HOT, obs + 1, axis=0, out=cells[:, 1])
        if self.lidar:
            x[:, 2 * hw * NUM_CHANNELS:] = lidar.reshape(n, -1)
        return torch.from_numpy(x)


class GANWorldModel:
    """The paper's A*+GAN world model: one generator checkpoint."""

    name = "gan"
    stochastic = True
    #: predict_batch draws each entry's noise from its generator in list order (lockstep.draws_ahead).
    draws_in_order = True
    overlay_source = "memory"

    def __init__(self, params: dict[str, torch.Tensor], cfg: GANConfig | None = None, *,
                 lidar: bool = False, size: int = 10, meta: dict[str, Any] | None = None) -> None:
        self.cfg = cfg or GANConfig()
        self.params = {k: v.detach().to(torch.float32) for k, v in params.items()}
        self.lidar, self.size, self.meta = lidar, size, meta or {}
        self.provenance: dict[str, Any] = {}
        self._fast = _FastInputs(self.params, size, lidar)
        self._noise = np.empty((0,), dtype=np.float32)

    @classmethod
    def load(cls, path: str | Path, config: Any = None) -> GANWorldModel:
        """Load ``path`` (a seed-<k>.safetensors) for a root ``Config`` (default: the paper's)."""
        if config is None:
            lidar, size, gan_cfg = SensorConfig().lidar, WorldConfig().size, GANConfig()
        else:
            lidar, size, gan_cfg = config.sensors.lidar, config.world.size, config.gan
        shapes = generator_shapes(gan_cfg, input_channels(lidar), size)
        params, meta = load_generator(path, shapes)
        model = cls(params, gan_cfg, lidar=lidar, size=size, meta=meta)
        # What a run folder records for the episodes this model makes (see harness.check_provenance).
        model.provenance = checkpoint_provenance(
            path, "GAN generator", epochs_done=meta.get("epochs_done"),
            # Episodes made with the earlier per-call torch.Generator stream are stale.
            noise_stream=NOISE_STREAM)
        return model

    @classmethod
    def supports_size(cls, config: Any, height: int, width: int) -> bool:
        """Square grids of the size checkpoint 1 of gan.checkpoint_dir was trained on (its sidecar's
        ``size``; the shipped ones: 10x10); without a checkpoint there, ``world.size``."""
        sidecar = generator_path(config.gan.checkpoint_dir or SHIPPED_DIR, 1).with_suffix(".json")
        size = read_json(sidecar).get("size", 10) if sidecar.is_file() else config.world.size
        return height == width == size

    @classmethod
    def from_context(cls, ctx: PluginContext) -> GANWorldModel:
        """Checkpoint ``estimate + 1`` from gan.checkpoint_dir (empty: the shipped checkpoints)."""
        directory = ctx.config.gan.checkpoint_dir or SHIPPED_DIR
        return cls.load(generator_path(directory, ctx.estimate + 1), ctx.config)

    # -- what the generator sees ------------------------------------------------------
    def inputs(self, view: View) -> tuple[np.ndarray, np.ndarray]:
        """(map in the memory slot, map in the observation slot); also the known map."""
        return view.memory, view.observation

    # -- batched sampling (used by predict and the direct evaluation) --------------------
    @torch.no_grad()
    def sample_probs(self, memory: np.ndarray, observation: np.ndarray, gen: torch.Generator,
                     samples: int = 1, lidar: np.ndarray | None = None) -> torch.Tensor:
        """(samples, N, 5, H, W) probabilities for N maps (N, H, W), jitter and clamp applied."""
        memory, observation = np.asarray(memory), np.asarray(observation)
        n = memory.shape[0]
        x = np.stack([encode_input(memory[i], observation[i], None if lidar is None else lidar[i]).reshape(-1)
                      for i in range(n)])
        x = torch.from_numpy(x).unsqueeze(0).expand(samples, n, -1)
        out = []
        for s in range(samples):
            z = torch.randn((n, self.cfg.noise_dim), generator=gen)
            logits = generator_forward(self.params, x[s], z).view(n, NUM_CHANNELS, self.size, self.size)
            if self.cfg.logit_jitter > 0:
                logits = logits + self.cfg.logit_jitter * torch.randn(logits.shape, generator=gen)
            logits = clamp_goal(logits, memory, self.cfg.goal_clamp)
            out.append(torch.softmax(logits, dim=1))
        return torch.stack(out)

    def table2_outputs(self, snaps: Any, seed: int = 0, samples: int = 10) -> Any:
        """Table 2's procedure for the GAN (see :mod:`worldmodels.gan.evaluation`)."""
        from worldmodels.gan.evaluation import table2_outputs
        return table2_outputs(self, snaps, seed, samples)

    def predict(self, view: View, rng: np.random.Generator) -> MapHypothesis:
        """One hypothesis for ``view``; its noise comes from ``rng`` (see the module docstring)."""
        return self.predict_batch([view], [rng])[0]

    @torch.no_grad()
    def predict_batch(self, views: Sequence[View], rngs: Sequence[np.random.Generator]) -> list[MapHypothesis]:
        """``[predict(v, r) for v, r in zip(views, rngs)]`` with one generator forward for all views."""
        n = len(views)
        if n != len(rngs):
            raise ValueError(f"predict_batch: {n} views but {len(rngs)} generators")
        if n == 0:
            return []
        cfg, hw = self.cfg, self.size * self.size
        draws = max(1, cfg.belief_samples)
        known = np.empty((n, hw), dtype=np.int64)
        obs = np.empty((n, hw), dtype=np.int64)
        lidar = np.zeros((n, 2, hw), dtype=np.float32) if self.lidar else None
        for i, view in enumerate(views):
            k, o = self.inputs(view)
            known[i], obs[i] = k.reshape(-1), o.reshape(-1)
            if lidar is not None and view.lidar is not None:
                lidar[i] = view.lidar.reshape(2, hw)
        noise = self._noise_buffer(n * draws)
        for i, rng in enumerate(rngs):
            rng.standard_normal(dtype=np.float32, out=noise[i * draws:(i + 1) * draws])
        x = self._fast.encode(known, obs, lidar)
        if draws > 1:
            x = x.repeat_interleave(draws, dim=0)
        noise_t = torch.from_numpy(noise)
        logits = generator_forward(self._fast.params, x, noise_t[:, :cfg.noise_dim])
        if cfg.logit_jitter > 0:
            logits.add_(noise_t[:, cfg.noise_dim:], alpha=cfg.logit_jitter)
        logits = logits.view(n, draws, NUM_CHANNELS, hw)
        goal = known == GOAL
        has_goal = goal.any(1)
        if has_goal.any():
            rows = torch.from_numpy(np.flatnonzero(has_goal))
            clamped = torch.from_numpy(np.where(goal[has_goal], cfg.goal_clamp, -cfg.goal_clamp)
                                       .astype(np.float32))
            logits[rows, :, GOAL] = clamped[:, None, :]
        probs = torch.softmax(logits, dim=2).numpy()
        # Known cells: the one-hot of what was observed (the overlay applies to probabilities too),
        # written in place (the same values as a masked select, without a new array per draw).
        mask = known != UNKNOWN
        onehot = _ONE_HOT[known[mask] + 1]                      # (known cells, 5)
        cell_major = probs.transpose(0, 1, 3, 2)                # (N, draws, H*W, 5), a view
        for d in range(draws):
            cell_major[:, d][mask] = onehot
        first = probs[:, 0]
        tiles = np.where(mask, known, decode_classes(class_argmax(first) if n >= 8 else first.argmax(1)))
        size = self.size
        samples = self._samples(probs, known, mask) if cfg.belief_samples else None
        tiles = tiles.reshape(n, size, size)
        first = first.reshape(n, NUM_CHANNELS, size, size)
        if samples is not None:
            samples = samples.reshape(n, -1, size, size)
        info = {"model": self.name}
        return [MapHypothesis(tiles=tiles[i], probs=first[i], info=dict(info),
                              samples=None if samples is None else samples[i])
                for i in range(n)]

    def _noise_buffer(self, rows: int) -> np.ndarray:
        width = self.cfg.noise_dim + (NUM_CHANNELS * self.size * self.size if self.cfg.logit_jitter > 0 else 0)
        if self._noise.shape[0] < rows * width:
            self._noise = np.empty((max(rows, 2 * self._noise.shape[0] // max(width, 1)) * width,),
                                   dtype=np.float32)
        return self._noise[:rows * width].reshape(rows, width)

    def _samples(self, probs: np.ndarray, known: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """(N, K, H*W) complete maps, one goal each, from the first K draws of (N, draws, 5, H*W) probs."""
        p = probs[:, :self.cfg.belief_samples]
        goal_at = p[:, :, GOAL].argmax(-1)                      # (N, K)
        rest = p.copy()
        rest[:, :, GOAL] = -1.0
        maps = decode_classes(rest.argmax(2))                   # (N, K, H*W)
        np.put_along_axis(maps, goal_at[..., None], GOAL, axis=-1)
        return np.where(mask[:, None], known[:, None], maps)


class NoMemoryGANWorldModel(GANWorldModel):
    """A*+GAN without memory: the generator (and the overlay) see only the current field of view."""

    name = "no-memory"
    overlay_source = "observation"
    #: Table 2 scores the ablation through ``predict`` (its input is the current view only).
    table2_outputs = None

    def inputs(self, view: View) -> tuple[np.ndarray, np.ndarray]:
        return view.observation, view.observation
