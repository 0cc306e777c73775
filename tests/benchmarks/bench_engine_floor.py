"""What the lockstep engine cannot drop: the floor under its time, per condition.

Runs a condition's paper-protocol cases (estimate 0, 200 per level) in lockstep
while recording every GAN ``predict_batch`` batch size and every DQN forward
batch size, then times in isolation, in CPU seconds on one thread:

- the noise draws, one ``standard_normal`` of ``noise_dim + 5*H*W`` floats per
  view from its episode's generator (the RNG stream is fixed per episode);
- the network forwards at exactly the recorded batch sizes (the arithmetic);
- the per-episode set-up both engines share: world generation, seeds, the
  :class:`~prism_plan.episodes.navigation.Episode` construction and the row.

Their sum is a lower bound for lockstep without changing an RNG stream or the
networks' arithmetic; sequential CPU seconds over it bound the ratio any
lockstep engine can reach.  Everything else (sensing, overlays, planning,
bookkeeping) is what a faster engine could still remove.

    python tests/benchmarks/bench_engine_floor.py [--conditions gan+astar,dqn-gan]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from planners.dqn.network import QNetwork, encode_states
from prism_plan.runs.config import load_config
from prism_plan.runs.harness import WorkUnit, build_conditions, condition_parts, episode_row, run_unit
from prism_plan.episodes.navigation import Episode
from prism_plan.core.seeds import agent_seed
from prism_plan.core.tiles import NUM_CHANNELS
from prism_plan.core.worlds import protocol_world
from worldmodels.gan.model import GANWorldModel
from worldmodels.gan.networks import generator_forward

DEFAULT = ("gan+astar", "no-memory+astar", "dqn-memory", "dqn-gan")


def _condition(cid: str):
    if "+" in cid:
        wm, planner = cid.split("+", 1)
        return build_conditions([wm], [planner], [])[0]
    return build_conditions([], [], [cid])[0]


def _recorded_sizes(condition, config) -> tuple[list[int], list[int], float]:
    """(GAN batch sizes, DQN batch sizes, lockstep CPU seconds) of the condition's cases."""
    gan_sizes: list[int] = []
    dqn_sizes: list[int] = []
    predict_batch, forward = GANWorldModel.predict_batch, QNetwork.forward

    def counting_predict_batch(self, views, rngs):
        gan_sizes.append(len(views))
        return predict_batch(self, views, rngs)

    def counting_forward(self, x):
        dqn_sizes.append(x.shape[0])
        return forward(self, x)

    GANWorldModel.predict_batch, QNetwork.forward = counting_predict_batch, counting_forward
    try:
        t0 = time.process_time()
        for level in config.protocol.randomness_levels:
            run_unit(WorkUnit(condition, 0, float(level), tuple(range(config.protocol.episodes_per_level))),
                     config)
        return gan_sizes, dqn_sizes, time.process_time() - t0
    finally:
        GANWorldModel.predict_batch, QNetwork.forward = predict_batch, forward


def measure(conditions=DEFAULT) -> list[dict]:
    torch.set_num_threads(1)
    config = load_config("paper")
    out = []
    for cid in conditions:
        condition = _condition(cid)
        world_model, decision = condition_parts(condition, config, 0)
        gan_sizes, dqn_sizes, lockstep = _recorded_sizes(condition, config)
        row: dict = {"condition": cid, "lockstep_cpu_s": lockstep, "gan_views": sum(gan_sizes),
                     "gan_calls": len(gan_sizes), "dqn_rows": sum(dqn_sizes), "dqn_calls": len(dqn_sizes),
                     "noise_s": 0.0, "gan_forward_s": 0.0, "dqn_forward_s": 0.0}
        if gan_sizes:
            cfg, hw = world_model.cfg, world_model.size ** 2
            buffer = np.empty(cfg.noise_dim + NUM_CHANNELS * hw, dtype=np.float32)
            rng = np.random.default_rng(0)
            t0 = time.process_time()
            for _ in range(sum(gan_sizes)):
                rng.standard_normal(dtype=np.float32, out=buffer)
            row["noise_s"] = time.process_time() - t0
            params = world_model._fast.params
            inputs = {n: (torch.rand(n, params["w1"].shape[0]), torch.randn(n, cfg.noise_dim))
                      for n in set(gan_sizes)}
            with torch.no_grad():
                t0 = time.process_time()
                for n in gan_sizes:
                    generator_forward(params, *inputs[n])
                row["gan_forward_s"] = time.process_time() - t0
        if dqn_sizes:
            states = {n: encode_states(torch.randint(-1, 4, (n, 10, 10), dtype=torch.int8),
                                       torch.zeros((n, 2), dtype=torch.int64)) for n in set(dqn_sizes)}
            with torch.inference_mode():
                t0 = time.process_time()
                for n in dqn_sizes:
                    decision.net(states[n])
                row["dqn_forward_s"] = time.process_time() - t0
        t0 = time.process_time()
        seed0 = config.protocol.seed
        for level in config.protocol.randomness_levels:
            unit = WorkUnit(condition, 0, float(level), ())
            for episode in range(config.protocol.episodes_per_level):
                world = protocol_world(float(level), episode, seed0, config.world)
                seed = agent_seed(seed0, cid, 0, float(level), episode)
                state = Episode(world, world_model, decision, seed, kind=condition.kind,
                                navigation=config.navigation, sensors=config.sensors, costs=config.costs)
                episode_row(unit, episode, seed, state.result, 0.0, config)
        row["setup_s"] = time.process_time() - t0
        row["floor_s"] = row["noise_s"] + row["gan_forward_s"] + row["dqn_forward_s"] + row["setup_s"]
        out.append(row)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--conditions", default=",".join(DEFAULT))
    args = parser.parse_args()
    print(f"{'condition':<16} {'lockstep':>9} {'noise':>7} {'GAN fw':>7} {'DQN fw':>7} {'set-up':>7} "
          f"{'floor':>7}  (CPU s per 1,000 episodes)  GAN views/calls, DQN rows/calls")
    for r in measure(tuple(args.conditions.split(","))):
        print(f"{r['condition']:<16} {r['lockstep_cpu_s']:>9.2f} {r['noise_s']:>7.2f} {r['gan_forward_s']:>7.2f} "
              f"{r['dqn_forward_s']:>7.2f} {r['setup_s']:>7.2f} {r['floor_s']:>7.2f}  "
              f"{r['gan_views']}/{r['gan_calls']}, {r['dqn_rows']}/{r['dqn_calls']}")


if __name__ == "__main__":
    main()
