"""Per-episode-step cost of the learned plug-ins: one call per episode against one batch call.

Views (and, for the policies, the overlaid maps they act on) are recorded from
real paper-protocol episodes with the shipped checkpoints, then replayed:

- world models ``gan`` and ``no-memory``: ``predict(view, rng)`` per view
  against ``predict_batch(views, rngs)`` over ``B`` views at once;
- policies ``dqn-memory`` and ``dqn-gan``: ``act(map, view)`` per state against
  ``act_batch(maps, views)``; each timing starts from an empty state cache.

Everything runs in one process on one torch thread and is timed in CPU
seconds of this process (best of 3), so the ratios are load-independent; the
milliseconds are this machine's.  Without batch methods
(the code before them) only the per-call column is printed.

    python tests/benchmarks/bench_batch.py [--steps 400] [--batches 1,25,100]
    python -m pytest tests/benchmarks/bench_batch.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pytest
import torch

from prism_plan.contracts import registry
from prism_plan.runs.config import PAPER_LEVELS, load_config
from prism_plan.contracts.interfaces import PluginContext, build_plugin
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.seeds import agent_seed, world_seed
from prism_plan.core.worlds import generate_world


class _Recorder:
    """A world model that records every view (and its overlaid-map input) it is asked about."""

    def __init__(self, inner) -> None:
        self.inner, self.views = inner, []
        self.stochastic = getattr(inner, "stochastic", False)
        self.overlay_source = getattr(inner, "overlay_source", "memory")

    def predict(self, view, rng):
        self.views.append(view)
        return self.inner.predict(view, rng)


class _PolicyRecorder:
    def __init__(self, inner) -> None:
        self.inner, self.states = inner, []
        self.world_model = inner.world_model

    def act(self, hypothesis, view):
        self.states.append((hypothesis, view))
        return self.inner.act(hypothesis, view)


def _worlds(n: int):
    per = max(1, n // len(PAPER_LEVELS))
    return [generate_world(10, lv, np.random.default_rng(world_seed(0, lv, e))) for lv in PAPER_LEVELS
            for e in range(per)]


def record_views(config, wm_name: str, steps: int) -> list:
    wm = _Recorder(build_plugin(registry.load("worldmodel", wm_name), PluginContext(config, 0)))
    astar = build_plugin(registry.load("planner", "astar"), PluginContext(config, 0))
    for i, world in enumerate(_worlds(50)):
        run_episode(world, wm, astar, agent_seed(0, "bench", 0, 0.0, i), navigation=config.navigation,
                    sensors=config.sensors, costs=config.costs)
        if len(wm.views) >= steps:
            break
    return wm.views[:steps]


def record_states(config, policy_name: str, steps: int) -> list:
    cls = registry.load("policy", policy_name)
    policy = _PolicyRecorder(build_plugin(cls, PluginContext(config, 0)))
    wm = build_plugin(registry.load("worldmodel", policy.world_model),
                      PluginContext(config, getattr(cls, "world_model_estimate", None) or 0))
    for i, world in enumerate(_worlds(50)):
        run_episode(world, wm, policy, agent_seed(0, "bench", 0, 0.0, i), navigation=config.navigation,
                    sensors=config.sensors, costs=config.costs)
        if len(policy.states) >= steps:
            break
    return policy.states[:steps]


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()   # CPU seconds: the machine is shared, wall time lies
        fn()
        best = min(best, time.process_time() - t0)
    return best


def measure_world_model(config, name: str, steps: int, batches: list[int], repeats: int = 3) -> dict:
    model = build_plugin(registry.load("worldmodel", name), PluginContext(config, 0))
    views = record_views(config, name, steps)
    n = len(views)

    def single():
        rngs = [np.random.default_rng(i) for i in range(n)]
        for v, r in zip(views, rngs):
            model.predict(v, r)

    row = {"name": name, "steps": n, "per_call_ms": 1e3 * _best(single, repeats) / n}
    if hasattr(model, "predict_batch"):
        for b in batches:
            def batched(b=b):
                rngs = [np.random.default_rng(i) for i in range(n)]
                for s in range(0, n, b):
                    model.predict_batch(views[s:s + b], rngs[s:s + b])
            row[f"batch_{b}_ms"] = 1e3 * _best(batched, repeats) / n
    return row


def measure_policy(config, name: str, steps: int, batches: list[int], repeats: int = 3) -> dict:
    cls = registry.load("policy", name)
    states = record_states(config, name, steps)
    n = len(states)
    policy = build_plugin(cls, PluginContext(config, 0))

    def single():
        policy._cache.clear()
        for hyp, view in states:
            policy.act(hyp, view)

    row = {"name": name, "steps": n, "per_call_ms": 1e3 * _best(single, repeats) / n}
    if hasattr(policy, "act_batch"):
        for b in batches:
            def batched(b=b):
                policy._cache.clear()
                for s in range(0, n, b):
                    chunk = states[s:s + b]
                    policy.act_batch([h for h, _ in chunk], [v for _, v in chunk])
            row[f"batch_{b}_ms"] = 1e3 * _best(batched, repeats) / n
    return row


def report(rows: list[dict], batches: list[int]) -> None:
    head = f"{'plug-in':12s} {'steps':>6s} {'per call ms':>12s}" + "".join(
        f" {'B=' + str(b) + ' ms':>10s} {'ratio':>7s}" for b in batches)
    print(head)
    for r in rows:
        line = f"{r['name']:12s} {r['steps']:6d} {r['per_call_ms']:12.4f}"
        for b in batches:
            ms = r.get(f"batch_{b}_ms")
            line += "" if ms is None else f" {ms:10.4f} {r['per_call_ms'] / ms:6.1f}x"
        print(line)


def run(steps: int, batches: list[int]) -> list[dict]:
    torch.set_num_threads(1)
    config = load_config("paper")
    rows = [measure_world_model(config, name, steps, batches) for name in ("gan", "no-memory")]
    rows += [measure_policy(config, name, steps, batches) for name in ("dqn-memory", "dqn-gan")]
    report(rows, batches)
    return rows


@pytest.mark.benchmark
def test_batch_methods_per_step_cost():
    rows = run(300, [1, 25, 100])
    for r in rows:
        if "batch_100_ms" in r:
            assert r["batch_100_ms"] < r["per_call_ms"]


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--batches", default="1,25,100")
    args = ap.parse_args()
    run(args.steps, [int(b) for b in args.batches.split(",")])
