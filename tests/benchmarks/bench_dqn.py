"""DQN training throughput: this project's trainer vs Stable-Baselines3's DQN, side by side.

Same network (the paper's conv 32/64/64 -> 512 -> 4), same environment (the
paper's worlds, sensing and rewards, memory input), same settings: one
gradient update per environment step (train_freq 1), batch 32, buffer 10,000,
target sync 1,000, Adam 1e-4, γ 0.99, one torch thread each.  SB3 runs its
default implementation (PyTorch's default Adam, Huber loss, gradient clipping).
Both measure environment steps per second after learning has started, per
wall-clock second and per CPU second of this process (the fairer figure on a
shared machine); the two alternate (ours, SB3, ours, SB3, ...).

    python tests/benchmarks/bench_dqn.py [--seconds 20] [--rounds 2]
    python -m pytest tests/benchmarks/bench_dqn.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
import pytest
import torch

from planners.dqn.config import DQNConfig
from planners.dqn.env import NavigationEnv
from planners.dqn.network import IN_CHANNELS, encode_state
from planners.dqn.trainer import DQNTrainer

WARMUP = 600  # transitions before learning starts (both sides)
BENCH_CFG = DQNConfig(train_freq=1, batch_size=32, learning_starts=WARMUP)


def ours_steps_per_s(seconds: float, cfg: DQNConfig, state: dict) -> float:
    tr = state.get(cfg)
    if tr is None:
        tr = state[cfg] = DQNTrainer(cfg, "memory", 1)
        while tr.env_steps < WARMUP + 200:
            tr.train(until=tr.episodes_done + 1)
    steps0, t0, c0 = tr.env_steps, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        tr.train(until=tr.episodes_done + cfg.n_envs)
    steps = tr.env_steps - steps0
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def _sb3_env(cfg: DQNConfig):
    import gymnasium as gym

    class PaperGridEnv(gym.Env):
        """The training environment as a gymnasium Env (memory input, 6×10×10 float state)."""

        def __init__(self) -> None:
            self.observation_space = gym.spaces.Box(0.0, 1.0, (IN_CHANNELS, 10, 10), np.float32)
            self.action_space = gym.spaces.Discrete(4)
            self.env = NavigationEnv(cfg, "memory")
            self.helper = DQNTrainer(cfg, "memory", 2)  # only for its world stream
            self.k = 0

        def _obs(self):
            return encode_state(self.env.state(), self.env.pos)[0].numpy()

        def reset(self, *, seed=None, options=None):
            world, g = self.helper.world_for(self.k)
            self.k += 1
            self.env.reset(world, g)
            return self._obs(), {}

        def step(self, action):
            res = self.env.step(int(action))
            return self._obs(), res.reward, res.terminated, res.truncated, {}

    return PaperGridEnv()


def _sb3_model(cfg: DQNConfig):
    from stable_baselines3 import DQN
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
    from torch import nn

    class PaperConvs(BaseFeaturesExtractor):
        def __init__(self, space) -> None:
            super().__init__(space, features_dim=6400)
            self.net = nn.Sequential(nn.Conv2d(IN_CHANNELS, 32, 3, padding=1), nn.ReLU(),
                                     nn.Conv2d(32, 64, 3, padding=1), nn.ReLU(),
                                     nn.Conv2d(64, 64, 3, padding=1), nn.ReLU(), nn.Flatten())

        def forward(self, x):
            return self.net(x)

    return DQN("MlpPolicy", _sb3_env(cfg), learning_rate=cfg.lr, buffer_size=cfg.buffer_size,
               learning_starts=WARMUP, batch_size=cfg.batch_size, gamma=cfg.gamma, train_freq=1,
               gradient_steps=1, target_update_interval=cfg.target_sync,
               exploration_initial_eps=1.0, exploration_final_eps=0.05, seed=0, device="cpu",
               policy_kwargs={"features_extractor_class": PaperConvs, "net_arch": [512]})


def sb3_steps_per_s(seconds: float, state: dict) -> float:
    model = state.get("sb3")
    if model is None:
        model = state["sb3"] = _sb3_model(BENCH_CFG)
        model.learn(WARMUP + 200)
    chunk, steps, t0, c0 = 50, 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        model.learn(chunk, reset_num_timesteps=False)
        steps += chunk
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def run(seconds: float = 20.0, rounds: int = 2) -> dict[str, float]:
    torch.set_num_threads(1)
    torch.set_flush_denormal(False)  # SB3 runs with the process default; ours sets it itself
    variants = {
        "ours (n_envs 4, fused Adam, bf16, FTZ)": BENCH_CFG,
        "ours fp32 (n_envs 4, fused Adam, FTZ)": replace(BENCH_CFG, bf16=False),
    }
    state: dict = {}
    names = [*variants, "sb3 default"]
    wall: dict[str, list[float]] = {name: [] for name in names}
    cpu: dict[str, list[float]] = {name: [] for name in names}
    for _ in range(rounds):
        for name, cfg in variants.items():
            torch.set_flush_denormal(True)  # part of our trainer (DQNTrainer sets it too)
            w, c = ours_steps_per_s(seconds, cfg, state)
            wall[name].append(w)
            cpu[name].append(c)
        torch.set_flush_denormal(False)
        w, c = sb3_steps_per_s(seconds, state)
        wall["sb3 default"].append(w)
        cpu["sb3 default"].append(c)
    means = {name: float(np.mean(v)) for name, v in wall.items()}
    cpu_means = {name: float(np.mean(v)) for name, v in cpu.items()}
    print(f"env steps/s, train_freq 1, batch 32, 1 torch thread, {rounds} rounds x {seconds:.0f} s")
    print("  per wall-clock second (depends on machine load) | per CPU second of the process")
    for name in names:
        print(f"  {name:40s} {means[name]:7.1f} ({means[name] / means['sb3 default']:4.2f}x SB3)"
              f" | {cpu_means[name]:7.1f} ({cpu_means[name] / cpu_means['sb3 default']:4.2f}x SB3)"
              "   rounds (wall): " + ", ".join(f"{x:.1f}" for x in wall[name]))
    return {**means, **{f"cpu:{k}": v for k, v in cpu_means.items()}}


@pytest.mark.benchmark
def test_dqn_throughput_vs_sb3():
    pytest.importorskip("stable_baselines3")
    means = run(seconds=10.0, rounds=1)
    assert means["ours (n_envs 4, fused Adam, bf16, FTZ)"] > means["sb3 default"]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    run(args.seconds, args.rounds)
