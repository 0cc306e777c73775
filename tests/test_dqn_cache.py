"""The DQN's action cache lives for one unit (lockstep) or one episode (sequential): a unit's actions
are computed within it, never served from states an earlier unit of the process met first, so a
row depends only on its own episode and batch, not on what the worker process ran before."""

from __future__ import annotations

import numpy as np
import pytest

from planners.dqn.checkpoints import DEFAULT_DIR, checkpoint_path, load_checkpoint
from planners.dqn.policy import DQNMemoryPolicy
from prism_plan.episodes.navigation import NavigationConfig, run_episodes
from prism_plan.core.worlds import generate_world
from worldmodels.memory_only import MemoryOnlyWorldModel


def _counted_policy() -> tuple[DQNMemoryPolicy, list[int]]:
    path = checkpoint_path(DEFAULT_DIR, "memory", 1)
    if not path.exists():
        pytest.skip("no shipped DQN checkpoints")
    net, meta = load_checkpoint(path)
    policy = DQNMemoryPolicy(net, meta)
    rows: list[int] = []  # states in each network forward
    policy.net.register_forward_hook(lambda module, args, out: rows.append(args[0].shape[0]))
    return policy, rows


@pytest.mark.parametrize("lockstep", [True, False], ids=["lockstep", "sequential"])
def test_a_unit_computes_its_own_actions_whatever_ran_before_it(lockstep):
    policy, rows = _counted_policy()
    rng = np.random.default_rng(8)
    worlds = [generate_world(10, level, rng) for level in (0.0, 0.5, 1.0) for _ in range(3)]
    seeds = list(range(100, 100 + len(worlds)))
    nav = NavigationConfig(max_steps=30)

    def unit() -> tuple[list, int]:
        before = sum(rows)
        if lockstep:
            results = run_episodes(worlds, MemoryOnlyWorldModel(), policy, seeds, kind="policy", navigation=nav)
        else:
            results = [run_episodes([w], MemoryOnlyWorldModel(), policy, [s], kind="policy", batch=False,
                                    navigation=nav)[0] for w, s in zip(worlds, seeds)]
        return [(r.steps, r.success, r.path) for r in results], sum(rows) - before

    first, forwards = unit()
    again, forwards_again = unit()  # the same unit once more, in the same process
    assert again == first
    assert forwards > 0 and forwards_again == forwards  # nothing carried over from the first
