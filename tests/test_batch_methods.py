"""Batch methods of the learned plug-ins (issue 11): GAN ``predict_batch``, DQN ``act_batch``.

Oracles: the GAN's fast path against the plain inference written out with the
reference encoding (``encode_input``) and clamp (``clamp_goal``) on the same
numpy noise; batch entries against single calls; DQN batched actions against
``act`` on many random states (equal: near-ties are settled by the single forward).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from planners.dqn.checkpoints import DEFAULT_DIR, checkpoint_path, load_checkpoint
from planners.dqn.policy import DQNGANPolicy, DQNMemoryPolicy, DQNNoMemoryPolicy
from prism_plan.core.encoding import encode_input
from prism_plan.contracts.interfaces import View
from prism_plan.core.tiles import EMPTY, GOAL, NUM_CHANNELS, SLIPPERY, UNKNOWN, WALL, decode_classes
from worldmodels.gan.config import GANConfig
from worldmodels.gan.model import GANWorldModel, NoMemoryGANWorldModel, clamp_goal
from worldmodels.gan.networks import generator_forward, generator_shapes, init_params


def _params(lidar: bool, seed: int = 0) -> dict[str, torch.Tensor]:
    shapes = generator_shapes(GANConfig(), 12 if lidar else 10, 10)
    return init_params(shapes, torch.Generator().manual_seed(seed))


def _random_view(rng: np.random.Generator, goal: bool, lidar: bool) -> View:
    memory = np.full((10, 10), UNKNOWN, dtype=np.int64)
    known = rng.random((10, 10)) < rng.uniform(0.1, 0.9)
    memory[known] = rng.choice([EMPTY, WALL, SLIPPERY], size=int(known.sum()))
    if goal:
        memory[tuple(rng.integers(0, 10, 2))] = GOAL
    visible = known & (rng.random((10, 10)) < 0.5)
    observation = np.where(visible, memory, UNKNOWN)
    pos = (int(rng.integers(10)), int(rng.integers(10)))
    return View(memory=memory, observation=observation, visible=visible,
                lidar=rng.random((2, 10, 10)).astype(np.float32) if lidar else None,
                position=pos, visits=(pos,), step=0)


def _views(n: int, lidar: bool = False, seed: int = 0) -> list[View]:
    rng = np.random.default_rng(seed)
    return [_random_view(rng, goal=i % 2 == 0, lidar=lidar) for i in range(n)]


def _reference(model: GANWorldModel, view: View, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The plain inference on ``rng``'s noise: encode_input, forward, jitter, clamp_goal, softmax, overlay."""
    cfg = model.cfg
    known, obs = model.inputs(view)
    noise = torch.from_numpy(rng.standard_normal(cfg.noise_dim + NUM_CHANNELS * 100, dtype=np.float32))
    x = torch.from_numpy(encode_input(known, obs, view.lidar if model.lidar else None).reshape(1, -1))
    logits = generator_forward(model.params, x, noise[None, :cfg.noise_dim]).view(1, NUM_CHANNELS, 10, 10)
    logits = logits + cfg.logit_jitter * noise[cfg.noise_dim:].view(1, NUM_CHANNELS, 10, 10)
    probs = torch.softmax(clamp_goal(logits, known[None], cfg.goal_clamp), 1)[0].numpy()
    tiles = np.where(known != UNKNOWN, known, decode_classes(probs.argmax(0)))
    return tiles, probs


@pytest.mark.parametrize("cls,lidar", [(GANWorldModel, False), (NoMemoryGANWorldModel, False),
                                       (GANWorldModel, True)], ids=["gan", "no-memory", "gan-lidar"])
def test_gan_predict_is_the_plain_inference_on_the_episode_rng(cls, lidar):
    model = cls(_params(lidar), lidar=lidar)
    for i, view in enumerate(_views(12, lidar)):
        hyp = model.predict(view, np.random.default_rng(i))
        tiles, probs = _reference(model, view, np.random.default_rng(i))
        assert np.array_equal(hyp.tiles, tiles)
        known, _ = model.inputs(view)
        unknown = known == UNKNOWN
        assert np.allclose(hyp.probs[:, unknown], probs[:, unknown], atol=1e-5)
        assert np.array_equal(hyp.probs[:, ~unknown].argmax(0), known[~unknown])   # known: one-hot
        assert np.allclose(hyp.probs.sum(0), 1.0, atol=1e-5)


@pytest.mark.parametrize("cls", [GANWorldModel, NoMemoryGANWorldModel], ids=["gan", "no-memory"])
@pytest.mark.parametrize("samples", [0, 3], ids=["no-samples", "3-samples"])
def test_gan_predict_batch_entries_equal_single_predicts(cls, samples):
    model = cls(_params(False), GANConfig(belief_samples=samples))
    views = _views(30)
    singles = [np.random.default_rng(100 + i) for i in range(30)]
    batched = [np.random.default_rng(100 + i) for i in range(30)]
    one = [model.predict(v, r) for v, r in zip(views, singles)]
    many = model.predict_batch(views, batched)
    for a, b, r1, r2 in zip(one, many, singles, batched):
        assert np.array_equal(a.tiles, b.tiles)
        assert np.allclose(a.probs, b.probs, atol=1e-5)
        assert (a.samples is None) == (samples == 0)
        if samples:
            assert np.array_equal(a.samples, b.samples)
        # Each generator was drawn from exactly as much either way.
        assert r1.bit_generator.state == r2.bit_generator.state


