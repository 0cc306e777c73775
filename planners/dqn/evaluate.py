"""A quick look at the DQN conditions on the paper's protocol, through the harness's units of work.

Same worlds and agent seeds as ``prism-plan compare`` (prism_plan.runs.harness.run_unit),
fewer episodes if asked.  Prints per-estimate success and all-episode mean
steps, and the mean ± SD across estimates (the paper's Table 3 statistics).

    python -m planners.dqn.evaluate --episodes-per-level 40 --policies dqn-memory,dqn-no-memory
"""

from __future__ import annotations

import argparse
import statistics

import torch

from prism_plan.runs.config import load_config
from prism_plan.runs.harness import WorkUnit, policy_condition, run_unit


def evaluate(policy: str, episodes_per_level: int, estimates: int) -> list[tuple[float, float]]:
    config = load_config("paper")
    condition = policy_condition(policy)
    out = []
    for estimate in range(estimates):
        rows = []
        for level in config.protocol.randomness_levels:
            rows += run_unit(WorkUnit(condition, estimate, level, tuple(range(episodes_per_level))), config)
        success = 100 * sum(r["success"] for r in rows) / len(rows)
        steps = sum(r["steps_all"] for r in rows) / len(rows)
        out.append((success, steps))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes-per-level", type=int, default=40)
    parser.add_argument("--estimates", type=int, default=5)
    parser.add_argument("--policies", default="dqn-no-memory,dqn-memory")
    args = parser.parse_args()
    torch.set_num_threads(1)
    for policy in args.policies.split(","):
        res = evaluate(policy, args.episodes_per_level, args.estimates)
        s = [r[0] for r in res]
        st = [r[1] for r in res]
        sd = (lambda v: statistics.stdev(v) if len(v) > 1 else 0.0)
        print(f"{policy:14s} success {statistics.mean(s):6.2f} ± {sd(s):5.2f} %  all-episode steps "
              f"{statistics.mean(st):6.2f} ± {sd(st):5.2f}  (per estimate: "
              + ", ".join(f"{a:.1f}%/{b:.1f}" for a, b in res) + ")")


if __name__ == "__main__":
    main()
