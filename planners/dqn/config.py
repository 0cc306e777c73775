"""DQN baseline configuration: the paper's settings, plus the choices it leaves open."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class DQNConfig:
    """DQN training; defaults are the paper's (Compared Methods, DQN Baseline) unless noted."""

    episodes: int = 2000
    """Training episodes per checkpoint (paper: 2,000)."""
    max_steps: int = 200
    """Step cap per training episode (paper: 200)."""
    buffer_size: int = 10_000
    """Replay buffer capacity in transitions (paper: 10,000)."""
    target_sync: int = 1000
    """Environment steps between target-network syncs (paper: 1,000)."""
    epsilon_start: float = 1.0
    """Initial epsilon (paper: 1.0)."""
    epsilon_decay: float = 0.995
    """Epsilon multiplier per episode (paper: 0.995)."""
    epsilon_min: float = 0.05
    """Epsilon floor (paper: 0.05)."""
    gamma: float = 0.99
    """Discount factor (paper: 0.99)."""
    lr: float = 1e-4
    """Adam learning rate (paper: 1e-4)."""
    reward_step: float = -0.1
    """Reward per step (paper: -0.1)."""
    reward_goal: float = 10.0
    """Reward for reaching the goal (paper: +10)."""
    reward_bump: float = -0.5
    """Reward for bumping into a wall; the agent stays (paper: -0.5)."""
    batch_size: int = 32
    """Minibatch size (not in the paper; 32, the DQN/Stable-Baselines3 standard)."""
    train_freq: int = 1
    """Environment steps per gradient update (not in the paper; 1, the classic DQN setting)."""
    learning_starts: int = 1000
    """Transitions collected before learning starts (not in the paper; chosen as one target period)."""
