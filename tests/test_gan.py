"""GAN world model: networks, losses, inference (jitter, goal clamp, overlay, resampling), checkpoints."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import torch

from prism_plan.runs.config import load_config
from prism_plan.contracts.interfaces import PluginContext, View
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN, WALL
from worldmodels.gan.checkpoints import CheckpointError, _atomic, generator_path, load_generator
from worldmodels.gan.config import GANConfig
from worldmodels.gan.losses import discriminator_loss, generator_loss, goal_terms
from worldmodels.gan.model import GANWorldModel, NoMemoryGANWorldModel, clamp_goal
from worldmodels.gan.networks import (
    Discriminator,
    Generator,
    count_parameters,
    discriminator_shapes,
    generator_shapes,
)
from worldmodels.gan.run_state import save_state
from worldmodels.gan.training import EnsembleTrainer

TINY = GANConfig(epochs=2, batch_size=32, initial_samples=48, refresh_samples=16, refresh_every=1)


@pytest.fixture(scope="module")
def ckpt_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("gan-ckpt")
    tr = EnsembleTrainer(TINY, [1, 2], 0)
    tr.train()
    save_state(tr, out)
    return out


def _view(memory: np.ndarray, observation: np.ndarray | None = None) -> View:
    obs = memory if observation is None else observation
    return View(memory=memory, observation=obs, visible=obs != UNKNOWN, lidar=None, position=(0, 0),
                visits=((0, 0),), step=0)


def _memory(rng: np.random.Generator, goal: bool) -> np.ndarray:
    mem = np.full((10, 10), UNKNOWN)
    known = rng.random((10, 10)) < 0.4
    mem[known] = rng.choice([EMPTY, WALL], size=int(known.sum()))
    if goal:
        mem[3, 4] = GOAL
    return mem


@pytest.mark.parametrize("lidar,g_params", [(False, 297_844), (True, 323_444)], ids=["10-channel", "12-channel-lidar"])
def test_parameter_counts_follow_the_paper_layers(lidar, g_params):
    cfg = GANConfig()
    channels = 12 if lidar else 10
    assert count_parameters(generator_shapes(cfg, channels, 10)) == g_params
    assert count_parameters(discriminator_shapes(cfg, 10)) == 500 * 128 + 128 + 128 * 64 + 64 + 64 + 1


def test_network_shapes():
    cfg = GANConfig()
    g, d = Generator(cfg, 10, 10), Discriminator(cfg, 10)
    logits = g(torch.zeros(3, 10, 10, 10), torch.zeros(3, 32))
    assert logits.shape == (3, 5, 10, 10)
    assert d(torch.softmax(logits, 1)).shape == (3, 1)


def _loss_inputs(logits):
    k, b, _, n = logits.shape
    target = torch.zeros(k, b, n, dtype=torch.long)
    known = torch.zeros(k, b, n, dtype=torch.bool)
    known[..., : n // 2] = True
    return target, known, torch.zeros(k, b, dtype=torch.bool), torch.zeros(k, b, 1)


def test_reconstruction_terms_separate_known_and_unknown_cells():
    logits = torch.zeros(1, 2, 5, 100)
    target, known, gk, d_logit = _loss_inputs(logits)
    logits[:, :, 0, :50] = 50.0          # perfect on the known half, uniform on the unknown half
    terms = generator_loss(GANConfig(), logits, target, known, gk, d_logit)
    assert terms["recon_known"].item() == pytest.approx(0.0, abs=1e-6)
    assert terms["recon_unknown"].item() == pytest.approx(math.log(5), rel=1e-6)
    assert terms["adv"].item() == pytest.approx(math.log(2), rel=1e-6)  # D(fake) = 0.5, target 1


def test_total_is_the_weighted_sum_of_the_four_terms():
    cfg = GANConfig()
    logits = torch.randn(2, 3, 5, 100)
    target, known, gk, _ = _loss_inputs(logits)
    t = generator_loss(cfg, logits, target, known, gk, torch.randn(2, 3, 1))
    expected = 0.25 * t["adv"] + 1.0 * t["recon_unknown"] + 2.0 * t["recon_known"] + 0.005 * t["goal"]
    assert torch.allclose(t["total"], expected)
    assert torch.allclose(t["goal"], t["goal_bce"] + 0.5 * t["goal_entropy"] + 0.5 * t["goal_sum"])
    assert t["total"].shape == (2,)


@pytest.mark.parametrize("mass,expected", [(1.0, 0.0), (3.0, 4.0), (0.0, 1.0)], ids=["sums-to-1", "sums-to-3", "no-goal"])
def test_goal_sum_term(mass, expected):
    p = torch.full((1, 1, 100), mass / 100)
    _, _, s = goal_terms(p, torch.zeros_like(p), torch.zeros(1, 1, 100, dtype=torch.bool), torch.zeros(1, 1, dtype=torch.bool))
    assert s.item() == pytest.approx(expected, abs=1e-6)


def test_goal_entropy_is_high_when_diffuse_and_zero_when_peaked():
    diffuse = torch.full((1, 1, 100), 0.01)
    peaked = torch.zeros(1, 1, 100)
    peaked[..., 7] = 1.0
    none = torch.zeros(1, 1, 100, dtype=torch.bool)
    flag = torch.zeros(1, 1, dtype=torch.bool)
    assert goal_terms(diffuse, diffuse, none, flag)[1].item() == pytest.approx(math.log(100), rel=1e-5)
    assert goal_terms(peaked, peaked, none, flag)[1].item() == pytest.approx(0.0, abs=1e-5)


def test_goal_bce_counts_known_cells_only_when_the_goal_is_in_memory():
    p = torch.full((1, 2, 100), 0.5)
    target = torch.zeros_like(p)
    known = torch.ones(1, 2, 100, dtype=torch.bool)
    seen = torch.tensor([[True, False]])
    bce, _, _ = goal_terms(p, target, known, seen)
    assert bce.item() == pytest.approx(math.log(2), rel=1e-5)
    bce_none, _, _ = goal_terms(p, target, known, torch.zeros(1, 2, dtype=torch.bool))
    assert bce_none.item() == 0.0


def test_discriminator_loss_uses_smoothed_labels():
    best_real = torch.full((1, 4, 1), math.log(0.95 / 0.05))     # the minimiser for label 0.95
    best_fake = torch.full((1, 4, 1), math.log(0.05 / 0.95))
    h = -(0.95 * math.log(0.95) + 0.05 * math.log(0.05))
    assert discriminator_loss(GANConfig(), best_real, best_fake).item() == pytest.approx(h, rel=1e-5)


def test_goal_clamp_pins_the_known_goal():
    logits = torch.randn(2, 5, 10, 10)
    mem = np.full((2, 10, 10), UNKNOWN)
    mem[0, 3, 4] = GOAL
    out = clamp_goal(logits, mem, 1e4)
    probs = torch.softmax(out, 1)
    assert probs[0, GOAL, 3, 4] > 0.999
    assert probs[0, GOAL].sum() == pytest.approx(probs[0, GOAL, 3, 4].item(), abs=1e-6)
    assert torch.equal(out[1], logits[1])   # no goal known: untouched


@pytest.mark.parametrize("goal", [True, False], ids=["goal-known", "goal-unseen"])
def test_overlay_never_overrides_memory(ckpt_dir, goal):
    model = GANWorldModel.load(generator_path(ckpt_dir, 1))
    rng = np.random.default_rng(3)
    for _ in range(10):
        mem = _memory(rng, goal)
        hyp = model.predict(_view(mem), rng)
        known = mem != UNKNOWN
        assert np.array_equal(hyp.tiles[known], mem[known])
        assert hyp.probs.shape == (5, 10, 10)
        assert np.allclose(hyp.probs.sum(0), 1.0, atol=1e-5)
        assert (hyp.tiles != UNKNOWN).all()
        if goal:
            assert list(zip(*np.nonzero(hyp.tiles == GOAL))) == [(3, 4)]


def test_resampling_draws_fresh_noise_from_the_rng(ckpt_dir):
    model = GANWorldModel.load(generator_path(ckpt_dir, 1))
    mem = _memory(np.random.default_rng(0), False)
    a = model.predict(_view(mem), np.random.default_rng(1)).probs
    b = model.predict(_view(mem), np.random.default_rng(2)).probs
    again = model.predict(_view(mem), np.random.default_rng(1)).probs
    assert np.array_equal(a, again)
    assert not np.allclose(a, b)
    rng = np.random.default_rng(5)   # successive calls on one rng differ too
    assert not np.allclose(model.predict(_view(mem), rng).probs, model.predict(_view(mem), rng).probs)


def test_no_memory_model_sees_only_the_current_view(ckpt_dir):
    model = NoMemoryGANWorldModel.load(generator_path(ckpt_dir, 1))
    assert model.overlay_source == "observation" and model.stochastic
    obs = np.full((10, 10), UNKNOWN)
    obs[0:3, 0:3] = EMPTY
    mem_a, mem_b = obs.copy(), obs.copy()
    mem_b[8, 8] = GOAL
    mem_b[5, :] = WALL
    a = model.predict(_view(mem_a, obs), np.random.default_rng(4))
    b = model.predict(_view(mem_b, obs), np.random.default_rng(4))
    assert np.array_equal(a.probs, b.probs)


def test_from_context_loads_checkpoint_estimate_plus_one(ckpt_dir):
    cfg = load_config("paper")
    cfg = cfg.with_section("gan", dataclasses.replace(cfg.gan, checkpoint_dir=str(ckpt_dir)))
    model = GANWorldModel.from_context(PluginContext(cfg, estimate=1))
    assert model.meta["seed"] == 2
    assert torch.equal(model.params["w1"], load_generator(generator_path(ckpt_dir, 2),
                                                          generator_shapes(GANConfig(), 10, 10))[0]["w1"])


def test_save_load_round_trip(ckpt_dir):
    tensors, meta = load_generator(generator_path(ckpt_dir, 1), generator_shapes(GANConfig(), 10, 10))
    assert meta["epochs_done"] == 2 and meta["seed"] == 1 and len(meta["history"]) == 2
    assert meta["package_version"] and "data" in meta["data_seed_stream"]
    assert set(tensors) == {"w1", "b1", "w2", "b2", "w3", "b3"}


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        GANWorldModel.load(tmp_path / "seed-9.safetensors")


def test_corrupt_checkpoint_is_a_clear_error(ckpt_dir, tmp_path):
    bad = tmp_path / "seed-1.safetensors"
    bad.write_bytes(b"\x00garbage" * 10)
    (tmp_path / "seed-1.json").write_text((ckpt_dir / "seed-1.json").read_text())
    with pytest.raises(CheckpointError, match="corrupt"):
        GANWorldModel.load(bad)
    (tmp_path / "seed-1.json").write_text("{not json")
    bad.write_bytes((ckpt_dir / "seed-1.safetensors").read_bytes())
    with pytest.raises(CheckpointError, match="JSON"):
        GANWorldModel.load(bad)


def test_wrong_shape_checkpoint_is_a_clear_error(ckpt_dir):
    cfg = load_config("paper", overrides={"sensors": {"lidar": True}})
    with pytest.raises(ValueError, match="shape"):
        GANWorldModel.load(generator_path(ckpt_dir, 1), cfg)


def test_a_failed_write_leaves_the_old_file_intact(tmp_path):
    target = tmp_path / "seed-1.json"
    target.write_text("old")

    def broken(tmp: str) -> None:
        Path(tmp).write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError):
        _atomic(target, broken)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seed-1.json"]


def test_shipped_checkpoints_load_and_say_how_they_were_made():
    from worldmodels.gan.checkpoints import SHIPPED_DIR
    # The package ships five generators: missing ones are a packaging failure, not a skip.
    paths = sorted(SHIPPED_DIR.glob("seed-*.safetensors"))
    assert [p.name for p in paths] == [f"seed-{k}.safetensors" for k in range(1, 6)]
    for k, path in enumerate(paths, start=1):
        model = GANWorldModel.load(path)
        assert model.meta["seed"] == k and model.meta["epochs_done"] == GANConfig().epochs  # paper: 1,750
        assert len(model.meta["history"]) == model.meta["epochs_done"]


def test_lidar_generator_trains_and_predicts_with_12_channels():
    from prism_plan.core.sensing import SensorConfig
    from worldmodels.gan.evaluation import evaluate_model, make_snapshots
    sensors = SensorConfig(lidar=True)
    tr = EnsembleTrainer(dataclasses.replace(TINY, epochs=1), [1], 0, sensors=sensors)
    tr.train()
    assert tr.g["w1"].shape == (1, 1200, 128)
    model = GANWorldModel(tr.generator_params(0), TINY, lidar=True)
    snaps = make_snapshots(1, (0.5,), 0, sensors=sensors)
    assert snaps.lidar.shape == (4, 2, 10, 10)
    metrics = evaluate_model(model, snaps, samples=2)
    assert metrics["unknown_cells"] == int((snaps.memory == UNKNOWN).sum()) > 0
    assert not math.isnan(metrics["unknown_cell_accuracy"])


def test_a_confident_goal_logit_keeps_the_loss_and_its_gradient_finite():
    """p_goal rounds to exactly 1.0 in float32 here; log(1 - p) of the probability would be -inf."""
    logits = torch.zeros(1, 2, 5, 100)
    logits[:, :, GOAL, 5] = 120.0
    logits[:, :, 0, 7] = -200.0
    logits.requires_grad_(True)
    target, known, _, d_logit = _loss_inputs(logits)
    terms = generator_loss(GANConfig(), logits, target, known, torch.tensor([[True, False]]), d_logit)
    terms["total"].sum().backward()
    assert all(bool(torch.isfinite(v).all()) for v in terms.values())
    assert bool(torch.isfinite(logits.grad).all())
