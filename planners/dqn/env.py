"""The DQN training environment: the paper's grid worlds, sensing and rewards.

Each episode runs on a fresh generated world (:func:`prism_plan.worlds.generate_world`).
The agent senses with :func:`prism_plan.sensing.sense` (radius 2, line of sight)
and accumulates a :class:`prism_plan.memory.Memory`.  Moves follow
:data:`prism_plan.tiles.ACTIONS`; a move into a wall or off the grid is a bump:
the agent stays and the step counts.  Rewards (paper): -0.1 per step, +10 for
the step that reaches the goal (ending the episode), -0.5 for a bump; the
goal and bump rewards replace the step reward (the paper lists three
outcomes, not sums).  Episodes stop at the step cap (paper: 200).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planners.dqn.config import DQNConfig
from prism_plan.memory import Memory
from prism_plan.sensing import SensorConfig, sense
from prism_plan.tiles import ACTIONS, WALL, Cell
from prism_plan.worlds import World


def reward(cfg: DQNConfig, *, bumped: bool, reached_goal: bool) -> float:
    """The paper's reward for one step."""
    if reached_goal:
        return cfg.reward_goal
    if bumped:
        return cfg.reward_bump
    return cfg.reward_step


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
        dr, dc = ACTIONS[int(action)]
        nxt = (self.pos[0] + dr, self.pos[1] + dc)
        h, w = self.world.tiles.shape
        bumped = not (0 <= nxt[0] < h and 0 <= nxt[1] < w) or self.world.tiles[nxt] == WALL
        if bumped:
            self.bumps += 1
        else:
            self.pos = nxt
        self.steps += 1
        reached = self.pos == self.world.goal
        r = reward(self.cfg, bumped=bumped, reached_goal=reached)
        self.ep_return += r
        self._sense()
        return StepResult(reward=r, terminated=reached,
                          truncated=not reached and self.steps >= self.cfg.max_steps, bumped=bumped)