def test_gan_batch_entry_does_not_depend_on_its_batch_partners():
    model = GANWorldModel(_params(False))
    views = _views(20)
    alone = model.predict_batch(views[3:4], [np.random.default_rng(7)])[0]
    shared = model.predict_batch(views, [np.random.default_rng(7 if i == 3 else 50 + i) for i in range(20)])[3]
    assert np.array_equal(alone.tiles, shared.tiles)
    assert np.allclose(alone.probs, shared.probs, atol=1e-5)


def test_gan_samples_are_complete_maps_with_one_goal_that_keep_the_evidence():
    model = GANWorldModel(_params(False, seed=3), GANConfig(belief_samples=4))
    plain = GANWorldModel(_params(False, seed=3))
    for i, view in enumerate(_views(10)):
        hyp = model.predict(view, np.random.default_rng(i))
        assert hyp.samples.shape == (4, 10, 10)
        known = view.memory != UNKNOWN
        for sample in hyp.samples:
            assert (sample != UNKNOWN).all() and (sample == GOAL).sum() == 1
            assert np.array_equal(sample[known], view.memory[known])
            if (view.memory == GOAL).any():
                assert sample[view.memory == GOAL].item() == GOAL
        # Draw 0 makes tiles and probs, so K does not change them.
        ref = plain.predict(view, np.random.default_rng(i))
        assert np.array_equal(hyp.tiles, ref.tiles) and np.allclose(hyp.probs, ref.probs)
        assert not all(np.array_equal(hyp.samples[0], s) for s in hyp.samples[1:])


def test_gan_belief_samples_must_be_non_negative():
    with pytest.raises(ValueError, match="belief_samples"):
        GANConfig(belief_samples=-1)


def _random_states(n: int, seed: int) -> tuple[list[np.ndarray], list[View]]:
    rng = np.random.default_rng(seed)
    maps, views = [], []
    for _ in range(n):
        v = _random_view(rng, goal=bool(rng.integers(2)), lidar=False)
        maps.append(np.where(rng.random((10, 10)) < 0.5, v.memory, rng.integers(0, 4, (10, 10))))
        views.append(dataclasses.replace(v, step=1))  # mid-episode: step 0 starts a fresh DQN cache
    return maps, views


def _shipped(cls):
    path = checkpoint_path(DEFAULT_DIR, cls.checkpoint_input, 1)
    if not path.exists():
        pytest.skip("no shipped DQN checkpoints")
    net, meta = load_checkpoint(path)
    return cls(net, meta, cache_size=0)


@pytest.mark.parametrize("cls", [DQNMemoryPolicy, DQNGANPolicy, DQNNoMemoryPolicy],
                         ids=["dqn-memory", "dqn-gan", "dqn-no-memory"])
def test_dqn_act_batch_agrees_with_act(cls):
    policy = _shipped(cls)
    maps, views = _random_states(500, seed=11)
    single = [policy.act(m, v) for m, v in zip(maps, views)]
    batched = []
    for s in range(0, len(maps), 100):
        batched += policy.act_batch(maps[s:s + 100], views[s:s + 100])
    # Near-ties of the batched forward are settled by the single forward: the actions are act()'s.
    assert batched == single


def test_dqn_act_batch_uses_and_fills_the_cache():
    policy = _shipped(DQNMemoryPolicy)
    policy._cache_size = 100
    maps, views = _random_states(10, seed=5)
    first = policy.act_batch(maps + maps[:3], views + views[:3])   # repeats inside one batch
    assert first[10:] == first[:3] and len(policy._cache) == 10
    policy.net = None   # every answer must now come from the cache
    assert policy.act_batch(maps, views) == first[:10]
    assert [policy.act(m, v) for m, v in zip(maps, views)] == first[:10]


def test_batch_methods_reject_mismatched_lengths():
    model = GANWorldModel(_params(False))
    with pytest.raises(ValueError, match="2 views but 1"):
        model.predict_batch(_views(2), [np.random.default_rng(0)])
    assert model.predict_batch([], []) == []
    policy = _shipped(DQNMemoryPolicy)
    maps, views = _random_states(2, seed=1)
    with pytest.raises(ValueError, match="2 maps but 1"):
        policy.act_batch(maps, views[:1])


@pytest.mark.parametrize("lead,settled", [(1e-6, True), (1.0, False)], ids=["near-tie", "clear"])
def test_dqn_near_ties_of_a_batch_are_settled_by_the_single_forward(lead, settled):
    # A batched forward rounds differently from act()'s single one; between near-equal Q-values the
    # argmax could flip, and a cached flip would be served to every later episode of the process (a row
    # would depend on which batch-mates, or earlier units, met the state first).  Near-ties are decided
    # by the single forward, so act_batch's actions and the cache hold act()'s answers.
    policy = _shipped(DQNMemoryPolicy)
    policy._cache_size = 100
    with torch.no_grad():   # actions 0 and 1 lead by `lead`; 2 and 3 far behind
        fc2 = policy.net.fc2
        fc2.weight[1] = fc2.weight[0]
        fc2.bias[1] = fc2.bias[0] + lead
        fc2.weight[2:] = 0.0
        fc2.bias[2:] = -100.0
    sizes = []
    policy.net.register_forward_hook(lambda module, args, out: sizes.append(args[0].shape[0]))
    maps, views = _random_states(8, seed=3)
    actions = policy.act_batch(maps, views)
    assert sizes == ([8] + [1] * 8 if settled else [8])
    fresh = _shipped(DQNMemoryPolicy)
    fresh.net.load_state_dict(policy.net.state_dict())
    assert actions == [fresh.act(m, v) for m, v in zip(maps, views)]
    assert len(policy._cache) == 8   # settled actions are cached: the next batch needs no forward
    assert policy.act_batch(maps, views) == actions and len(sizes) == (9 if settled else 1)
