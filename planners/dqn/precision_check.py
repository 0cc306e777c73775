"""Check that half-precision shipped checkpoints evaluate like their fp32 weights.

For each checkpoint with a training state (which holds the fp32 weights), run
evaluation episodes with the fp32 policy on the paper's evaluation worlds,
collect every state it saw, and compare (a) the fp16 network's greedy action
on each of those states, (b) whole-episode outcomes (success, steps, path)
of the two policies.

    python -m planners.dqn.precision_check --episodes 100
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from planners.dqn.checkpoint_jobs import DEFAULT_STATE_DIR, state_path
from planners.dqn.checkpoints import (
    DEFAULT_DIR,
    checkpoint_path,
    load_checkpoint,
    load_training_state,
)
from planners.dqn.network import QNetwork
from planners.dqn.policy import DQNMemoryPolicy, DQNNoMemoryPolicy
from prism_plan.contracts import registry
from prism_plan.runs.config import PAPER_LEVELS, load_config
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.seeds import agent_seed
from prism_plan.core.worlds import protocol_world


class _Recording:
    def __init__(self, policy):
        self.policy, self.seen = policy, []
        self.world_model = policy.world_model

    def act(self, hypothesis, view):
        self.seen.append((np.asarray(self.policy.state_tiles(hypothesis, view), np.int8).copy(),
                          view.position))
        return self.policy.act(hypothesis, view)


def check(input_kind: str, seed: int, episodes: int, ck_dir: Path, state_dir: Path) -> dict:
    config = load_config("paper")
    cls = DQNMemoryPolicy if input_kind == "memory" else DQNNoMemoryPolicy
    half, meta = load_checkpoint(checkpoint_path(ck_dir, input_kind, seed))
    state = load_training_state(state_path(state_dir, input_kind, seed))
    full = QNetwork(config.world.size)
    full.load_state_dict(state["online"])
    if state["episodes_started"] != meta["episodes_done"]:
        raise ValueError(f"{input_kind} seed {seed}: training state ({state['episodes_started']} "
                         f"episodes) and checkpoint ({meta['episodes_done']}) differ")
    p32, p16 = _Recording(cls(full)), cls(half)
    wm = registry.load("worldmodel", "memory")()
    same_outcome = 0
    for i in range(episodes):
        level = PAPER_LEVELS[i % len(PAPER_LEVELS)]
        world = protocol_world(level, i, config.protocol.seed, config.world)
        seed_i = agent_seed(config.protocol.seed, "precision-check", 0, level, i)
        a = run_episode(world, wm, p32, seed_i)
        b = run_episode(world, wm, p16, seed_i)
        same_outcome += (a.success, a.steps, a.path) == (b.success, b.steps, b.path)
    tiles = np.stack([t for t, _ in p32.seen])
    pos = np.array([p for _, p in p32.seen])
    from planners.dqn.network import encode_states
    with torch.inference_mode():
        x = encode_states(torch.from_numpy(tiles), torch.from_numpy(pos))
        agree = (full(x).argmax(1) == half(x).argmax(1)).float().mean().item()
    return {"checkpoint": f"{input_kind}-seed-{seed}", "states": len(tiles),
            "action_agreement": agree, "same_episodes": same_outcome, "episodes": episodes}


def bf16_drift(input_kind: str, seed: int, updates: int, state_dir: Path) -> dict:
    """From one saved training state, run ``updates`` identical updates in fp32 and in bf16."""
    from dataclasses import replace

    from planners.dqn.algorithm import DQNTrainer
    from planners.dqn.network import encode_states

    config = load_config("paper")
    state = load_training_state(state_path(state_dir, input_kind, seed))
    runs = {}
    for bf16 in (False, True):
        tr = DQNTrainer(replace(config.dqn, bf16=bf16), input_kind, seed)
        tr.load_state_dict(dict(state, identity=tr.identity()))
        for _ in range(updates):
            tr.update()
        runs[bf16] = tr
    b = runs[False].buffer
    with torch.inference_mode():
        x = encode_states(torch.from_numpy(b.tiles[: b.size]), torch.from_numpy(b.pos[: b.size]))
        q32, q16 = runs[False].online(x), runs[True].online(x)
    return {"checkpoint": f"{input_kind}-seed-{seed}", "updates": updates,
            "q_mean_abs": q32.abs().mean().item(), "q_max_abs_diff": (q32 - q16).abs().max().item(),
            "q_mean_abs_diff": (q32 - q16).abs().mean().item(),
            "action_agreement": (q32.argmax(1) == q16.argmax(1)).float().mean().item()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--checkpoints", default=str(DEFAULT_DIR))
    parser.add_argument("--state-dir", default=str(DEFAULT_STATE_DIR))
    parser.add_argument("--bf16-updates", type=int, default=0,
                        help="Also compare N fp32 vs bf16 updates from each saved training state.")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if args.bf16_updates:
        for input_kind in ("memory", "no-memory"):
            if state_path(args.state_dir, input_kind, 1).is_file():
                r = bf16_drift(input_kind, 1, args.bf16_updates, Path(args.state_dir))
                print(f"{r['checkpoint']:18s} {r['updates']} updates fp32 vs bf16: mean |Q| "
                      f"{r['q_mean_abs']:.3f}, mean |dQ| {r['q_mean_abs_diff']:.4f}, max |dQ| "
                      f"{r['q_max_abs_diff']:.4f}, greedy-action agreement "
                      f"{100 * r['action_agreement']:.2f}% over the replay buffer")
    for input_kind in ("memory", "no-memory"):
        for seed in range(1, 6):
            if args.episodes < 1 or not state_path(args.state_dir, input_kind, seed).is_file():
                continue
            r = check(input_kind, seed, args.episodes, Path(args.checkpoints), Path(args.state_dir))
            print(f"{r['checkpoint']:18s} states {r['states']:6d}  fp16/fp32 greedy-action agreement "
                  f"{100 * r['action_agreement']:.3f}%  identical episodes {r['same_episodes']}/{r['episodes']}")


if __name__ == "__main__":
    main()
