"""The U-Net world model: shapes on any grid, the factorised belief, training, resume, checkpoints."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from prism_plan.cli import main
from prism_plan.runs.config import load_config
from prism_plan.contracts.interfaces import PluginContext
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL
from prism_plan.metrics.wm_eval import views
from prism_plan.metrics.worldmodel import make_snapshots
from worldmodels.unet import belief
from worldmodels.unet.checkpoints import SHIPPED_DIR
from worldmodels.unet.config import UNetConfig
from worldmodels.unet.data import make_batch
from worldmodels.unet.model import UNetWorldModel, draw_samples
from worldmodels.unet.network import UNet
from worldmodels.unet.training import Trainer

TINY = UNetConfig(width=4, depth=2, batch_size=8, steps=12, lr=1e-2, checkpoint_every=20)
LEVELS = (0.0, 0.5, 1.0)


@pytest.mark.parametrize("shape", [(3, 3), (7, 11), (10, 10), (16, 13)], ids=lambda s: f"{s[0]}x{s[1]}")
def test_the_network_runs_on_any_grid(shape):
    out = UNet(10, 4, 2)(torch.zeros(2, 10, *shape))
    assert out.shape == (2, 4, *shape)


def _random_case(seed: int, goal_seen: bool):
    rng = np.random.default_rng(seed)
    truth = rng.choice([EMPTY, WALL, SLIPPERY], size=(6, 7))
    truth[4, 2] = GOAL
    memory = np.where(rng.random((6, 7)) < 0.4, truth, UNKNOWN)
    memory[4, 2] = GOAL if goal_seen else UNKNOWN
    return torch.randn(1, 4, 6, 7, generator=torch.Generator().manual_seed(seed)), memory, truth


@pytest.mark.parametrize("goal_seen", [False, True], ids=["goal-unseen", "goal-seen"])
def test_class_probs_are_a_distribution_and_the_loss_is_their_likelihood(goal_seen):
    logits, memory, truth = _random_case(3, goal_seen)
    mem_t, truth_t = torch.from_numpy(memory[None]), torch.from_numpy(truth[None])
    probs = belief.class_probs(logits, mem_t)[0].numpy().astype(np.float64)
    unknown = memory == UNKNOWN
    assert np.allclose(probs.sum(0), 1.0, atol=1e-6)
    assert np.allclose(probs[GOAL].sum(), 1.0, atol=1e-6)           # the goal channel is a posterior
    assert (probs[GOAL][~unknown & (memory != GOAL)] == 0).all()      # a known non-goal cell is never the goal
    known = ~unknown
    assert (probs.argmax(0)[known] == memory[known]).all() and (probs.max(0)[known] == 1).all()
    # Oracle: the joint NLL recomputed from the five-class probabilities.
    g = probs[GOAL]
    nll = 0.0 if goal_seen else -np.log(g[4, 2])
    for r, c in zip(*np.nonzero(unknown & (truth != GOAL))):
        nll -= np.log(probs[truth[r, c], r, c] / (1.0 - g[r, c]))
    total, parts = belief.loss(logits, mem_t, truth_t)
    assert float(total) == pytest.approx(nll / unknown.sum(), rel=1e-5)
    assert parts["loss"] == pytest.approx(float(total), rel=1e-6)


def test_samples_follow_the_probabilities_and_keep_memory():
    logits, memory, _ = _random_case(5, goal_seen=False)
    probs = belief.class_probs(logits, torch.from_numpy(memory[None]))[0].numpy()
    k = 20000
    s = draw_samples(probs, memory, k, np.random.default_rng(0))
    assert ((s == GOAL).reshape(k, -1).sum(1) == 1).all()
    assert (s[:, memory != UNKNOWN] == memory[memory != UNKNOWN]).all()
    for code in (EMPTY, WALL, SLIPPERY, GOAL):
        freq = (s == code).mean(0)
        se = np.sqrt(probs[code] * (1 - probs[code]) / k) + 1e-9
        assert (np.abs(freq - probs[code]) < 5 * se + 1e-3).all(), code


def test_training_lowers_the_held_out_loss():
    held = make_batch(32, np.random.default_rng(99), TINY, LEVELS)
    tr = Trainer(TINY, 1, 0, LEVELS)

    def held_out() -> float:
        with torch.no_grad():
            return belief.loss(tr.net(torch.from_numpy(held.inputs)), torch.from_numpy(held.memory),
                               torch.from_numpy(held.truth))[1]["loss"]
    before = held_out()
    tr.train(TINY.steps)
    assert held_out() < before - 0.1
    assert tr.steps_done == TINY.steps


def test_a_resumed_run_equals_an_uninterrupted_one(tmp_path):
    whole = Trainer(TINY, 2, 0, LEVELS)
    whole.train(8)
    first = Trainer(TINY, 2, 0, LEVELS)
    first.train(5)
    first.save(tmp_path)
    resumed = Trainer(TINY, 2, 0, LEVELS)
    resumed.resume(tmp_path)
    resumed.train(8)
    for (k, a), b in zip(whole.net.state_dict().items(), resumed.net.state_dict().values()):
        assert torch.equal(a, b), k
    other = Trainer(TINY, 3, 0, LEVELS)
    other.train(8)
    assert not torch.equal(whole.net.head.weight, other.net.head.weight)


def _model(samples: int = 4) -> UNetWorldModel:
    tr = Trainer(TINY, 1, 0, LEVELS)
    tr.train(3)
    return UNetWorldModel(tr.net, dataclasses.replace(TINY, samples=samples))


def test_predict_batch_equals_predict_and_tiles_hold_one_goal():
    model = _model()
    vs = views(make_snapshots(2, LEVELS))
    batch = model.predict_batch(vs, [np.random.default_rng(i) for i in range(len(vs))])
    for i, (v, h) in enumerate(zip(vs, batch)):
        single = model.predict(v, np.random.default_rng(i))
        assert np.allclose(h.probs, single.probs, atol=1e-5)
        assert np.array_equal(h.tiles, single.tiles) and np.array_equal(h.samples, single.samples)
        assert (h.tiles == GOAL).sum() == 1 or (v.memory == GOAL).sum() > 1
        known = v.memory != UNKNOWN
        assert np.array_equal(h.tiles[known], v.memory[known])
        if not (v.memory == GOAL).any():
            assert h.probs[GOAL][h.tiles == GOAL][0] == h.probs[GOAL][~known].max()
    assert _model(samples=0).predict(vs[0], np.random.default_rng(0)).samples is None


def test_train_unet_cli_trains_resumes_and_refuses_a_changed_network(tmp_path):
    run = tmp_path / "run"
    r = CliRunner().invoke(main, ["train", "unet", "--profile", "smoke", "--seeds", "1-2", "--out", str(run)])
    assert r.exit_code == 0, r.output
    meta = json.loads((run / "seed-2.json").read_text())
    assert meta["seed"] == 2 and meta["steps_done"] == UNetConfig.PROFILES["smoke"]["steps"]
    more = CliRunner().invoke(main, ["train", "unet", "--profile", "smoke", "--seeds", "2", "--out", str(run),
                                     "--steps", "8"])
    assert more.exit_code == 0, more.output
    assert json.loads((run / "seed-2.json").read_text())["steps_done"] == 8
    toml = tmp_path / "wide.toml"
    toml.write_text("[unet]\nwidth = 5\n")
    bad = CliRunner().invoke(main, ["train", "unet", "--profile", "smoke", "--seeds", "1", "--out", str(run),
                                    "--steps", "9", "--config", str(toml)])
    assert bad.exit_code == 2 and "width=4" in bad.output and "Traceback" not in bad.output
    cfg = load_config("smoke").with_section("unet", dataclasses.replace(UNetConfig(), checkpoint_dir=str(run)))
    model = UNetWorldModel.from_context(PluginContext(cfg, estimate=1))
    assert model.provenance["checkpoint"].endswith("/seed-2.safetensors") and model.provenance["steps_done"] == 8


def test_the_shipped_checkpoints_load_with_their_provenance():
    import hashlib
    paths = sorted(SHIPPED_DIR.glob("seed-*.safetensors"))
    if not paths:
        pytest.skip("no U-Net checkpoints shipped yet")
    assert [p.name for p in paths] == [f"seed-{k}.safetensors" for k in range(1, 6)]
    cfg = load_config()
    for k, path in enumerate(paths, start=1):
        model = UNetWorldModel.from_context(PluginContext(cfg, estimate=k - 1))
        assert model.meta["seed"] == k and model.meta["steps_done"] == model.meta["steps_planned"]
        assert model.provenance["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert path.stat().st_size < 2_000_000
