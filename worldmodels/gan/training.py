"""The paper's GAN training loop, for K seeds at once (a batched ensemble) or one plain model.

Per batch: the discriminator is updated on every ``discriminator_every``-th
batch of a global counter (paper: alternating batches), with smoothed labels
(0.95 / 0.05) and instance noise on its inputs whose SD falls linearly from
0.05 at the first epoch to 0 at the last; then the generator is updated five
times, the discriminator frozen.  Adam for both (G 2e-4, D 5e-5, betas 0.5/0.999).
The dataset starts with 500 samples and gains 500 fresh ones every 100 epochs.

The ensemble stacks the K seeds' weights on a leading axis: every layer is one
``torch.baddbmm``, the loss is the sum of the per-seed losses (so each seed's
gradient is exactly its own) and Adam, being element-wise, is one fused step
over the stacked tensors.  Each seed keeps its own data, shuffles, noise,
dropout masks and initialisation, drawn from streams derived from
``(base seed, seed, purpose, epoch)``; member k therefore trains the same
weights as :class:`PlainTrainer` with seed k, up to float rounding.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor

from prism_plan.core.encoding import input_channels
from prism_plan.core.seeds import GAN_TRAIN, derive_seed
from prism_plan.core.sensing import SensorConfig
from prism_plan.core.tiles import NUM_CHANNELS, UNKNOWN_CHANNEL
from prism_plan.core.worlds import WorldConfig
from worldmodels.gan.config import GANConfig
from worldmodels.gan.data import Samples, dataset_for_epoch
from worldmodels.gan.losses import TERMS, discriminator_loss, generator_loss
from worldmodels.gan.networks import (
    Discriminator,
    Generator,
    discriminator_forward,
    discriminator_shapes,
    generator_forward,
    generator_head,
    generator_shapes,
    init_params,
    sparse_first_layer,
)


class NonFiniteLoss(RuntimeError):
    """A loss turned NaN or infinite: training stops instead of saving broken weights."""


def stream_seed(base: int, seed: int, purpose: str, *parts: int) -> int:
    return derive_seed(base, GAN_TRAIN, int(seed), purpose, *parts)


def instance_noise_sd(cfg: GANConfig, epoch: int) -> float:
    """Linear anneal from instance_noise_start (first epoch) to instance_noise_end (last)."""
    frac = epoch / max(cfg.epochs - 1, 1)
    return cfg.instance_noise_start + (cfg.instance_noise_end - cfg.instance_noise_start) * frac


def batches_per_epoch(cfg: GANConfig, epoch: int) -> int:
    n = cfg.initial_samples + cfg.refresh_samples * (epoch // cfg.refresh_every)
    return -(-n // cfg.batch_size)


def _dropout_mask(shape: tuple[int, ...], p: float, gen: torch.Generator) -> Tensor:
    return (torch.rand(shape, generator=gen) >= p).to(torch.float32) / (1.0 - p)


def draw_batch(gen: torch.Generator, cfg: GANConfig, batch: int, d_step: bool, map_dim: int) -> dict[str, Tensor]:
    """Every random number one seed uses for one batch, in a fixed order."""
    h1, h2 = cfg.disc_hidden[0], cfg.disc_hidden[1]
    u = cfg.generator_updates
    out: dict[str, Tensor] = {}
    if d_step:
        out["z_d"] = torch.randn((batch, cfg.noise_dim), generator=gen)
        out["inst_real"] = torch.randn((batch, map_dim), generator=gen)
        out["inst_fake"] = torch.randn((batch, map_dim), generator=gen)
        out["m_real1"] = _dropout_mask((batch, h1), cfg.dropout, gen)
        out["m_real2"] = _dropout_mask((batch, h2), cfg.dropout, gen)
        out["m_fake1"] = _dropout_mask((batch, h1), cfg.dropout, gen)
        out["m_fake2"] = _dropout_mask((batch, h2), cfg.dropout, gen)
    out["z_g"] = torch.randn((u, batch, cfg.noise_dim), generator=gen)
    out["m_g1"] = _dropout_mask((u, batch, h1), cfg.dropout, gen)
    out["m_g2"] = _dropout_mask((u, batch, h2), cfg.dropout, gen)
    return out


class _Data:
    """One seed's dataset as tensors (rebuilt when a refresh adds a block)."""

    def __init__(self, s: Samples, size: int) -> None:
        self.n = len(s)
        self.x = torch.from_numpy(s.inputs)
        self.t = torch.from_numpy(s.targets)
        self.known = torch.from_numpy(s.known)
        self.goal_known = torch.from_numpy(s.goal_known)
        # The discriminator's real input: the one-hot true map, channel-major like the logits.
        self.real = F.one_hot(self.t, NUM_CHANNELS).permute(0, 2, 1).reshape(self.n, -1).to(torch.float32)
        # Positions of the ones of each (binary) input, for the sparse first layer.
        if not bool(((self.x == 0) | (self.x == 1)).all()):
            raise ValueError("generator inputs must be binary for the sparse first layer")
        nnz = (self.x != 0).sum(1)
        self.length = int(nnz.max()) if self.n else 1
        order = torch.argsort((self.x == 0).to(torch.int8), dim=1, stable=True)[:, :self.length]
        valid = torch.arange(self.length).unsqueeze(0) < nnz.unsqueeze(1)
        self.active = torch.where(valid, order, torch.full_like(order, -1))

    def stacked_active(self, k: int, d_in: int, length: int, pad: int) -> Tensor:
        """Active positions offset into seed ``k``'s block of the stacked w1, padded with ``pad``."""
        a = torch.full((self.n, length), pad, dtype=torch.long)
        a[:, :self.length] = torch.where(self.active >= 0, self.active + k * d_in, torch.tensor(pad))
        return a


