"""The paper's generator and discriminator (Supplemental Materials, GAN Architecture and Training).

Generator: flatten (C, H, W) -> Linear(C*H*W, 128) + sigmoid; concatenate N(0, 1)
noise (32) -> Linear(160, 256) + sigmoid -> Linear(256, 5*H*W) -> logits (5, H, W).
Discriminator: flatten (5, H, W) -> Linear(500, 128) + sigmoid + dropout 0.3 ->
Linear(128, 64) + sigmoid + dropout 0.3 -> Linear(64, 1) logit.

Parameters are kept as plain tensors in ``x @ w + b`` layout (``w`` is
in x out) under fixed names, so one seed's weights (``Generator``, the plain
module) and ``K`` seeds stacked along a leading axis (the batched ensemble, which
runs every layer as one ``torch.baddbmm``) are the same numbers.  Initialisation
is PyTorch's ``nn.Linear`` default, U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for
weights and biases, drawn from an explicit ``torch.Generator``.
"""

from __future__ import annotations

import itertools
import math

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from prism_plan.core.tiles import NUM_CHANNELS
from worldmodels.gan.config import GANConfig

GEN_NAMES = ("w1", "b1", "w2", "b2", "w3", "b3")


def generator_shapes(cfg: GANConfig, in_channels: int, size: int) -> dict[str, tuple[int, int]]:
    """Parameter shapes (in x out; biases 1 x out) of one generator."""
    d_in, d_out = in_channels * size * size, NUM_CHANNELS * size * size
    return {"w1": (d_in, cfg.embed_dim), "b1": (1, cfg.embed_dim),
            "w2": (cfg.embed_dim + cfg.noise_dim, cfg.decoder_dim), "b2": (1, cfg.decoder_dim),
            "w3": (cfg.decoder_dim, d_out), "b3": (1, d_out)}


def discriminator_shapes(cfg: GANConfig, size: int) -> dict[str, tuple[int, int]]:
    dims = (NUM_CHANNELS * size * size, *cfg.disc_hidden, 1)
    shapes = {}
    for i, (a, b) in enumerate(itertools.pairwise(dims), start=1):
        shapes[f"w{i}"], shapes[f"b{i}"] = (a, b), (1, b)
    return shapes


def init_params(shapes: dict[str, tuple[int, int]], gen: torch.Generator) -> dict[str, Tensor]:
    """nn.Linear's default init, in a fixed order, from ``gen``."""
    out = {}
    for name, shape in shapes.items():
        layer = name[1:]
        fan_in = shapes[f"w{layer}"][0]
        bound = 1.0 / math.sqrt(fan_in)
        out[name] = (torch.rand(shape, generator=gen) * 2.0 - 1.0) * bound
    return out


def generator_forward(p: dict[str, Tensor], x: Tensor, z: Tensor) -> Tensor:
    """Logits, flat (…, 5*H*W).  Stacked (K, B, ·) inputs use baddbmm; (B, ·) use addmm."""
    mm = torch.baddbmm if x.dim() == 3 else torch.addmm
    return generator_head(p, mm(p["b1"], x, p["w1"]), z)


def generator_head(p: dict[str, Tensor], pre1: Tensor, z: Tensor) -> Tensor:
    """The generator after its first linear layer: ``pre1`` is x @ w1 + b1."""
    mm = torch.baddbmm if pre1.dim() == 3 else torch.addmm
    h = torch.sigmoid(pre1)
    h = torch.sigmoid(mm(p["b2"], torch.cat((h, z), dim=-1), p["w2"]))
    return mm(p["b3"], h, p["w3"])


def sparse_first_layer(p: dict[str, Tensor], active: Tensor, pad: int) -> Tensor:
    """x @ w1 + b1 for stacked binary inputs given as active positions (exact; the inputs are 0/1).

    ``active`` (K, B, L) holds, per sample, the flat indices of its ones offset by
    ``k * d_in`` into the stacked weight, padded with ``pad`` (a position that is
    never active: the always-zero fifth channel).  About 6 % of the inputs are
    ones, so summing their weight rows (embedding_bag) replaces the dense product
    and its weight gradient.
    """
    k, b, length = active.shape
    w1 = p["w1"]
    rows = F.embedding_bag(active.reshape(k * b, length), w1.reshape(-1, w1.shape[-1]), mode="sum",
                           padding_idx=pad)
    return rows.view(k, b, -1) + p["b1"]


def discriminator_forward(p: dict[str, Tensor], maps: Tensor, masks: tuple[Tensor, ...] | None) -> Tensor:
    """Real/fake logit (…, 1) of flat maps; ``masks`` are the scaled dropout masks (None: eval)."""
    h = maps
    n_layers = len([k for k in p if k.startswith("w")])
    mm = torch.baddbmm if maps.dim() == 3 else torch.addmm
    for i in range(1, n_layers):
        h = torch.sigmoid(mm(p[f"b{i}"], h, p[f"w{i}"]))
        if masks is not None:
            h = h * masks[i - 1]
    return mm(p[f"b{n_layers}"], h, p[f"w{n_layers}"])


class Generator(nn.Module):
    """One generator (the plain, single-model path and inference)."""

    def __init__(self, cfg: GANConfig, in_channels: int, size: int,
                 gen: torch.Generator | None = None) -> None:
        super().__init__()
        self.in_channels, self.size = in_channels, size
        shapes = generator_shapes(cfg, in_channels, size)
        init = init_params(shapes, gen or torch.Generator().manual_seed(0))
        for name in GEN_NAMES:
            self.register_parameter(name, nn.Parameter(init[name]))

    def params(self) -> dict[str, Tensor]:
        return {n: getattr(self, n) for n in GEN_NAMES}

    def forward(self, x: Tensor, z: Tensor) -> Tensor:
        """(B, C, H, W) input and (B, noise) noise -> (B, 5, H, W) logits."""
        flat = generator_forward(self.params(), x.flatten(1), z)
        return flat.view(x.shape[0], NUM_CHANNELS, self.size, self.size)


class Discriminator(nn.Module):
    """One discriminator (the plain path)."""

    def __init__(self, cfg: GANConfig, size: int, gen: torch.Generator | None = None) -> None:
        super().__init__()
        shapes = discriminator_shapes(cfg, size)
        self.names = tuple(shapes)
        init = init_params(shapes, gen or torch.Generator().manual_seed(0))
        for name in self.names:
            self.register_parameter(name, nn.Parameter(init[name]))

    def params(self) -> dict[str, Tensor]:
        return {n: getattr(self, n) for n in self.names}

    def forward(self, maps: Tensor, masks: tuple[Tensor, ...] | None = None) -> Tensor:
        return discriminator_forward(self.params(), maps.flatten(1), masks)


def count_parameters(shapes: dict[str, tuple[int, int]]) -> int:
    return sum(a * b for a, b in shapes.values())
