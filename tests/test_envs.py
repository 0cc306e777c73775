"""The Gymnasium environment: API conformance, the paper's inputs and rules, seeding, rendering."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env

from planners.dqn.config import DQNConfig
from planners.dqn.env import NavigationEnv
from planners.dqn.network import encode_state
from prism_plan.core import dynamics
from prism_plan.envs import ENV_ID, PrismNavEnv
from prism_plan.envs import render as render_mod
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.episodes.navigation import bfs_distance
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN
from prism_plan.core.worlds import generate_world


@pytest.mark.parametrize("kwargs", [{"observation": "memory"}, {"observation": "no-memory"},
                                    {"observation": "completed", "world_model": "centre-prior"}],
                         ids=["memory", "no-memory", "completed-centre-prior"])
def test_check_env_passes_without_warnings(kwargs):
    env = gym.make(ENV_ID, render_mode="rgb_array", **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    assert env.action_space == gym.spaces.Discrete(4)
    assert env.observation_space.shape == (6, 10, 10)


def test_make_by_module_prefix_needs_no_import():
    code = ("import gymnasium as gym\n"
            "env = gym.make('prism_plan.envs:prism_plan/Nav-v0')\n"
            "obs, info = env.reset(seed=1)\n"
            "print(type(env.unwrapped).__name__, obs.shape)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "PrismNavEnv (6, 10, 10)"


def _rollout(env, seed: int, actions) -> list:
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        trace.append((obs, r, term, trunc))
        if term or trunc:
            trace.append(env.reset()[0])  # the next world comes from the same seeded stream
    return trace


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    if not isinstance(a, (tuple, list)):
        return a == b
    return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))


def test_reset_seed_fixes_the_episode_stream():
    actions = np.random.default_rng(0).integers(0, 4, 300)
    a = _rollout(gym.make(ENV_ID), 7, actions)
    b = _rollout(gym.make(ENV_ID), 7, actions)
    c = _rollout(gym.make(ENV_ID), 8, actions)
    assert _same(a, b)
    assert not _same(a, c)


@pytest.mark.parametrize("observation", ["memory", "no-memory"])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_observations_rewards_and_ends_equal_the_dqn_trainers(observation, seed):
    rng = np.random.default_rng(seed)
    world = generate_world(10, 0.5, rng)
    env = PrismNavEnv(observation=observation, max_steps=50)
    ref = NavigationEnv(DQNConfig(max_steps=50), observation)
    obs, _ = env.reset(seed=seed, options={"world": world})
    ref.reset(world)
    for a in rng.integers(0, 4, 50):
        np.testing.assert_array_equal(obs, encode_state(ref.state(), ref.pos)[0].numpy())
        obs, r, term, trunc, info = env.step(int(a))
        res = ref.step(int(a))
        assert (r, term, trunc, info["bumped"]) == (pytest.approx(res.reward), res.terminated, res.truncated,
                                                    res.bumped)
        if term or trunc:
            break
    assert term or trunc


def test_the_step_cap_truncates_at_100_and_the_goal_terminates():
    world = generate_world(10, 0.0, np.random.default_rng(3))
    env = PrismNavEnv()
    env.reset(seed=0, options={"world": world})
    # Walk into the border forever: every step is a bump, the 100th truncates.
    r0, c0 = world.start
    away = 0 if r0 == 0 else 1 if r0 == 9 else 2 if c0 == 9 else 3 if c0 == 0 else None
    if away is None:
        pytest.skip("start is not on the border")
    ends = [env.step(away)[2:4] for _ in range(100)]
    assert ends[:99] == [(False, False)] * 99 and ends[99] == (False, True)
    # Following a shortest path terminates with +10 on the goal.
    env.reset(options={"world": world})
    total, pos = 0.0, world.start
    for _ in range(bfs_distance(world.tiles, world.start, world.goal)):
        here = bfs_distance(world.tiles, pos, world.goal)
        a = next(a for a in range(4) if not dynamics.step(world.tiles, pos, a).bumped
                 and bfs_distance(world.tiles, dynamics.step(world.tiles, pos, a).next_pos, world.goal) == here - 1)
        _, r, term, trunc, info = env.step(a)
        total, pos = total + r, info["position"]
    assert term and not trunc and info["is_success"] and r == pytest.approx(10.0)
    assert total == pytest.approx(10.0 - 0.1 * (info["steps"] - 1))


class _EmptyWithGoal:
    """A world model that believes every unknown cell is empty and the goal is at (0, 0)."""

    def predict(self, view, rng):
        tiles = np.full(view.shape, EMPTY)
        tiles[0, 0] = GOAL
        return MapHypothesis(tiles=tiles)


def test_completed_observation_is_the_overlaid_hypothesis():
    env = PrismNavEnv(observation="completed", world_model=_EmptyWithGoal())
    obs, _ = env.reset(seed=4)
    memory = env.memory.tiles
    known = memory != UNKNOWN
    expected = np.where(known, memory, EMPTY)
    if not known[0, 0]:
        expected[0, 0] = GOAL
    np.testing.assert_array_equal(obs, encode_state(expected, env.pos)[0].numpy())


def test_render_draws_world_memory_and_agent():
    env = PrismNavEnv(render_mode="rgb_array")
    env.reset(seed=2)
    for a in (2, 1, 2, 1):
        env.step(a)
    img = env.render()
    cell, gap = render_mod.CELL, render_mod.GAP
    assert img.shape == (10 * cell, 2 * 10 * cell + gap, 3) and img.dtype == np.uint8
    centre = cell // 2
    for panel, tiles in enumerate((env.world.tiles, env.memory.tiles)):
        x0 = panel * (10 * cell + gap)
        for r in range(10):
            for c in range(10):
                pixel = tuple(img[r * cell + centre, x0 + c * cell + centre])
                want = render_mod.AGENT if (r, c) == env.pos else render_mod.COLOURS[int(tiles[r, c])]
                assert pixel == want, (panel, r, c)
    assert PrismNavEnv().render() is None  # no render mode: nothing drawn


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"observation": "pixels"}, "observation must be one of memory, no-memory, completed"),
    ({"render_mode": "human"}, "render_mode must be None or 'rgb_array'"),
    ({"max_steps": 0}, "max_steps must be >= 1"),
    ({"randomness_levels": [1.5]}, "randomness_levels must be"),
    ({"observation": "completed", "world_model": 3}, "world_model must be a registered"),
], ids=["observation", "render-mode", "max-steps", "levels", "world-model"])
def test_bad_arguments_say_what_is_accepted(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PrismNavEnv(**kwargs)


def test_unknown_reset_option_and_step_before_reset():
    env = PrismNavEnv()
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"level": 0.5})
