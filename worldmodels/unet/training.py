"""Training one U-Net seed: Adam on the joint cross-entropy, a fresh batch every step, resumable.

The network's initial weights come from ``torch.manual_seed(derive_seed(base,
UNET_TRAIN, seed, "init"))`` and batch ``step`` from :func:`worldmodels.unet.data.batch_seed`,
so the whole run is a function of (base seed, seed, configuration): a run
resumed from a saved state equals an uninterrupted one (same batches, same
Adam moments).  The learning rate decays on a cosine from ``lr`` to
``lr * lr_final_fraction`` over ``unet.steps``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch

from prism_plan.core.encoding import input_channels
from prism_plan.core.seeds import UNET_TRAIN, derive_seed
from prism_plan.core.sensing import SensorConfig
from prism_plan.core.worlds import WorldConfig
from worldmodels.unet import belief
from worldmodels.unet.checkpoints import (
    CheckpointError,
    load_state,
    save_checkpoint,
    save_state,
    state_path,
)
from worldmodels.unet.config import UNetConfig
from worldmodels.unet.data import WALKS, batch_seed, make_batch
from worldmodels.unet.network import UNet

#: Settings a resumed run may change (they do not alter the steps already taken).
_FREE = {"steps", "checkpoint_every", "checkpoint_dir", "samples"}
#: Loss-curve entries are means over this many steps.
LOG_EVERY = 50


class Trainer:
    """One seed's network, optimiser, counters and loss curve."""

    def __init__(self, cfg: UNetConfig, seed: int, base: int, levels: tuple[float, ...],
                 world: WorldConfig | None = None, sensors: SensorConfig | None = None,
                 device: str = "cpu", families: Any = None) -> None:
        self.cfg, self.seed, self.base, self.levels = cfg, int(seed), int(base), tuple(levels)
        #: A worldmodels.unet.family_data.FamilyData: train on world families in place of the paper's generator.
        self.families = families
        self.world, self.sensors = world or WorldConfig(), sensors or SensorConfig()
        self.device = torch.device(device)
        torch.manual_seed(derive_seed(base, UNET_TRAIN, self.seed, "init"))
        self.net = UNet(input_channels(self.sensors.lidar), cfg.width, cfg.depth).to(self.device)
        self.opt = torch.optim.Adam(self.net.parameters(), lr=cfg.lr)
        self.steps_done = 0
        self.history: list[dict[str, float]] = []
        self._window: list[dict[str, float]] = []
        self.cpu_s = 0.0
        self.wall_s = 0.0
        self.last: dict[str, float] = {}

    def lr_at(self, step: int) -> float:
        f = self.cfg.lr_final_fraction
        return self.cfg.lr * (f + (1.0 - f) * 0.5 * (1.0 + math.cos(math.pi * min(step / self.cfg.steps, 1.0))))

    def step(self) -> dict[str, float]:
        """One optimiser step on batch ``steps_done``."""
        rng = np.random.default_rng(batch_seed(self.base, self.seed, self.steps_done))
        if self.families is not None:
            from worldmodels.unet.family_data import make_family_batch
            batch = make_family_batch(self.cfg.batch_size, rng, self.cfg, self.families, self.sensors)
        else:
            batch = make_batch(self.cfg.batch_size, rng, self.cfg, self.levels, self.world, self.sensors)
        x = torch.from_numpy(batch.inputs).to(self.device)
        memory = torch.from_numpy(batch.memory).to(self.device)
        truth = torch.from_numpy(batch.truth).to(self.device)
        for group in self.opt.param_groups:
            group["lr"] = self.lr_at(self.steps_done)
        self.net.train()
        total, parts = belief.loss(self.net(x), memory, truth, self.cfg.goal_weight)
        self.opt.zero_grad(set_to_none=True)
        total.backward()
        self.opt.step()
        self.steps_done += 1
        self._window.append(parts)
        self.last = parts
        if len(self._window) == LOG_EVERY:
            self.history.append({"step": self.steps_done,
                                 **{k: float(np.mean([w[k] for w in self._window])) for k in parts}})
            self._window = []
        return parts

    def train(self, until: int, progress: Callable[[int, dict[str, float]], None] | None = None,
              checkpoint: Callable[[int], None] | None = None) -> None:
        """Step until ``until`` steps are done, calling ``checkpoint`` every ``unet.checkpoint_every``."""
        while self.steps_done < until:
            c0, w0 = time.process_time(), time.perf_counter()
            parts = self.step()
            self.cpu_s += time.process_time() - c0
            self.wall_s += time.perf_counter() - w0
            if progress is not None:
                progress(self.steps_done, parts)
            if checkpoint is not None and (self.steps_done % self.cfg.checkpoint_every == 0
                                           or self.steps_done == until):
                checkpoint(self.steps_done)

    # -- persistence ---------------------------------------------------------------
    def meta(self) -> dict[str, Any]:
        """What the sidecar records (family runs add what they were trained on)."""
        meta = self._meta()
        if self.families is not None:
            meta.pop("world")  # the paper generator's settings did not make these worlds
            meta |= {"worlds": self.families.meta(),
                     "data": f"fresh batch every step: derive_seed({self.base}, {UNET_TRAIN!r}, {self.seed}, "
                             f"'batch', step); world families {', '.join(self.families.families)} at "
                             f"{self.families.size}x{self.families.size}, {self.families.split}-split seeds only "
                             "(worldmodels.unet.family_data)"}
        return meta

    def _meta(self) -> dict[str, Any]:
        return {"seed": self.seed, "base_seed": self.base, "steps_done": self.steps_done,
                "steps_planned": self.cfg.steps, "unet": asdict(self.cfg), "levels": list(self.levels),
                "world": asdict(self.world), "sensors": asdict(self.sensors),
                "train_cpu_s": round(self.cpu_s, 2), "train_wall_s": round(self.wall_s, 2),
                "torch_threads": torch.get_num_threads(), "device": str(self.device),
                "data": f"fresh batch every step: derive_seed({self.base}, {UNET_TRAIN!r}, {self.seed}, "
                        f"'batch', step); walks {', '.join(WALKS)} weighted {list(self.cfg.walk_weights)}, "
                        f"0..{self.cfg.explore_steps_max} moves",
                "history": self.history}

    def save(self, out_dir: str | Path) -> None:
        """The resumable state, then the inference checkpoint seed-<k>.safetensors + sidecar."""
        out_dir = Path(out_dir)
        save_state(state_path(out_dir, self.seed), {
            "net": self.net.state_dict(), "opt": self.opt.state_dict(), "steps_done": self.steps_done,
            "history": self.history, "window": self._window, "cpu_s": self.cpu_s, "wall_s": self.wall_s,
            "config": self._config()})
        save_checkpoint(out_dir / f"seed-{self.seed}.safetensors", self.net, self.meta())

    def _config(self) -> dict[str, Any]:
        """The settings a resumed run must share (family runs: also what they train on)."""
        config = asdict(self.cfg) | {"walk_weights": list(self.cfg.walk_weights)}
        if self.families is not None:
            config["worlds"] = self.families.meta()
        return config

    def resume(self, out_dir: str | Path) -> None:
        """Continue from ``out_dir``'s state; its training configuration must match this one's."""
        state = load_state(state_path(out_dir, self.seed))
        ours = self._config()
        stored = state["config"]
        keys = set(ours) | ({"worlds"} & set(stored))  # a family state never resumes as a paper run
        differ = sorted(k for k in keys if k not in _FREE and stored.get(k) != ours.get(k))
        if differ:
            listed = ", ".join(f"{k}={stored.get(k)!r}" for k in differ)
            raise CheckpointError(f"{state_path(out_dir, self.seed)} was trained with other unet settings "
                             f"({listed}); "
                             "resume with the same configuration or choose another --out")
        self.net.load_state_dict(state["net"])
        self.opt.load_state_dict(state["opt"])
        self.steps_done = int(state["steps_done"])
        self.history, self._window = list(state["history"]), list(state["window"])
        self.cpu_s, self.wall_s = float(state["cpu_s"]), float(state["wall_s"])
