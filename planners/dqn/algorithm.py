"""The DQN algorithm for one checkpoint: the paper's method (Mnih et al. 2015) with the paper's settings.

Experience replay (uniform, 10,000), a target network copied every 1,000
environment steps, epsilon-greedy exploration decaying ×0.995 per episode to
0.05, γ = 0.99, Adam 1e-4 on the MSE between Q(s, a) and r + γ max_a' Q̄(s', a').

Speed without changing the algorithm: ``n_envs`` episodes run side by side
with one batched greedy forward for all of them; fused Adam; flush-to-zero
for the denormals Adam's moments decay into; optional bf16 autocast (fp32
master weights).  Every random choice comes from generators derived from
(base seed, input, seed), so a run is reproducible and resumable exactly.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from planners.dqn.config import DQNConfig
from planners.dqn.env import NavigationEnv
from planners.dqn.network import INPUTS, QNetwork, encode_states
from planners.dqn.replay import ReplayBuffer
from prism_plan.contracts.devices import resolve_device
from prism_plan.errors import UserError
from prism_plan.core.seeds import DQN_TRAIN, derive_seed
from prism_plan.core.sensing import SensorConfig
from prism_plan.core.worlds import World, WorldConfig, generate_world

#: DQNConfig fields that do not change what is learned (a run may resume with other values).
NOT_LEARNING = ("episodes", "checkpoint_every", "checkpoint_dir", "target_values")
CURVE_KEYS = ("episode", "return", "success", "steps", "epsilon", "loss")


def bf16_supported(device: torch.device | None = None) -> bool:
    if device is not None and device.type == "cuda":
        return bool(torch.cuda.is_bf16_supported())
    try:
        return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


class DQNTrainer:
    """Trains one checkpoint: one input kind, one seed."""

    def __init__(self, cfg: DQNConfig, input_kind: str, seed: int, *, base_seed: int = 0,
                 world: WorldConfig | None = None, sensors: SensorConfig | None = None,
                 device: str | torch.device = "cpu") -> None:
        if input_kind not in INPUTS:
            raise ValueError(f"DQN input must be one of {', '.join(INPUTS)}, got {input_kind!r}")
        torch.set_flush_denormal(True)  # Adam's moments decay into denormals, which are slow
        self.cfg, self.input_kind, self.seed, self.base_seed = cfg, input_kind, int(seed), int(base_seed)
        self.world_cfg = world or WorldConfig()
        self.sensors = sensors or SensorConfig()
        self.key = derive_seed(base_seed, DQN_TRAIN, input_kind, int(seed))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(derive_seed(self.key, "init"))
            self.online = QNetwork(self.world_cfg.size)
        self.device = device if isinstance(device, torch.device) else resolve_device(device)
        self.online.to(self.device)
        self.use_bf16 = cfg.bf16 and bf16_supported(self.device)
        self.target = copy.deepcopy(self.online).requires_grad_(False)
        self.sync_target()
        self.opt = torch.optim.Adam(self.online.parameters(), lr=cfg.lr, fused=True)
        size = self.world_cfg.size
        self.buffer = ReplayBuffer(cfg.buffer_size, (size, size))
        self.rng = np.random.default_rng(derive_seed(self.key, "agent"))
        self.envs = [NavigationEnv(cfg, input_kind, self.sensors) for _ in range(cfg.n_envs)]
        states_per_period = cfg.target_sync // cfg.train_freq * cfg.batch_size
        self.cache_targets = cfg.target_values == "cached" or (
            cfg.target_values == "auto" and states_per_period > 2 * cfg.buffer_size)
        self.episodes_started = 0
        self.env_steps = 0
        self.updates = 0
        self.train_time_s = 0.0
        self.curve: dict[str, list[Any]] = {k: [] for k in CURVE_KEYS}
        self._loss_sum, self._loss_n = 0.0, 0

    @property
    def episodes_done(self) -> int:
        return len(self.curve["episode"])

    # -- worlds -----------------------------------------------------------------------------
    def world_for(self, episode: int) -> tuple[World, np.random.Generator]:
        """The fresh world of training episode ``episode`` (uniform over the training levels)."""
        g = np.random.default_rng(derive_seed(self.key, "world", episode))
        levels = self.cfg.randomness_levels
        level = float(levels[int(g.integers(len(levels)))])
        return generate_world(self.world_cfg.size, level, g, self.world_cfg), g

    def _autocast(self) -> torch.autocast:
        return torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.use_bf16)

    # -- learning ---------------------------------------------------------------------------
    def update(self) -> float:
        """One gradient step on a uniformly sampled minibatch; returns the loss."""
        b = self.buffer.sample(self.cfg.batch_size, self.rng)
        dev = self.device
        s = encode_states(torch.from_numpy(b["tiles"]), torch.from_numpy(b["pos"])).to(dev)
        a = torch.from_numpy(b["action"]).unsqueeze(1).to(dev)
        r = torch.from_numpy(b["reward"]).to(dev)
        done = torch.from_numpy(b["done"]).to(dev)
        if self.cache_targets:
            q_next = torch.from_numpy(b["next_value"]).to(dev)
        else:
            q_next = self.target_values(b["next_tiles"], b["next_pos"])
        with self._autocast():
            q = self.online(s).float().gather(1, a).squeeze(1)
        y = r + self.cfg.gamma * (1.0 - done) * q_next
        loss = F.mse_loss(q, y)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        self.updates += 1
        return float(loss.detach())

    @property
    def _target_dtype(self) -> torch.dtype:
        return torch.bfloat16 if self.use_bf16 else torch.float32

    def target_values(self, tiles: np.ndarray, positions: np.ndarray) -> torch.Tensor:
        """max_a Q_target(s', a) for a batch of next states."""
        with torch.no_grad():
            # The target net is frozen between syncs: under bf16 it is kept cast, once per sync.
            x = encode_states(torch.from_numpy(tiles), torch.from_numpy(positions))
            x = x.to(self.device, self._target_dtype)
            return self.target(x).float().max(dim=1).values

    def _refresh_cached_targets(self) -> None:
        b = self.buffer
        for lo in range(0, b.size, 256):
            hi = min(lo + 256, b.size)
            b.next_value[lo:hi] = self.target_values(b.next_tiles[lo:hi], b.next_pos[lo:hi]).cpu().numpy()

    def sync_target(self) -> None:
        """Copy the online weights into the target network (kept in bf16 under bf16)."""
        self.target.load_state_dict(self.online.state_dict())
        self.target.to(self._target_dtype)
        if getattr(self, "cache_targets", False) and self.buffer.size:
            self._refresh_cached_targets()

    def greedy(self, tiles: np.ndarray, positions: np.ndarray) -> np.ndarray:
        with torch.inference_mode(), self._autocast():
            x = encode_states(torch.from_numpy(tiles), torch.from_numpy(positions)).to(self.device)
            q = self.online(x)
        return q.float().argmax(dim=1).cpu().numpy()

    # -- the loop ---------------------------------------------------------------------------
    def train(self, until: int | None = None,
              on_episode: Callable[[DQNTrainer, dict[str, Any]], None] | None = None) -> None:
        """Run episodes until ``until`` (default: the configured budget) have finished.

        New episodes stop launching at ``until`` and the running ones finish, so
        the trainer always stops between episodes (its state is then complete).
        """
        cfg = self.cfg
        until = cfg.episodes if until is None else min(int(until), cfg.episodes)
        t0 = time.perf_counter()
        running: list[int | None] = [None] * len(self.envs)

        def launch(i: int) -> None:
            if self.episodes_started < until:
                k = self.episodes_started
                world, g = self.world_for(k)
                self.envs[i].reset(world, g)
                running[i] = k
                self.episodes_started += 1
            else:
                running[i] = None

        for i in range(len(self.envs)):
            launch(i)
        while any(k is not None for k in running):
            idx = [i for i, k in enumerate(running) if k is not None]
            tiles = np.stack([self.envs[i].state() for i in idx])
            pos = np.array([self.envs[i].pos for i in idx], dtype=np.int64)
            u = self.rng.random(len(idx))
            actions = self.rng.integers(0, len(self.online.fc2.bias), size=len(idx))
            greedy = u >= np.array([cfg.epsilon(running[i]) for i in idx])
            if greedy.any():
                actions[greedy] = self.greedy(tiles[greedy], pos[greedy])
            # Step every environment first (stepping does not depend on the network), then
            # store the transitions in order, updating and syncing exactly as one at a time.
            results = [self.envs[i].step(int(actions[j])) for j, i in enumerate(idx)]
            next_tiles = np.stack([self.envs[i].state() for i in idx])
            next_pos = np.array([self.envs[i].pos for i in idx], dtype=np.int64)
            next_values = (self.target_values(next_tiles, next_pos).cpu().numpy()
                           if self.cache_targets else None)
            for j, i in enumerate(idx):
                env, res = self.envs[i], results[j]
                done = res.terminated or (res.truncated and not cfg.bootstrap_on_timeout)
                self.buffer.add(tiles[j], tuple(pos[j]), int(actions[j]), res.reward, done,
                                next_tiles[j], tuple(next_pos[j]),
                                0.0 if next_values is None else float(next_values[j]))
                self.env_steps += 1
                if self.env_steps >= cfg.learning_starts and self.env_steps % cfg.train_freq == 0:
                    self._loss_sum += self.update()
                    self._loss_n += 1
                if self.env_steps % cfg.target_sync == 0:
                    self.sync_target()
                    if next_values is not None and j + 1 < len(idx):  # the rest: new target
                        next_values[j + 1:] = self.target_values(
                            next_tiles[j + 1:], next_pos[j + 1:]).cpu().numpy()
                if res.terminated or res.truncated:
                    record = {"episode": running[i], "return": round(env.ep_return, 4),
                              "success": bool(res.terminated), "steps": env.steps,
                              "epsilon": cfg.epsilon(running[i]),
                              "loss": self._loss_sum / self._loss_n if self._loss_n else None}
                    self._loss_sum, self._loss_n = 0.0, 0
                    for key in CURVE_KEYS:
                        self.curve[key].append(record[key])
                    if on_episode is not None:
                        on_episode(self, record)
                    launch(i)
        self.train_time_s += time.perf_counter() - t0

    # -- resumable state --------------------------------------------------------------------
    def identity(self) -> dict[str, Any]:
        """What a training state must match to be resumed by this trainer."""
        learning = {k: v for k, v in asdict(self.cfg).items() if k not in NOT_LEARNING}
        return {"input": self.input_kind, "seed": self.seed, "base_seed": self.base_seed,
                "dqn": _plain(learning), "world": asdict(self.world_cfg), "sensors": asdict(self.sensors)}

    def state_dict(self) -> dict[str, Any]:
        return {"identity": self.identity(), "online": self.online.state_dict(),
                "target": self.target.state_dict(), "optimizer": self.opt.state_dict(),
                "buffer": self.buffer.state_dict(), "rng": self.rng.bit_generator.state,
                "episodes_started": self.episodes_started, "env_steps": self.env_steps,
                "updates": self.updates, "train_time_s": self.train_time_s, "curve": self.curve}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["identity"] != self.identity():
            raise UserError("training state was made with different settings (input, seed or "
                             "learning configuration); start without --resume or use the same settings")
        if state["episodes_started"] != len(state["curve"]["episode"]):
            raise UserError("training state was saved mid-episode and cannot be resumed")
        self.online.load_state_dict(state["online"])
        self.target.load_state_dict(state["target"])
        self.target.to(self._target_dtype)
        self.opt.load_state_dict(state["optimizer"])
        self.buffer.load_state_dict(state["buffer"])
        if self.cache_targets:
            self._refresh_cached_targets()
        self.rng.bit_generator.state = state["rng"]
        self.episodes_started = state["episodes_started"]
        self.env_steps, self.updates = state["env_steps"], state["updates"]
        self.train_time_s = state["train_time_s"]
        self.curve = {k: list(v) for k, v in state["curve"].items()}


def _plain(d: dict[str, Any]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}
