"""``PrismNavEnv``: the paper's navigation task as a Gymnasium environment.

One episode is one freshly generated world (:func:`prism_plan.core.worlds.generate_world`,
the goal-randomness level drawn uniformly from the protocol's levels).  The
agent senses with :func:`prism_plan.core.sensing.sense` and keeps a
:class:`prism_plan.core.memory.Memory`; moves, bumps, rewards, termination and the
step cap are :mod:`prism_plan.core.dynamics`, the same step the DQN trainer and the
evaluation loop use.

Observations are the paper's DQN inputs, a ``(6, H, W)`` float32 tensor in
{0, 1}: five one-hot tile channels (empty, wall, slippery, goal, and the
always-zero unknown channel) of a tile map, plus one channel that is 1 at the
agent's cell.  The tile map is, by ``observation``:

- ``"memory"``: the agent's memory (paper: DQN with memory);
- ``"no-memory"``: the current field of view only (paper: DQN, no memory);
- ``"completed"``: a world model's completed map with the known cells written
  over it (paper: DQN with the GAN's map, ``world_model="gan"``).

All randomness (worlds, sensor noise, world-model draws) comes from the
generator ``reset(seed=...)`` seeds, so a seed fixes the whole episode stream.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from prism_plan.core import dynamics
from prism_plan.core.encoding import one_hot
from prism_plan.contracts.interfaces import View
from prism_plan.core.memory import Memory, overlay
from prism_plan.episodes.navigation import bfs_distance
from prism_plan.core.sensing import sense
from prism_plan.core.tiles import Cell
from prism_plan.core.worlds import World, generate_world

#: Names of the four actions, in the paper's order (the DQN's outputs).
ACTION_NAMES = ("north", "south", "east", "west")
OBSERVATIONS = ("memory", "no-memory", "completed")


def encode_observation(tiles: np.ndarray, position: Cell) -> np.ndarray:
    """The paper's DQN state: (6, H, W) float32, one-hot tiles plus the position channel."""
    h, w = tiles.shape
    out = np.zeros((6, h, w), dtype=np.float32)
    out[:5] = one_hot(tiles)
    out[5, position[0], position[1]] = 1.0
    return out


