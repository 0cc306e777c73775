"""The checkpoints shipped in the package load, are what their sidecars say, and act sensibly."""

from __future__ import annotations

import pytest
import torch
from safetensors import safe_open

from planners.dqn.checkpoints import DEFAULT_DIR, checkpoint_path, load_checkpoint, read_sidecar
from planners.dqn.policy import DQNMemoryPolicy, DQNNoMemoryPolicy
from prism_plan.contracts import registry
from prism_plan.runs.config import load_config
from prism_plan.contracts.interfaces import PluginContext, build_plugin
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.seeds import rng, world_seed
from prism_plan.core.worlds import generate_world
from worldmodels.memory_only import MemoryOnlyWorldModel

DQN = [(kind, seed) for kind in ("memory", "no-memory") for seed in range(1, 6)]


@pytest.mark.parametrize(("kind", "seed"), DQN, ids=[f"{k}-seed-{s}" for k, s in DQN])
def test_shipped_dqn_checkpoint_loads_as_fp16_at_the_paper_budget(kind, seed):
    path = checkpoint_path(DEFAULT_DIR, kind, seed)
    net, meta = load_checkpoint(path)  # checks the SHA-256 and the network's shapes
    assert (meta["input"], meta["seed"], meta["dtype"]) == (kind, seed, "float16")
    assert meta["paper_budget_complete"] is True and meta["episodes_done"] == meta["episodes_budget"] == 2000
    with safe_open(str(path), framework="pt") as f:
        assert {f.get_tensor(k).dtype for k in f.keys()} == {torch.float16}  # noqa: SIM118
    params = list(net.parameters())
    assert all(p.dtype == torch.float32 and bool(torch.isfinite(p).all()) for p in params)
    assert not net.training


def test_shipped_dqn_seeds_are_different_networks():
    hashes = [read_sidecar(checkpoint_path(DEFAULT_DIR, k, s))["weights_sha256"] for k, s in DQN]
    assert len(set(hashes)) == len(DQN)


class _AlwaysEast:
    def act(self, hypothesis, view):
        return 2


@pytest.mark.parametrize(("name", "cls"), [("dqn-memory", DQNMemoryPolicy), ("dqn-no-memory", DQNNoMemoryPolicy)],
                         ids=["memory", "no-memory"])
def test_shipped_dqn_policy_beats_a_constant_action_on_easy_worlds(name, cls):
    config = load_config("paper")  # checkpoint_dir "" -> the shipped folder
    policy = build_plugin(registry.load("policy", name), PluginContext(config, estimate=0))
    assert isinstance(policy, cls) and policy.meta["seed"] == 1
    worlds = [generate_world(10, 0.0, rng(world_seed(0, 0.0, e))) for e in range(20)]
    model = MemoryOnlyWorldModel()
    wins = [run_episode(w, model, policy, seed=e).success for e, w in enumerate(worlds)]
    baseline = [run_episode(w, model, _AlwaysEast(), seed=e).success for e, w in enumerate(worlds)]
    # Paper-budget checkpoints solve about half of the randomness-0 worlds (58-61 % in reports/paper).
    assert sum(wins) >= 6 and sum(wins) > sum(baseline) + 4
    assert run_episode(worlds[3], model, policy, seed=3).path == run_episode(worlds[3], model, policy, seed=3).path
