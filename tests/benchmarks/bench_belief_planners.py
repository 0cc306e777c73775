"""Per-call cost of the belief planners against the reference A* on the same inputs, one process.

Inputs are mid-episode beliefs on generated 10x10 worlds: about half the cells known,
unknown cells with a fixed class distribution and the goal unseen, and K maps drawn
from those probabilities.  Each planner is timed over the same list of cases; the
ratios to A* (planning on the argmax tiles) are the numbers to quote.

    python tests/benchmarks/bench_belief_planners.py [--cases 400] [--samples 64]
    python -m pytest tests/benchmarks/bench_belief_planners.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pytest

from planners.astar import AStarPlanner
from planners.belief import AStarRiskPlanner, BeliefConfig, GoalCommitPlanner, HindsightPlanner
from planners.belief.beliefs import draw_samples
from prism_plan.core.encoding import one_hot
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN
from prism_plan.core.worlds import generate_world


def make_cases(n: int, k: int, seed: int = 0, size: int = 10) -> list[tuple]:
    """(tiles, start, goal, belief with probs and samples) for ``n`` half-seen worlds."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        w = generate_world(size, (0.0, 0.25, 0.5, 0.75, 1.0)[i % 5], rng)
        memory = np.where(rng.random(w.tiles.shape) < 0.5, w.tiles, UNKNOWN)
        memory[w.start] = EMPTY
        memory[w.goal] = UNKNOWN
        probs = one_hot(memory).astype(np.float64)
        probs[:, memory == UNKNOWN] = np.array([0.6, 0.3, 0.05, 0.05, 0.0])[:, None]
        tiles = np.where(memory == UNKNOWN, EMPTY, memory)
        tiles[w.goal] = GOAL
        samples = draw_samples(probs, k, rng)
        out.append((tiles, w.start, w.goal, MapHypothesis(tiles=tiles, probs=probs, samples=samples)))
    return out


def _time_per_call(fn, cases, budget_s: float) -> float:
    calls, t0 = 0, time.perf_counter()
    while True:
        for case in cases:
            fn(*case)
        calls += len(cases)
        elapsed = time.perf_counter() - t0
        if elapsed >= budget_s:
            return elapsed / calls


def bench_belief_planners(cases: int = 400, samples: int = 32, budget_s: float = 1.0,
                          progress=print) -> dict[str, dict[str, float]]:
    """{planner: {"us_per_call", "over_astar"}} on one shared list of cases."""
    data = make_cases(cases, samples)
    cfg = BeliefConfig(hindsight_samples=samples)
    astar, risk, hindsight = AStarPlanner(), AStarRiskPlanner(cfg), HindsightPlanner(cfg)
    commit = GoalCommitPlanner(cfg)
    probs_only = [(t, s, g, MapHypothesis(tiles=t, probs=b.probs)) for t, s, g, b in data]
    runs = {
        "astar (argmax tiles)": (lambda t, s, g, b: astar.plan(t, s, g), data),
        "astar-risk": (lambda t, s, g, b: risk.plan(t, s, g, None, belief=b), probs_only),
        "goal-commit": (lambda t, s, g, b: commit.for_episode(0).plan(t, s, g, None, belief=b), probs_only),
        f"hindsight (K={samples} given)": (lambda t, s, g, b: hindsight.plan(t, s, g, None, belief=b), data),
        f"hindsight (K={samples} drawn)": (lambda t, s, g, b: hindsight.plan(t, s, g, None, belief=b),
                                           probs_only),
    }
    rows: dict[str, dict[str, float]] = {}
    for name, (fn, inputs) in runs.items():
        per_call = _time_per_call(fn, inputs, budget_s)
        rows[name] = {"us_per_call": per_call * 1e6}
    base = rows["astar (argmax tiles)"]["us_per_call"]
    for name, row in rows.items():
        row["over_astar"] = row["us_per_call"] / base
        progress(f"{name:28s} {row['us_per_call']:9.1f} us/call  {row['over_astar']:7.1f}x A*")
    return rows


@pytest.mark.benchmark
def test_belief_planners_cost_a_small_multiple_of_astar() -> None:
    rows = bench_belief_planners(cases=200, samples=64, budget_s=1.0)
    # The searches are the reference A*'s; the extra cost is numpy set-up (and for hindsight
    # one scipy Dijkstra over K stacked maps).  Measured: about 8x, 7x and 30-40x (K = 64).
    assert rows["astar-risk"]["over_astar"] < 20
    assert rows["goal-commit"]["over_astar"] < 20
    assert rows["hindsight (K=64 given)"]["over_astar"] < 100


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=400)
    parser.add_argument("--samples", type=int, default=64)
    parser.add_argument("--budget-s", type=float, default=2.0)
    args = parser.parse_args()
    bench_belief_planners(args.cases, args.samples, args.budget_s)


if __name__ == "__main__":
    main()
