"""GAN training: data, loss goes down, determinism, ensemble == single model, exact resume, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from prism_plan.cli import main
from prism_plan.cli.options import parse_seeds
from prism_plan.core.tiles import GOAL
from worldmodels.gan.config import GANConfig
from worldmodels.gan.data import make_samples
from worldmodels.gan.run_state import load_state, save_state
from worldmodels.gan.training import (
    EnsembleTrainer,
    PlainTrainer,
    batches_per_epoch,
    instance_noise_sd,
)

TINY = GANConfig(epochs=3, batch_size=32, initial_samples=64, refresh_samples=32, refresh_every=2,
                 checkpoint_every=1)


@pytest.mark.parametrize("mode", ["random", "fallback"])
def test_training_samples_follow_the_paper_procedure(mode):
    cfg = GANConfig(train_exploration=mode)
    s = make_samples(20, np.random.default_rng(0), cfg, (0.0, 1.0))
    assert s.inputs.shape == (20, 1000) and s.targets.shape == (20, 100)
    x = s.inputs.reshape(20, 10, 10, 10)
    memory_known = x[:, :5].sum(1) > 0
    assert np.array_equal(memory_known.reshape(20, -1), s.known)
    assert (x[:, 4] == 0).all() and (x[:, 9] == 0).all()               # the fifth channel stays zero
    assert ((x[:, 5:].sum(1) > 0) <= memory_known).all()                # the view is part of memory
    assert (memory_known.sum(axis=(1, 2)) >= 2).all()
    assert np.array_equal(s.goal_known, (s.targets == GOAL).reshape(20, -1).any(1) & (
        (x[:, 3].reshape(20, -1) > 0).any(1)))


def test_paper_schedule_counts():
    cfg = GANConfig()
    assert sum(batches_per_epoch(cfg, e) for e in range(cfg.epochs)) == 127_350
    assert instance_noise_sd(cfg, 0) == pytest.approx(0.05) and instance_noise_sd(cfg, 1749) == pytest.approx(0.0)


def test_a_few_epochs_lower_the_reconstruction_loss():
    tr = EnsembleTrainer(GANConfig(epochs=6, batch_size=32, initial_samples=96, refresh_every=100), [1], 0)
    tr.train()
    first, last = tr.history[0][0], tr.history[0][-1]
    assert last["recon_unknown"] < first["recon_unknown"] - 0.05
    assert last["recon_known"] < first["recon_known"] - 0.1


def test_the_same_seed_trains_the_same_weights():
    a, b = EnsembleTrainer(TINY, [3], 0), EnsembleTrainer(TINY, [3], 0)
    a.train(2); b.train(2)
    for name in a.g:
        assert torch.equal(a.g[name], b.g[name])
    c = EnsembleTrainer(TINY, [4], 0)
    c.train(2)
    assert not torch.equal(a.g["w3"], c.g["w3"])


def test_ensemble_member_matches_the_plain_single_model():
    ens = EnsembleTrainer(TINY, [1, 2, 3], 0)
    ens.train(2)
    plain = PlainTrainer(TINY, 2, 0)
    plain.train(2)
    mine, ref = ens.generator_params(1), plain.generator_params()
    for name in mine:
        assert torch.allclose(mine[name], ref[name], atol=1e-5, rtol=1e-4), name
    assert ens.history[1][-1]["recon_unknown"] == pytest.approx(plain.history[0][-1]["recon_unknown"], rel=1e-4)


def test_resumed_run_equals_an_uninterrupted_one(tmp_path):
    full = EnsembleTrainer(TINY, [1, 2], 0)
    full.train()
    part = EnsembleTrainer(TINY, [1, 2], 0)
    part.train(2)                     # crosses a dataset refresh and an odd batch counter
    save_state(part, tmp_path)
    resumed = EnsembleTrainer(TINY, [1, 2], 0)
    load_state(resumed, tmp_path)
    assert resumed.epochs_done == 2
    resumed.train()
    for name in full.g:
        assert torch.equal(full.g[name], resumed.g[name])
    assert full.history == resumed.history
    # the training time carries over the sessions (the sidecars report it)
    assert resumed.train_time_s > part.train_time_s > 0
    save_state(resumed, tmp_path)
    meta = json.loads((tmp_path / "seed-2.json").read_text())
    assert meta["train_time_s"] == resumed.train_time_s and meta["trained_with_seeds"] == [1, 2]


def test_resume_refuses_a_different_configuration(tmp_path):
    tr = EnsembleTrainer(TINY, [1], 0)
    tr.train(1)
    save_state(tr, tmp_path)
    other = EnsembleTrainer(GANConfig(**{**TINY.__dict__, "lr_generator": 1e-3}), [1], 0)
    with pytest.raises(ValueError, match="lr_generator"):
        load_state(other, tmp_path)


@pytest.mark.parametrize("text,seeds", [("1-5", [1, 2, 3, 4, 5]), ("1,3", [1, 3]), ("2-3,7", [2, 3, 7])])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["0", "a", "5-1", ""], ids=["zero", "word", "reversed", "empty"])
def test_bad_seeds_are_a_usage_error(text, tmp_path):
    result = CliRunner().invoke(main, ["train", "gan", "--seeds", text, "--profile", "smoke", "--out", str(tmp_path)])
    assert result.exit_code == 2 and "--seeds" in result.output


def test_train_then_eval_cli(tmp_path):
    run = tmp_path / "run"
    r = CliRunner().invoke(main, ["train", "gan", "--profile", "smoke", "--seeds", "1-2", "--out", str(run)])
    assert r.exit_code == 0, r.output
    meta = json.loads((run / "seed-2.json").read_text())
    assert meta["epochs_done"] == 2 and meta["seed"] == 2
    again = CliRunner().invoke(main, ["train", "gan", "--profile", "smoke", "--seeds", "1-2", "--out", str(run)])
    assert again.exit_code == 2 and "--resume" in again.output
    resumed = CliRunner().invoke(main, ["train", "gan", "--profile", "smoke", "--seeds", "1-2", "--out", str(run),
                                        "--resume"])
    assert resumed.exit_code == 0, resumed.output
    out = tmp_path / "eval"
    r = CliRunner().invoke(main, ["eval-worldmodel", "--checkpoints", str(run), "--seeds", "1-2", "--worlds", "10",
                                  "--samples", "2", "--out", str(out)])
    assert r.exit_code == 0, r.output
    data = json.loads((out / "worldmodel-eval.json").read_text())
    assert set(data) >= {"checkpoints", "mean", "sd", "baselines", "config"}
    assert set(data["checkpoints"]) == {"gan-1", "gan-2"}
    for key in ("unknown_cell_accuracy", "macro_iou", "wall_precision", "wall_recall", "goal_top1",
                "goal_error", "brier", "ece"):
        assert key in data["mean"] and key in data["sd"]
    assert data["baselines"]["all-wall"]["wall_recall"] == 100.0
    assert data["config"]["snapshots"] == 40
