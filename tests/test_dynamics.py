"""One environment step: the rules, and training and evaluation agreeing on them."""

from __future__ import annotations

import numpy as np
import pytest

from planners.dqn.config import DQNConfig
from planners.dqn.env import NavigationEnv
from prism_plan.core import dynamics
from prism_plan.episodes.navigation import NavigationConfig, bfs_distance, run_episode
from prism_plan.core.tiles import ACTIONS, EMPTY, GOAL, SLIPPERY, WALL
from prism_plan.core.worlds import World, generate_world
from worldmodels.memory_only import MemoryOnlyWorldModel


def _tiles() -> np.ndarray:
    t = np.full((4, 4), EMPTY, dtype=np.int64)
    t[1, 0] = WALL
    t[0, 1] = SLIPPERY
    t[0, 2] = GOAL
    return t


@pytest.mark.parametrize(("pos", "action", "next_pos", "bumped", "goal"), [
    ((0, 0), 0, (0, 0), True, False),     # north off the grid
    ((0, 0), 3, (0, 0), True, False),     # west off the grid
    ((0, 0), 1, (0, 0), True, False),     # south into the wall
    ((0, 0), 2, (0, 1), False, False),    # east onto slippery: moves like empty
    ((0, 1), 2, (0, 2), False, True),     # east onto the goal
    ((3, 3), 1, (3, 3), True, False),     # south off the far border
    ((3, 3), 2, (3, 3), True, False),     # east off the far border
    ((2, 0), 0, (2, 0), True, False),     # north into the wall
    ((2, 1), 3, (2, 0), False, False),
    ((1, 2), 0, (0, 2), False, True),
], ids=["north-off", "west-off", "south-wall", "east-slippery", "east-goal", "south-off-far",
        "east-off-far", "north-wall", "west-free", "north-goal"])
def test_step_moves_bumps_and_goal(pos, action, next_pos, bumped, goal):
    out = dynamics.step(_tiles(), pos, action)
    assert (out.next_pos, out.bumped, out.reached_goal, out.terminated) == (next_pos, bumped, goal, goal)


@pytest.mark.parametrize("action", [-1, 4, 1.5, "north", None], ids=["minus-one", "four", "float",
                                                                       "string", "none"])
def test_step_rejects_actions_outside_the_four(action):
    with pytest.raises(ValueError, match="action must be an integer 0..3"):
        dynamics.step(_tiles(), (2, 2), action)


@pytest.mark.parametrize("connectivity,action,accepted", [
    (4, 4, "0..3 (north, south, east, west)"),
    (8, 8, "0..7 (north, south, east, west, north-east, north-west, south-east, south-west)"),
], ids=["4-connected", "8-connected"])
def test_a_rejected_action_is_told_the_accepted_ones(connectivity, action, accepted):
    with pytest.raises(ValueError) as err:
        dynamics.step(_tiles(), (2, 2), action, connectivity=connectivity)
    assert f"action must be an integer {accepted}, got {action!r}" == str(err.value)


def test_numpy_integer_actions_are_accepted():
    assert dynamics.step(_tiles(), (2, 2), np.int64(2)).next_pos == (2, 3)


def test_step_batch_equals_step_one_by_one():
    rng = np.random.default_rng(4)
    worlds = np.stack([generate_world(6, float(r), np.random.default_rng(i)).tiles
                       for i, r in enumerate(rng.random(5))])
    index = rng.integers(0, 5, 400)
    positions = rng.integers(0, 6, (400, 2))
    actions = rng.integers(0, 4, 400)
    nxt, bumped = dynamics.step_batch(worlds, index, positions, actions)
    one = [dynamics.step(worlds[i], tuple(p), a) for i, p, a in zip(index, positions, actions)]
    assert [tuple(p) for p in nxt.tolist()] == [o.next_pos for o in one]
    assert bumped.tolist() == [o.bumped for o in one]
    assert 0 < sum(bumped.tolist()) < 400   # both kinds of move occur


@pytest.mark.parametrize(("bumped", "goal", "expected"),
                         [(False, False, -0.1), (True, False, -0.5), (False, True, 10.0)],
                         ids=["step", "bump", "goal"])
def test_paper_rewards_replace_each_other(bumped, goal, expected):
    out = dynamics.StepOutcome(next_pos=(0, 0), bumped=bumped, reached_goal=goal)
    assert dynamics.reward(out) == pytest.approx(expected)
    assert dynamics.reward(out, DQNConfig()) == pytest.approx(expected)  # the trainer's values are the paper's