class PrismNavEnv(gym.Env):
    """The PRISM grid-navigation task: ``Discrete(4)`` moves, the paper's rewards and step cap.

    Parameters
    ----------
    observation:
        ``"memory"`` (default), ``"no-memory"`` or ``"completed"`` (see the module docstring).
    world_model:
        For ``"completed"``: a registered world-model name (default ``"gan"``) or an
        object with ``predict(view, rng)``.
    estimate:
        Which estimate (checkpoint) of a registered world model to build (0-based).
    config:
        A :class:`prism_plan.runs.config.Config` for the world generator, sensors, step cap
        (``navigation.max_steps``, paper: 100) and goal-randomness levels; default the paper's.
    randomness_levels, max_steps:
        Override the config's levels and step cap (the paper trains DQN with 200).
    rewards:
        The reward of each step outcome (:class:`prism_plan.core.dynamics.Rewards`); default the paper's.
    render_mode:
        ``"rgb_array"`` draws the true world, the memory (and the completed map), with the agent.

    ``reset(options={"world": World})`` plays a given world; ``options={"randomness": r}``
    fixes the level of the next generated world.  ``info`` carries ``position``,
    ``steps``, ``bumps``, ``shortest`` (BFS length on the true world) and ``is_success``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, observation: str = "memory", world_model: Any = "gan", estimate: int = 0,
                 config: Any = None, randomness_levels: Sequence[float] | None = None,
                 max_steps: int | None = None, rewards: dynamics.RewardsLike | None = None,
                 render_mode: str | None = None) -> None:
        from prism_plan.runs.config import Config

        if observation not in OBSERVATIONS:
            raise ValueError(f"observation must be one of {', '.join(OBSERVATIONS)}, got {observation!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.config = config if config is not None else Config()
        self.observation_kind = observation
        self.levels = tuple(float(x) for x in (randomness_levels if randomness_levels is not None
                                               else self.config.protocol.randomness_levels))
        if not self.levels or any(not 0.0 <= x <= 1.0 for x in self.levels):
            raise ValueError(f"randomness_levels must be a non-empty list of values in [0, 1], "
                             f"got {randomness_levels!r}")
        self.max_steps = int(max_steps if max_steps is not None else self.config.navigation.max_steps)
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps!r}")
        self.rewards = rewards if rewards is not None else dynamics.PAPER_REWARDS
        self.render_mode = render_mode
        self.world_model = self._build_world_model(world_model, estimate) if observation == "completed" else None
        n = self.config.world.size
        self.observation_space = gym.spaces.Box(0.0, 1.0, (6, n, n), np.float32)
        self.action_space = gym.spaces.Discrete(dynamics.NUM_ACTIONS)
        self.world: World | None = None
        self.completed: np.ndarray | None = None

    def _build_world_model(self, world_model: Any, estimate: int) -> Any:
        if not isinstance(world_model, str):
            if not callable(getattr(world_model, "predict", None)):
                raise ValueError("world_model must be a registered world-model name or an object with "
                                 f"predict(view, rng), got {world_model!r}")
            return world_model
        from prism_plan.contracts import registry
        from prism_plan.contracts.interfaces import PluginContext, build_plugin

        return build_plugin(registry.load("worldmodel", world_model), PluginContext(self.config, estimate))

    # -- the Gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"world", "randomness"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {', '.join(sorted(unknown))}; accepted: world, randomness")
        world = options.get("world")
        if world is None:
            level = options.get("randomness")
            if level is None:
                level = self.levels[int(self.np_random.integers(len(self.levels)))]
            world = generate_world(self.config.world.size, float(level), self.np_random, self.config.world)
        elif world.tiles.shape != self.observation_space.shape[1:]:
            raise ValueError(f"options['world'] is {world.tiles.shape[0]}x{world.tiles.shape[1]}; this "
                             f"environment's observations are {self.config.world.size}x{self.config.world.size}")
        self.world = world
        self.pos: Cell = world.start
        self.steps = 0
        self.bumps = 0
        self.visits: list[Cell] = [world.start]
        self.memory = Memory(world.tiles.shape)
        self.shortest = bfs_distance(world.tiles, world.start, world.goal)
        self._sense()
        return self._observation(), self._info(success=False)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.world is None:
            raise gym.error.ResetNeeded("PrismNavEnv.step called before reset")
        outcome = dynamics.step(self.world.tiles, self.pos, action)
        self.pos = outcome.next_pos
        self.steps += 1
        self.bumps += outcome.bumped
        self.visits.append(self.pos)
        self._sense()
        reward = dynamics.reward(outcome, self.rewards)
        truncated = dynamics.truncated(outcome, self.steps, self.max_steps)
        return (self._observation(), reward, outcome.terminated, truncated,
                self._info(success=outcome.reached_goal, bumped=outcome.bumped))

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        if self.world is None:
            raise gym.error.ResetNeeded("PrismNavEnv.render called before reset")
        from prism_plan.envs.render import draw

        return draw(self.world, self.memory.tiles, self.pos,
                    self.completed if self.observation_kind == "completed" else None,
                    visible=self.view.visible)

    # -- internals -----------------------------------------------------------------------------
    def _sense(self) -> None:
        obs = sense(self.world.tiles, self.pos, self.config.sensors, self.np_random)
        self.memory.update(obs)
        self.view = View(memory=self.memory.tiles.copy(), observation=obs.tiles, visible=obs.visible,
                         lidar=obs.lidar, position=self.pos, visits=tuple(self.visits), step=self.steps)

    def _observation(self) -> np.ndarray:
        if self.observation_kind == "memory":
            tiles = self.view.memory
        elif self.observation_kind == "no-memory":
            tiles = self.view.observation
        else:
            hypothesis = self.world_model.predict(self.view, self.np_random)
            by_view_only = getattr(self.world_model, "overlay_source", "memory") == "observation"
            self.completed = overlay(hypothesis.tiles, self.view.observation if by_view_only else self.view.memory)
            tiles = self.completed
        return encode_observation(tiles, self.pos)

    def _info(self, *, success: bool, bumped: bool = False) -> dict[str, Any]:
        return {"position": self.pos, "steps": self.steps, "bumps": self.bumps, "bumped": bumped,
                "shortest": self.shortest, "is_success": success}