class _TrainerBase:
    def __init__(self, cfg: GANConfig, seeds: list[int], base_seed: int = 0,
                 levels: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0),
                 world: WorldConfig | None = None, sensors: SensorConfig | None = None) -> None:
        self.cfg, self.seeds, self.base = cfg, [int(s) for s in seeds], int(base_seed)
        self.levels = tuple(levels)
        self.world, self.sensors = world or WorldConfig(), sensors or SensorConfig()
        self.size = self.world.size
        self.in_channels = input_channels(self.sensors.lidar)
        self.hw = self.size * self.size
        self.map_dim = NUM_CHANNELS * self.hw
        self.epochs_done = 0
        self.batch_counter = 0
        self.history: list[list[dict[str, float]]] = [[] for _ in self.seeds]
        #: Wall seconds spent in training epochs, over every session of this run (None: unknown,
        #: the run resumed from a state written before this was recorded).
        self.train_time_s: float | None = 0.0
        self._blocks: list[list[Samples]] = [[] for _ in self.seeds]
        self._data: list[_Data] | None = None
        self._data_blocks = 0

    def _init_params(self, seed: int) -> tuple[dict[str, Tensor], dict[str, Tensor]]:
        gen = torch.Generator().manual_seed(stream_seed(self.base, seed, "init"))
        g = init_params(generator_shapes(self.cfg, self.in_channels, self.size), gen)
        d = init_params(discriminator_shapes(self.cfg, self.size), gen)
        return g, d

    def _datasets(self, epoch: int) -> list[_Data]:
        blocks = 1 + epoch // self.cfg.refresh_every
        if self._data is None or self._data_blocks != blocks:
            self._data = [_Data(dataset_for_epoch(epoch, self.base, s, self.cfg, self.levels,
                                                  self.world, self.sensors, cache=self._blocks[i]),
                                self.size) for i, s in enumerate(self.seeds)]
            self._data_blocks = blocks
        return self._data

    def _epoch_streams(self, epoch: int, n: int) -> tuple[np.ndarray, list[torch.Generator]]:
        perms = np.stack([np.random.default_rng(stream_seed(self.base, s, "shuffle", epoch)).permutation(n)
                          for s in self.seeds])
        gens = [torch.Generator().manual_seed(stream_seed(self.base, s, "torch", epoch)) for s in self.seeds]
        return perms, gens

    def train(self, epochs: int | None = None,
              progress: Callable[[int, list[dict[str, float]]], None] | None = None,
              checkpoint: Callable[[int], None] | None = None) -> None:
        """Train until ``epochs`` (default cfg.epochs) are done; call back after each epoch."""
        target = self.cfg.epochs if epochs is None else epochs
        while self.epochs_done < target:
            t0 = time.perf_counter()
            stats = self.train_epoch(self.epochs_done)
            if self.train_time_s is not None:
                self.train_time_s += time.perf_counter() - t0
            for i, st in enumerate(stats):
                self.history[i].append(st)
            self.epochs_done += 1
            if progress is not None:
                progress(self.epochs_done, stats)
            if checkpoint is not None and (self.epochs_done % self.cfg.checkpoint_every == 0
                                           or self.epochs_done == target):
                checkpoint(self.epochs_done)

    def train_epoch(self, epoch: int) -> list[dict[str, float]]:
        raise NotImplementedError


