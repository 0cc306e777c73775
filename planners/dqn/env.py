"""The DQN training environment: the paper's grid worlds, sensing and rewards.

Each episode runs on a fresh generated world (:func:`prism_plan.core.worlds.generate_world`).
The agent senses with :func:`prism_plan.core.sensing.sense` (radius 2, line of sight)
and accumulates a :class:`prism_plan.core.memory.Memory`.  Moves, bumps, rewards,
termination and truncation are :mod:`prism_plan.core.dynamics` (the one definition
the evaluation loop also uses), with the reward values of ``DQNConfig``.
Episodes stop at the training step cap (paper: 200).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planners.dqn.config import DQNConfig
from prism_plan.core import dynamics
from prism_plan.core.memory import Memory
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.tiles import Cell
from prism_plan.core.worlds import World


@dataclass
class StepResult:
    reward: float
    terminated: bool
    truncated: bool
    bumped: bool


class NavigationEnv:
    """One training episode at a time; ``state()`` is the tile map the network sees."""

    def __init__(self, cfg: DQNConfig, input_kind: str, sensors: SensorConfig | None = None) -> None:
        if input_kind not in ("memory", "no-memory"):
            raise ValueError(f"DQN input must be 'memory' or 'no-memory', got {input_kind!r}")
        self.cfg = cfg
        self.input_kind = input_kind
        self.sensors = sensors or SensorConfig()
        self.world: World | None = None

    def reset(self, world: World, noise_rng: np.random.Generator | None = None) -> None:
        self.world = world
        self.noise_rng = noise_rng
        self.pos: Cell = world.start
        self.steps = 0
        self.ep_return = 0.0
        self.bumps = 0
        self.memory = Memory(world.tiles.shape)
        # Without sensor noise a cell's view is fixed for the episode: cache it per position.
        self._cache: dict[Cell, object] | None = {} if self.sensors.noise_sd == 0.0 else None
        self._sense()

    def _sense(self) -> None:
        obs = None if self._cache is None else self._cache.get(self.pos)
        if obs is None:
            obs = sense(self.world.tiles, self.pos, self.sensors, self.noise_rng)
            if self._cache is not None:
                self._cache[self.pos] = obs
        self.observation = obs
        self.memory.update(obs)

    def state(self) -> np.ndarray:
        """(H, W) int8 tile codes: the memory, or the current field of view for ``no-memory``."""
        tiles = self.memory.tiles if self.input_kind == "memory" else self.observation.tiles
        return tiles.astype(np.int8)

    def step(self, action: int) -> StepResult:
        if self.world is None:
            raise ValueError("NavigationEnv.step called before reset")
        outcome = dynamics.step(self.world.tiles, self.pos, action)
        self.bumps += outcome.bumped
        self.pos = outcome.next_pos
        self.steps += 1
        r = dynamics.reward(outcome, self.cfg)
        self.ep_return += r
        self._sense()
        return StepResult(reward=r, terminated=outcome.terminated,
                          truncated=dynamics.truncated(outcome, self.steps, self.cfg.max_steps),
                          bumped=outcome.bumped)
