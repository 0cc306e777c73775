"""Per-step cost of every world model and decision rule of the ceiling study, in one process.

World models (centre-prior, memory, gan, posterior, and unet where it is installed)
are each built as a run builds them (``harness.build``, the paper configuration,
estimate 0) and called on the same views: snapshots after 0-60 exploration moves on
generated 10x10 worlds at all five randomness levels.  Reported per view: CPU and
wall ms of ``predict``, and the lockstep cost per episode: ``predict_batch`` over all
views (per view) where the model offers it, else ``predict``; ratios are to centre-prior.

Decision rules (astar, astar-risk, goal-commit, hindsight) are called as the
navigation loop calls them: on the overlaid map with its unique goal and, for the
belief rules, the overlaid belief (``memory.overlay_belief``), from the hypotheses
of each belief source (posterior, gan, unet).  Ratios are to astar on the same
inputs.  One torch thread, as in a run's workers; CPU time is the figure to quote on
a shared machine.

    python tests/benchmarks/bench_ceiling.py [--worlds 6]
    python -m pytest tests/benchmarks/bench_ceiling.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from bench_posterior import (
    bench_views,  # the posterior benchmark's views (a sibling in tests/benchmarks)
)

from prism_plan.contracts import registry
from prism_plan.runs.config import load_config
from prism_plan.runs.harness import build
from prism_plan.contracts.interfaces import View
from prism_plan.core.memory import goal_cells, overlay, overlay_belief

WORLD_MODELS = ("centre-prior", "memory", "gan", "posterior", "unet")
RULES = ("astar", "astar-risk", "goal-commit", "hindsight")
BELIEF_SOURCES = ("posterior", "gan", "unet")


def _timed(fn: Callable[[], Any]) -> tuple[float, float, Any]:
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn()
    return time.process_time() - c0, time.perf_counter() - t0, out


def available(names: tuple[str, ...]) -> list[str]:
    known = set(registry.names("worldmodel"))
    return [n for n in names if n in known]


def bench_world_models(views: list[View], names: list[str], config: Any, progress=print) -> dict[str, dict]:
    """{model: {cpu_ms, wall_ms, batch_cpu_ms?, hypotheses}} per view, same views for all."""
    rows: dict[str, dict] = {}
    for name in names:
        model = build("worldmodel", name, config, 0)
        model.predict(views[0], np.random.default_rng(0))  # caches and lazy loads outside the timing
        rngs = [np.random.default_rng(i) for i in range(len(views))]
        cpu, wall, hyps = _timed(lambda m=model, g=rngs: [m.predict(v, r) for v, r in zip(views, g)])
        row = {"cpu_ms": 1000 * cpu / len(views), "wall_ms": 1000 * wall / len(views), "hypotheses": hyps}
        batch = getattr(model, "predict_batch", None)
        if batch is not None:
            rngs = [np.random.default_rng(i) for i in range(len(views))]
            bcpu, bwall, _ = _timed(lambda b=batch, g=rngs: b(views, g))
            row |= {"batch_cpu_ms": 1000 * bcpu / len(views), "batch_wall_ms": 1000 * bwall / len(views)}
        rows[name] = row
        progress(f"  world model {name}: {row['cpu_ms']:.3f} ms CPU per predict")
    base = rows[names[0]]["cpu_ms"]
    for row in rows.values():
        # What a lockstep step costs per episode: the batched call where there is one.
        row["lockstep_cpu_ms"] = row.get("batch_cpu_ms", row["cpu_ms"])
        row["cpu_over_first"] = row["cpu_ms"] / base
        row["lockstep_over_first"] = row["lockstep_cpu_ms"] / rows[names[0]].get("batch_cpu_ms", base)
    return rows


def planner_inputs(views: list[View], hyps: list[Any]) -> list[tuple]:
    """(tiles, start, goal, belief) as the loop builds them, for views whose overlay has one goal."""
    out = []
    for v, h in zip(views, hyps):
        tiles = overlay(h.tiles, v.memory)
        goals = goal_cells(tiles)
        if len(goals) == 1:
            out.append((tiles, v.position, goals[0], overlay_belief(h, tiles, v.memory)))
    return out


def bench_rules(inputs: list[tuple], config: Any, budget_s: float = 0.3, min_rounds: int = 2) -> dict[str, dict]:
    """{rule: {cpu_ms, wall_ms, cpu_over_astar}} per call on one list of inputs (rounds until ``budget_s`` CPU)."""
    rows: dict[str, dict] = {}
    for name in RULES:
        rule = build("planner", name, config, 0)
        belief = bool(getattr(rule, "uses_belief", False))
        per_episode = getattr(rule, "for_episode", None)

        def calls(rule: Any = rule, belief: bool = belief, per_episode: Any = per_episode) -> None:
            for i, (tiles, start, goal, hyp) in enumerate(inputs):
                r = per_episode(i) if per_episode is not None else rule
                if belief:
                    r.plan(tiles, start, goal, config.costs, belief=hyp)
                else:
                    r.plan(tiles, start, goal, config.costs)

        calls()  # compiled kernels and caches outside the timing
        cpu = wall = 0.0
        rounds = 0
        while rounds < min_rounds or cpu < budget_s:
            c, w, _ = _timed(calls)
            cpu, wall, rounds = cpu + c, wall + w, rounds + 1
        rows[name] = {"cpu_ms": 1000 * cpu / (rounds * len(inputs)), "wall_ms": 1000 * wall / (rounds * len(inputs))}
    for row in rows.values():
        row["cpu_over_astar"] = row["cpu_ms"] / rows["astar"]["cpu_ms"]
    return rows


def run(worlds: int = 6, seed: int = 0, progress=print) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)  # one core, as a run's worker process has (prism_plan.runs.executors)
    config = load_config("paper")
    views = bench_views(worlds, seed)
    models = available(WORLD_MODELS)
    progress(f"{len(views)} views (10x10, {worlds} worlds x 5 levels x 5 snapshots); "
             f"world models: {', '.join(models)}; missing: {', '.join(set(WORLD_MODELS) - set(models)) or 'none'}")
    wm = bench_world_models(views, models, config, progress)
    progress("\nworld model      predict CPU ms  x centre-prior  wall ms  lockstep CPU ms/episode  x centre-prior")
    for name, r in wm.items():
        batched = " (batch)" if "batch_cpu_ms" in r else ""
        progress(f"{name:<16} {r['cpu_ms']:>14.3f}  {r['cpu_over_first']:>14.1f}  {r['wall_ms']:>7.3f}  "
                 f"{r['lockstep_cpu_ms']:>15.3f}{batched:<8}  {r['lockstep_over_first']:>14.1f}")
    rules: dict[str, dict] = {}
    for source in [s for s in BELIEF_SOURCES if s in wm]:
        inputs = planner_inputs(views, wm[source]["hypotheses"])
        rules[source] = bench_rules(inputs, config)
        progress(f"\nrules on {source} beliefs ({len(inputs)} calls with one goal)\n"
                 "rule             CPU ms/call  x astar  wall ms/call")
        for name, r in rules[source].items():
            progress(f"{name:<16} {r['cpu_ms']:>11.4f}  {r['cpu_over_astar']:>7.2f}  {r['wall_ms']:>12.4f}")
    for r in wm.values():
        r.pop("hypotheses")
    return {"world_models": wm, "rules": rules, "views": len(views)}


@pytest.mark.benchmark
def test_ceiling_step_costs() -> None:
    out = run(worlds=2)
    assert out["world_models"]["centre-prior"]["cpu_over_first"] == 1.0
    # The oracle does the most work per step of the non-learned models.
    assert out["world_models"]["posterior"]["cpu_ms"] > out["world_models"]["memory"]["cpu_ms"]
    assert all(r["astar"]["cpu_over_astar"] == 1.0 for r in out["rules"].values())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=6, help="worlds per level (5 snapshots each)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    run(args.worlds, args.seed)


if __name__ == "__main__":
    main()