@pytest.mark.parametrize(("steps", "goal", "expected"), [(99, False, False), (100, False, True),
                                                         (100, True, False), (101, False, True)],
                         ids=["below-cap", "at-cap", "goal-at-cap-terminates", "past-cap"])
def test_truncation_is_the_cap_without_the_goal(steps, goal, expected):
    out = dynamics.StepOutcome(next_pos=(0, 0), bumped=False, reached_goal=goal)
    assert dynamics.truncated(out, steps, 100) is expected


class _MixedPolicy:
    """Random moves with probability ``p_random``, else a BFS-shortest move on the true world.

    It records every action and what it was shown, so the training environment
    can replay the same sequence.  The shortest moves make many episodes reach the goal.
    """

    world_model = "memory"

    def __init__(self, world: World, rng: np.random.Generator, p_random: float) -> None:
        self.world, self.rng, self.p_random = world, rng, p_random
        self.actions: list[int] = []
        self.memories: list[np.ndarray] = []
        self.observations: list[np.ndarray] = []

    def act(self, hypothesis: np.ndarray, view) -> int:
        self.memories.append(view.memory.copy())
        self.observations.append(view.observation.copy())
        if self.rng.random() < self.p_random:
            a = int(self.rng.integers(4))
        else:
            here = bfs_distance(self.world.tiles, view.position, self.world.goal)
            a = next(i for i, (dr, dc) in enumerate(ACTIONS)
                     if 0 <= view.position[0] + dr < self.world.size
                     and 0 <= view.position[1] + dc < self.world.size
                     and self.world.tiles[view.position[0] + dr, view.position[1] + dc] != WALL
                     and bfs_distance(self.world.tiles, (view.position[0] + dr, view.position[1] + dc),
                                      self.world.goal) == here - 1)
        self.actions.append(a)
        return a


CASES = [(seed, p) for seed in range(12) for p in (1.0, 0.5)]


@pytest.mark.parametrize(("seed", "p_random"), CASES, ids=[f"seed{s}-random{p}" for s, p in CASES])
def test_training_and_evaluation_dynamics_agree(seed, p_random):
    rng = np.random.default_rng(seed)
    world = generate_world(10, float(rng.choice([0.0, 0.5, 1.0])), rng)
    cap = 60
    policy = _MixedPolicy(world, np.random.default_rng(1000 + seed), p_random)
    result = run_episode(world, MemoryOnlyWorldModel(), policy, seed, navigation=NavigationConfig(max_steps=cap))
    assert result.policy_steps == len(policy.actions) == result.steps

    mem, fov = NavigationEnv(DQNConfig(max_steps=cap), "memory"), NavigationEnv(DQNConfig(max_steps=cap), "no-memory")
    path, bumps, last = [world.start], 0, None
    for env in (mem, fov):
        env.reset(world)
    for t, a in enumerate(policy.actions):
        # The trainer's state at step t is what the evaluated policy was shown at step t.
        np.testing.assert_array_equal(mem.state(), policy.memories[t])
        np.testing.assert_array_equal(fov.state(), policy.observations[t])
        last = mem.step(a)
        fov.step(a)
        bumps += last.bumped
        path.append(mem.pos)
        assert fov.pos == mem.pos
        assert not (last.terminated or last.truncated) or t == len(policy.actions) - 1
    assert path == result.path
    assert bumps == result.bumps
    assert last.terminated == result.success
    assert last.truncated == (result.terminated == "step-cap")


def test_the_agreement_cases_cover_goals_bumps_and_caps():
    # The agreement test above is only as strong as its cases: they must reach the goal,
    # bump, and hit the cap.
    successes = bumps = caps = 0
    for seed, p_random in CASES:
        rng = np.random.default_rng(seed)
        world = generate_world(10, float(rng.choice([0.0, 0.5, 1.0])), rng)
        policy = _MixedPolicy(world, np.random.default_rng(1000 + seed), p_random)
        r = run_episode(world, MemoryOnlyWorldModel(), policy, seed, navigation=NavigationConfig(max_steps=60))
        successes += r.success
        caps += r.terminated == "step-cap"
        bumps += r.bumps
    assert successes >= 4 and caps >= 4 and bumps >= 20
