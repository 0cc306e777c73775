"""OMPL per-query set-up: a fresh planner object per query against one planner cleared between queries.

Both run the same paper-protocol episodes (memory world model) in one process:
``[ompl] fresh_planner = true`` (the default: a new planner object and
``SimpleSetup.setup()`` per query; the space, validity checker, motion
validator and objective are built once per map shape either way) against
``fresh_planner = false`` (``SimpleSetup.clear()`` only).  Reported per
planner: planning CPU milliseconds per OMPL call in each mode, the ratio, and how
many episodes differ between the modes (a cleared planner keeps RNGs that only
construction seeds, so they can).

    python tests/benchmarks/bench_ompl_reuse.py [--episodes 20] [--planners ompl-rrtconnect,...]
    python -m pytest tests/benchmarks/bench_ompl_reuse.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import pytest

from prism_plan.contracts import registry
from prism_plan.runs.config import PAPER_LEVELS, load_config
from prism_plan.contracts.interfaces import PluginContext, build_plugin
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.seeds import agent_seed, world_seed
from prism_plan.core.worlds import generate_world

PLANNERS = ("ompl-rrtconnect", "ompl-kpiece1", "ompl-lbkpiece1", "ompl-fmtstar")


class _CPUTimed:
    """The planner with the CPU seconds of its ``plan`` calls counted (the machine is shared: wall time lies)."""

    def __init__(self, inner) -> None:
        self.inner, self.cpu_s = inner, 0.0

    def seed(self, seed: int) -> None:
        self.inner.seed(seed)

    def plan(self, *args, **kwargs):
        t0 = time.process_time()
        try:
            return self.inner.plan(*args, **kwargs)
        finally:
            self.cpu_s += time.process_time() - t0


def _episodes(config, planner, worlds) -> tuple[list, float, int]:
    wm = build_plugin(registry.load("worldmodel", "memory"), PluginContext(config, 0))
    timed, rows = _CPUTimed(planner), []
    for i, world in enumerate(worlds):
        r = run_episode(world, wm, timed, agent_seed(0, "bench-ompl", 0, 0.0, i),
                        navigation=config.navigation, sensors=config.sensors, costs=config.costs)
        rows.append((r.success, r.steps, r.path, r.planner_calls, r.failure_reasons))
    return rows, timed.cpu_s, planner.stats["ompl_calls"]


def measure(episodes: int, planners: tuple[str, ...] = PLANNERS, rounds: int = 2) -> list[dict]:
    base = load_config("paper")
    worlds = [generate_world(10, lv, np.random.default_rng(world_seed(0, lv, e))) for lv in PAPER_LEVELS
              for e in range(max(1, episodes // len(PAPER_LEVELS)))]
    out = []
    for name in planners:
        ms = {True: [], False: []}
        rows = {}
        for _ in range(rounds):
            for fresh in (True, False):
                config = base.with_section("ompl", dataclasses.replace(base.section("ompl"), fresh_planner=fresh))
                planner = build_plugin(registry.load("planner", name), PluginContext(config, 0))
                rows[fresh], plan_s, calls = _episodes(config, planner, worlds)
                ms[fresh].append(1e3 * plan_s / max(calls, 1))
        fresh_ms, reuse_ms = min(ms[True]), min(ms[False])
        out.append({"planner": name, "episodes": len(worlds), "fresh_ms_per_call": fresh_ms,
                    "reuse_ms_per_call": reuse_ms, "saving": 1 - reuse_ms / fresh_ms,
                    "episodes_differ": sum(a != b for a, b in zip(rows[True], rows[False]))})
        r = out[-1]
        print(f"{name:16s} fresh {fresh_ms:7.3f} ms/call  cleared {reuse_ms:7.3f} ms/call  "
              f"saves {100 * r['saving']:5.1f} %  episodes differing {r['episodes_differ']}/{len(worlds)}")
    return out


@pytest.mark.benchmark
def test_ompl_planner_reuse_saving():
    for row in measure(20, rounds=1):
        assert row["reuse_ms_per_call"] > 0


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    measure(args.episodes, tuple(args.planners.split(",")), args.rounds)
