"""DQN checkpoints, resume, the policies through the navigation loop, and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from click.testing import CliRunner

from planners.dqn.checkpoint_jobs import train_checkpoints
from planners.dqn.checkpoints import (
    CheckpointError,
    checkpoint_path,
    load_checkpoint,
    load_training_state,
    save_checkpoint,
    sidecar_path,
)
from planners.dqn.network import QNetwork
from planners.dqn.policy import DQNGANPolicy, DQNMemoryPolicy, DQNNoMemoryPolicy
from prism_plan.contracts import registry
from prism_plan.cli import main
from prism_plan.cli.options import parse_seeds
from prism_plan.runs.config import load_config
from prism_plan.contracts.interfaces import PluginContext, build_plugin
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.worlds import generate_world

SMOKE = {"dqn": {"episodes": 4, "max_steps": 25, "learning_starts": 16, "batch_size": 8,
                 "checkpoint_every": 2, "target_sync": 40}}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """Tiny checkpoints memory-1, memory-2, no-memory-2, trained once for the module."""
    root = tmp_path_factory.mktemp("dqn")
    config = load_config("smoke", overrides=SMOKE)
    for inputs, seeds in ((["memory"], [1, 2]), (["no-memory"], [2])):
        train_checkpoints(config, inputs, seeds, out_dir=root / "ck", state_dir=root / "state",
                          progress=False)
    return root


@pytest.mark.parametrize("dtype", [torch.float32, torch.float16], ids=["fp32", "fp16"])
def test_checkpoint_round_trip(tmp_path, dtype):
    torch.manual_seed(0)
    net = QNetwork()
    path = save_checkpoint(tmp_path / "memory-seed-1.safetensors", net, {"seed": 1}, dtype=dtype)
    loaded, meta = load_checkpoint(path)
    assert meta["seed"] == 1 and meta["dtype"] == str(dtype).removeprefix("torch.")
    for a, b in zip(net.state_dict().values(), loaded.state_dict().values()):
        torch.testing.assert_close(b, a.to(dtype).float(), rtol=0, atol=0)
    assert not list(tmp_path.glob("*.tmp"))  # atomic writes leave no temporary files


def _break(kind: str, path):
    side = sidecar_path(path)
    if kind == "missing-weights":
        path.unlink()
    elif kind == "missing-sidecar":
        side.unlink()
    elif kind == "truncated":
        path.write_bytes(path.read_bytes()[:1000])
    elif kind == "sidecar-not-json":
        side.write_text("{not json")
    elif kind in ("garbage-with-matching-hash", "wrong-shape"):
        import hashlib
        if kind == "wrong-shape":
            save_checkpoint(path, QNetwork(8), {})
            meta = json.loads(side.read_text())
            meta["size"] = 10
        else:
            path.write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00garbage!")
            meta = json.loads(side.read_text())
        meta["weights_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
        side.write_text(json.dumps(meta))


@pytest.mark.parametrize("kind", ["missing-weights", "missing-sidecar", "truncated", "sidecar-not-json",
                                  "garbage-with-matching-hash", "wrong-shape"])
def test_broken_checkpoint_is_a_clear_error(tmp_path, kind):
    path = save_checkpoint(tmp_path / "memory-seed-1.safetensors", QNetwork(), {})
    _break(kind, path)
    with pytest.raises(CheckpointError) as err:
        load_checkpoint(path)
    assert isinstance(err.value, ValueError) and str(path.parent) in str(err.value)


def test_corrupt_training_state_is_a_clear_error(tmp_path):
    bad = tmp_path / "memory-seed-1.state.pt"
    bad.write_bytes(b"not a torch file")
    with pytest.raises(CheckpointError, match="corrupt"):
        load_training_state(bad)


def test_sidecar_records_budget_and_curve(trained):
    _, meta = load_checkpoint(checkpoint_path(trained / "ck", "no-memory", 2))
    assert meta["episodes_done"] == 4 and meta["episodes_budget"] == 4
    assert meta["paper_budget_complete"] is False
    assert meta["input"] == "no-memory" and meta["seed"] == 2
    assert len(meta["curve"]["return"]) == 4 and meta["curve"]["epsilon"][:2] == [1.0, 0.995]
    assert meta["config"]["dqn"]["max_steps"] == 25


def test_resume_continues_exactly(trained, tmp_path):
    """4 episodes in one go equal 2 episodes, stop, then --resume to 4."""
    half = load_config("smoke", overrides={"dqn": {**SMOKE["dqn"], "episodes": 2}})
    full = load_config("smoke", overrides=SMOKE)
    train_checkpoints(half, ["memory"], [1], out_dir=tmp_path / "ck", state_dir=tmp_path / "st",
                      progress=False)
    train_checkpoints(full, ["memory"], [1], out_dir=tmp_path / "ck", state_dir=tmp_path / "st",
                      progress=False, resume=True)
    a, meta_a = load_checkpoint(checkpoint_path(trained / "ck", "memory", 1))
    b, meta_b = load_checkpoint(checkpoint_path(tmp_path / "ck", "memory", 1))
    assert meta_a["curve"] == meta_b["curve"] and meta_a["updates"] == meta_b["updates"]
    for pa, pb in zip(a.parameters(), b.parameters()):
        assert torch.equal(pa, pb)


@pytest.mark.parametrize(("name", "cls", "world_model", "fixed"), [
    ("dqn-no-memory", DQNNoMemoryPolicy, "memory", None),
    ("dqn-memory", DQNMemoryPolicy, "memory", None),
    ("dqn-gan", DQNGANPolicy, "gan", 0),
], ids=["no-memory", "memory", "gan"])
def test_policy_registration(name, cls, world_model, fixed):
    loaded = registry.load("policy", name)
    assert loaded is cls and loaded.world_model == world_model and loaded.world_model_estimate == fixed


@pytest.mark.parametrize("name", ["dqn-no-memory", "dqn-memory"])
def test_policy_acts_through_the_navigation_loop(trained, name):
    config = load_config("paper", overrides={"dqn": {"checkpoint_dir": str(trained / "ck")}})
    policy = build_plugin(registry.load("policy", name), PluginContext(config, estimate=1))
    assert policy.meta["seed"] == 2  # estimate 1 -> checkpoint 2
    world_model = build_plugin(registry.load("worldmodel", "memory"), PluginContext(config, 0))
    world = generate_world(10, 0.5, np.random.default_rng(3))
    result = run_episode(world, world_model, policy, seed=7)
    assert 1 <= result.steps <= 100 and result.policy_steps == result.steps
    assert result.planned_steps == 0 and result.fallback_steps == 0
    again = run_episode(world, world_model, policy, seed=7)
    assert again.path == result.path  # greedy: deterministic


def test_missing_checkpoint_names_the_training_command(tmp_path):
    config = load_config("paper", overrides={"dqn": {"checkpoint_dir": str(tmp_path)}})
    with pytest.raises(CheckpointError, match="prism-plan train dqn"):
        DQNMemoryPolicy.from_context(PluginContext(config, 0))


@pytest.mark.parametrize(("text", "seeds"), [("1-5", [1, 2, 3, 4, 5]), ("2", [2]), ("1,3", [1, 3])],
                         ids=["range", "single", "list"])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


def test_cli_trains_and_rejects_bad_seeds(tmp_path):
    runner = CliRunner()
    out = runner.invoke(main, ["train", "dqn", "--profile", "smoke", "--seeds", "1", "--input",
                               "no-memory", "--out", str(tmp_path / "ck"), "--state-dir",
                               str(tmp_path / "st"), "--no-progress"])
    assert out.exit_code == 0, out.output
    assert (tmp_path / "ck" / "no-memory-seed-1.safetensors").is_file()
    assert (tmp_path / "st" / "no-memory-seed-1.state.pt").is_file()
    bad = runner.invoke(main, ["train", "dqn", "--seeds", "0-x", "--out", str(tmp_path)])
    assert bad.exit_code == 2 and "--seeds '0-x'" in bad.output


def test_dqn_gan_acts_on_the_gan_overlaid_map(trained):
    """dqn-gan: memory checkpoints fed a GAN world model's map (here an untrained generator)."""
    from prism_plan.core.encoding import input_channels
    from worldmodels.gan.config import GANConfig
    from worldmodels.gan.model import GANWorldModel
    from worldmodels.gan.networks import generator_shapes, init_params

    config = load_config("paper", overrides={"dqn": {"checkpoint_dir": str(trained / "ck")}})
    policy = build_plugin(registry.load("policy", "dqn-gan"), PluginContext(config, estimate=0))
    assert policy.meta["input"] == "memory" and policy.meta["seed"] == 1
    params = init_params(generator_shapes(GANConfig(), input_channels(False), 10),
                         torch.Generator().manual_seed(0))
    seen = []
    original = policy.act

    def spy(hypothesis, view):
        seen.append((hypothesis == -1).sum())
        return original(hypothesis, view)

    policy.act = spy
    world = generate_world(10, 1.0, np.random.default_rng(5))
    result = run_episode(world, GANWorldModel(params), policy, seed=11)
    assert result.policy_steps == result.steps >= 1
    assert max(seen) == 0  # the GAN completes the map: no unknown cells reach the policy