class EnsembleTrainer(_TrainerBase):
    """K seeds trained as one batched ensemble (stacked weights, baddbmm, one fused Adam step)."""

    def __init__(self, cfg: GANConfig, seeds: list[int], base_seed: int = 0, *,
                 fused: bool = True, sparse: bool = True, device: str | torch.device = "cpu", **kw) -> None:
        super().__init__(cfg, seeds, base_seed, **kw)
        self.sparse = sparse
        # Data and random draws are made on the CPU (the same streams on any device); the
        # stacked weights, optimiser and all batch arithmetic live on ``device``.
        self.device = dev = torch.device(device)
        inits = [self._init_params(s) for s in self.seeds]
        self.g = {n: torch.stack([gi[n] for gi, _ in inits]).to(dev).requires_grad_(True) for n in inits[0][0]}
        self.d = {n: torch.stack([di[n] for _, di in inits]).to(dev).requires_grad_(True) for n in inits[0][1]}
        betas = (cfg.beta1, cfg.beta2)
        self.opt_g = torch.optim.Adam(list(self.g.values()), lr=cfg.lr_generator, betas=betas, fused=fused)
        self.opt_d = torch.optim.Adam(list(self.d.values()), lr=cfg.lr_discriminator, betas=betas, fused=fused)

    def generator_params(self, index: int) -> dict[str, Tensor]:
        """Seed ``self.seeds[index]``'s generator, detached copies."""
        return {n: p[index].detach().cpu().clone() for n, p in self.g.items()}

    def train_epoch(self, epoch: int) -> list[dict[str, float]]:
        cfg, k_n = self.cfg, len(self.seeds)
        data = self._datasets(epoch)
        n, bsz = data[0].n, cfg.batch_size
        d_in = self.in_channels * self.hw
        pad = UNKNOWN_CHANNEL * self.hw            # an always-zero input of seed 0: never active
        if getattr(self, "_stacked_for", None) is not data:   # restack only after a refresh
            length = max(d.length for d in data)
            self._stacked = (None if self.sparse else torch.stack([d.x for d in data]),
                             torch.stack([d.t for d in data]), torch.stack([d.known for d in data]),
                             torch.stack([d.goal_known for d in data]), torch.stack([d.real for d in data]),
                             torch.stack([d.stacked_active(i, d_in, length, pad) for i, d in enumerate(data)])
                             if self.sparse else None)
            self._stacked = tuple(None if s is None else s.to(self.device) for s in self._stacked)
            self._stacked_for = data
        X, T, KN, GK, R, A = self._stacked

        def forward(x: Tensor, a: Tensor | None, z: Tensor) -> Tensor:
            if a is None:
                return generator_forward(self.g, x, z)
            return generator_head(self.g, sparse_first_layer(self.g, a, pad), z)
        perms, gens = self._epoch_streams(epoch, n)
        dev = self.device
        perms_t = torch.from_numpy(perms).to(dev)
        rows = torch.arange(k_n, device=dev).unsqueeze(1)
        sd = instance_noise_sd(cfg, epoch)
        acc_g = torch.zeros(len(TERMS), k_n, device=dev)
        acc_d = torch.zeros(k_n, device=dev)
        n_g = n_d = 0
        d_frozen = None
        for start in range(0, n, bsz):
            idx = perms_t[:, start:start + bsz]
            b = idx.shape[1]
            t, known, gk = T[rows, idx], KN[rows, idx], GK[rows, idx]
            x = None if self.sparse else X[rows, idx]
            a = A[rows, idx] if self.sparse else None
            d_step = self.batch_counter % cfg.discriminator_every == 0
            draws = [draw_batch(g, cfg, b, d_step, self.map_dim) for g in gens]
            dr = {key: torch.stack([d[key] for d in draws]).to(dev) for key in draws[0]}
            if d_step:
                with torch.no_grad():
                    fake = torch.softmax(forward(x, a, dr["z_d"]).view(k_n, b, NUM_CHANNELS, -1),
                                         dim=2).view(k_n, b, -1)
                real_in = R[rows, idx] + sd * dr["inst_real"]
                fake_in = fake + sd * dr["inst_fake"]
                loss_d = discriminator_loss(
                    cfg, discriminator_forward(self.d, real_in, (dr["m_real1"], dr["m_real2"])),
                    discriminator_forward(self.d, fake_in, (dr["m_fake1"], dr["m_fake2"])))
                self.opt_d.zero_grad(set_to_none=True)
                loss_d.sum().backward()
                self.opt_d.step()
                acc_d += loss_d.detach()
                n_d += 1
                d_frozen = None
            if d_frozen is None:
                d_frozen = {name: p.detach() for name, p in self.d.items()}
            for u in range(cfg.generator_updates):
                logits = forward(x, a, dr["z_g"][:, u]).view(k_n, b, NUM_CHANNELS, -1)
                probs = torch.softmax(logits, dim=2).view(k_n, b, -1)
                d_logit = discriminator_forward(d_frozen, probs, (dr["m_g1"][:, u], dr["m_g2"][:, u]))
                terms = generator_loss(cfg, logits, t, known, gk, d_logit)
                self.opt_g.zero_grad(set_to_none=True)
                terms["total"].sum().backward()
                self.opt_g.step()
                acc_g += torch.stack([terms[name].detach() for name in TERMS])
                n_g += 1
            self.batch_counter += 1
        if not (bool(torch.isfinite(acc_g).all()) and bool(torch.isfinite(acc_d).all())):
            bad = [s for i, s in enumerate(self.seeds) if not bool(torch.isfinite(acc_g[:, i]).all())]
            raise NonFiniteLoss(f"GAN training diverged in epoch {epoch + 1} (non-finite loss, seeds {bad}); "
                                "the last saved checkpoint is intact")
        g_mean = (acc_g / max(n_g, 1)).T.tolist()
        d_mean = (acc_d / max(n_d, 1)).tolist()
        return [{**dict(zip(TERMS, g_mean[i])), "d": d_mean[i], "samples": n} for i in range(k_n)]


