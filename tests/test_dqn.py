"""DQN baseline: network, environment, schedules, replay, target sync, determinism."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from planners.dqn.algorithm import DQNTrainer
from planners.dqn.config import DQNConfig
from planners.dqn.env import NavigationEnv
from planners.dqn.network import IN_CHANNELS, QNetwork, encode_state, encode_states, parameter_count
from planners.dqn.replay import ReplayBuffer
from prism_plan.core.dynamics import StepOutcome, reward
from prism_plan.core.encoding import one_hot
from prism_plan.core.tiles import EMPTY, GOAL, WALL
from prism_plan.core.worlds import World

TINY = DQNConfig(episodes=4, max_steps=25, batch_size=8, learning_starts=16, train_freq=2,
                 target_sync=40, n_envs=2)


def test_network_layers_and_parameter_count():
    net = QNetwork(10)
    assert [tuple(p.shape) for p in net.parameters()] == [
        (32, 6, 3, 3), (32,), (64, 32, 3, 3), (64,), (64, 64, 3, 3), (64,),
        (512, 6400), (512,), (4, 512), (4,)]
    # 1,760 + 18,496 + 36,928 + 3,277,312 + 2,052
    assert parameter_count(net) == 3_336_548
    assert net(torch.zeros(7, IN_CHANNELS, 10, 10)).shape == (7, 4)


def test_state_encoding_is_one_hot_plus_position():
    tiles = np.random.default_rng(0).integers(-1, 4, size=(10, 10))
    state = encode_state(tiles, (3, 7))[0].numpy()
    assert state.shape == (6, 10, 10)
    np.testing.assert_array_equal(state[:5], one_hot(tiles))
    assert state[5].sum() == 1.0 and state[5, 3, 7] == 1.0
    batch = encode_states(torch.from_numpy(np.stack([tiles, tiles])), torch.tensor([[0, 0], [9, 9]]))
    assert batch[1, 5, 9, 9] == 1.0 and batch[1, 5].sum() == 1.0


@pytest.mark.parametrize(("bumped", "goal", "expected"),
                         [(False, False, -0.1), (True, False, -0.5), (False, True, 10.0)],
                         ids=["step", "bump", "goal"])
def test_reward_schedule(bumped, goal, expected):
    outcome = StepOutcome(next_pos=(0, 0), bumped=bumped, reached_goal=goal)
    assert reward(outcome, DQNConfig()) == pytest.approx(expected)


def _corridor_world() -> World:
    tiles = np.full((10, 10), EMPTY, dtype=np.int64)
    tiles[1, 0] = WALL
    tiles[0, 2] = GOAL
    return World(tiles=tiles, start=(0, 0), goal=(0, 2))


@pytest.mark.parametrize(("action", "where"), [(0, "border"), (3, "border"), (1, "wall")],
                         ids=["north-off-grid", "west-off-grid", "south-into-wall"])
def test_bump_keeps_agent_in_place_and_counts(action, where):
    env = NavigationEnv(DQNConfig(), "memory")
    env.reset(_corridor_world())
    res = env.step(action)
    assert res.bumped and env.pos == (0, 0) and env.steps == 1
    assert res.reward == pytest.approx(-0.5) and not res.terminated


def test_goal_ends_episode_and_cap_truncates():
    env = NavigationEnv(DQNConfig(max_steps=3), "memory")
    env.reset(_corridor_world())
    assert env.step(2).reward == pytest.approx(-0.1)
    res = env.step(2)
    assert res.terminated and res.reward == pytest.approx(10.0) and env.pos == (0, 2)
    env.reset(_corridor_world())
    results = [env.step(0) for _ in range(3)]
    assert [r.truncated for r in results] == [False, False, True]


def test_no_memory_state_is_current_view_memory_state_accumulates():
    world = _corridor_world()
    mem, fov = NavigationEnv(DQNConfig(), "memory"), NavigationEnv(DQNConfig(), "no-memory")
    for env in (mem, fov):
        env.reset(world)
        for _ in range(4):
            env.step(2)  # east, along row 0
    assert (mem.state() != -1).sum() > (fov.state() != -1).sum()
    assert mem.state()[1, 0] == WALL and fov.state()[1, 0] == -1  # seen at the start, out of view now


@pytest.mark.parametrize(("episode", "expected"), [(0, 1.0), (1, 0.995), (100, 0.995 ** 100),
                                                   (597, 0.995 ** 597), (598, 0.05), (5000, 0.05)],
                         ids=["start", "one", "hundred", "last-above-floor", "floor", "late"])
def test_epsilon_schedule(episode, expected):
    assert DQNConfig().epsilon(episode) == pytest.approx(expected)


def test_replay_buffer_wraps_around():
    buf = ReplayBuffer(3, (2, 2))
    for i in range(5):
        buf.add(np.full((2, 2), i), (i % 2, 0), i % 4, float(i), i == 4, np.full((2, 2), i + 1), (0, 1))
    assert len(buf) == 3 and buf.next_index == 2
    assert buf.reward.tolist() == [3.0, 4.0, 2.0]  # the two oldest were overwritten
    assert buf.tiles[0, 0, 0] == 3 and buf.done.tolist() == [0.0, 1.0, 0.0]
    batch = buf.sample(50, np.random.default_rng(0))
    assert set(batch["reward"].tolist()) == {2.0, 3.0, 4.0}


class _RecordingTrainer(DQNTrainer):
    def __init__(self, *args, **kwargs):
        self.syncs: list[int] = []
        super().__init__(*args, **kwargs)

    def sync_target(self) -> None:
        super().sync_target()
        self.syncs.append(getattr(self, "env_steps", 0))


def test_target_network_syncs_every_target_sync_steps():
    tr = _RecordingTrainer(TINY, "memory", 1)
    tr.train()
    assert tr.env_steps >= 2 * TINY.target_sync
    assert tr.syncs == [0] + list(range(TINY.target_sync, tr.env_steps + 1, TINY.target_sync))
    assert tr.updates == (tr.env_steps - TINY.learning_starts) // TINY.train_freq + 1
    # Between syncs the target lags the online network.
    assert not torch.equal(tr.target.fc1.weight.float(), tr.online.fc1.weight)
    tr.sync_target()
    torch.testing.assert_close(tr.target.fc1.weight.float(), tr.online.fc1.weight.to(tr.target.fc1.weight.dtype).float())


def test_training_is_deterministic_under_a_seed():
    a, b, c = (DQNTrainer(TINY, "no-memory", s) for s in (3, 3, 4))
    for tr in (a, b, c):
        tr.train()
    assert a.curve == b.curve and a.updates > 0
    for pa, pb in zip(a.online.parameters(), b.online.parameters()):
        assert torch.equal(pa, pb)
    assert a.curve != c.curve


def test_training_episodes_use_fresh_worlds_over_all_levels():
    tr = DQNTrainer(DQNConfig(), "memory", 1)
    worlds = [tr.world_for(k)[0] for k in range(60)]
    assert len({w.tiles.tobytes() for w in worlds}) == 60
    assert {w.randomness for w in worlds} == {0.0, 0.25, 0.5, 0.75, 1.0}
    assert np.array_equal(tr.world_for(5)[0].tiles, worlds[5].tiles)


@pytest.mark.parametrize("field", ["episodes", "batch_size", "n_envs"])
def test_config_rejects_nonpositive(field):
    with pytest.raises(ValueError, match=field):
        DQNConfig(**{field: 0})


def test_cached_target_values_train_like_per_batch_targets():
    """The target-value cache is a speed choice: the learning is the same (bf16 off for exactness)."""
    from dataclasses import replace
    cfg = replace(TINY, train_freq=1, target_sync=30, n_envs=3, bf16=False)
    runs = {}
    for mode in ("per-batch", "cached"):
        tr = DQNTrainer(replace(cfg, target_values=mode), "memory", 1)
        tr.train()
        runs[mode] = tr
    assert runs["cached"].cache_targets and not runs["per-batch"].cache_targets
    assert runs["cached"].env_steps > 2 * 30  # several syncs happened
    for pa, pb in zip(runs["per-batch"].online.parameters(), runs["cached"].online.parameters()):
        torch.testing.assert_close(pa, pb, rtol=1e-5, atol=1e-6)
    b = runs["cached"].buffer
    direct = runs["cached"].target_values(b.next_tiles[: b.size], b.next_pos[: b.size]).numpy()
    np.testing.assert_allclose(b.next_value[: b.size], direct, rtol=1e-5, atol=1e-6)