class PlainTrainer(_TrainerBase):
    """One seed, the plain way: two nn.Modules and two ordinary torch.optim.Adam (the baseline)."""

    def __init__(self, cfg: GANConfig, seed: int, base_seed: int = 0, *, fused: bool = False, **kw) -> None:
        super().__init__(cfg, [seed], base_seed, **kw)
        g_init, d_init = self._init_params(seed)
        self.G = Generator(cfg, self.in_channels, self.size)
        self.D = Discriminator(cfg, self.size)
        with torch.no_grad():
            for name, p in self.G.named_parameters():
                p.copy_(g_init[name])
            for name, p in self.D.named_parameters():
                p.copy_(d_init[name])
        betas = (cfg.beta1, cfg.beta2)
        self.opt_g = torch.optim.Adam(self.G.parameters(), lr=cfg.lr_generator, betas=betas, fused=fused)
        self.opt_d = torch.optim.Adam(self.D.parameters(), lr=cfg.lr_discriminator, betas=betas, fused=fused)

    def generator_params(self, index: int = 0) -> dict[str, Tensor]:
        return {n: p.detach().clone() for n, p in self.G.params().items()}

    def train_epoch(self, epoch: int) -> list[dict[str, float]]:
        cfg = self.cfg
        data = self._datasets(epoch)[0]
        perms, gens = self._epoch_streams(epoch, data.n)
        perm = torch.from_numpy(perms[0])
        sd = instance_noise_sd(cfg, epoch)
        sums = {name: 0.0 for name in TERMS}
        d_sum, n_g, n_d = 0.0, 0, 0
        for start in range(0, data.n, cfg.batch_size):
            idx = perm[start:start + cfg.batch_size]
            b = len(idx)
            x, t, known, gk = data.x[idx], data.t[idx], data.known[idx], data.goal_known[idx]
            d_step = self.batch_counter % cfg.discriminator_every == 0
            dr = draw_batch(gens[0], cfg, b, d_step, self.map_dim)
            if d_step:
                with torch.no_grad():
                    fake = torch.softmax(generator_forward(self.G.params(), x, dr["z_d"]).view(b, NUM_CHANNELS, -1),
                                         dim=1).view(b, -1)
                real_logit = self.D(data.real[idx] + sd * dr["inst_real"], (dr["m_real1"], dr["m_real2"]))
                fake_logit = self.D(fake + sd * dr["inst_fake"], (dr["m_fake1"], dr["m_fake2"]))
                loss_d = discriminator_loss(cfg, real_logit.unsqueeze(0), fake_logit.unsqueeze(0))[0]
                self.opt_d.zero_grad()
                loss_d.backward()
                self.opt_d.step()
                d_sum += float(loss_d.detach())
                n_d += 1
            for p in self.D.parameters():
                p.requires_grad_(False)
            for u in range(cfg.generator_updates):
                logits = generator_forward(self.G.params(), x, dr["z_g"][u]).view(b, NUM_CHANNELS, -1)
                probs = torch.softmax(logits, dim=1).view(b, -1)
                d_logit = self.D(probs, (dr["m_g1"][u], dr["m_g2"][u]))
                terms = generator_loss(cfg, logits.unsqueeze(0), t.unsqueeze(0), known.unsqueeze(0),
                                       gk.unsqueeze(0), d_logit.unsqueeze(0))
                self.opt_g.zero_grad()
                terms["total"][0].backward()
                self.opt_g.step()
                for name in TERMS:
                    sums[name] += float(terms[name][0].detach())
                n_g += 1
            for p in self.D.parameters():
                p.requires_grad_(True)
            self.batch_counter += 1
        stats = {name: v / max(n_g, 1) for name, v in sums.items()}
        return [{**stats, "d": d_sum / max(n_d, 1), "samples": data.n}]
