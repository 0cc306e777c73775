"""The posterior's cost per step and its sampler against plain prior draws, in one process.

Target (issue 12): <= 5 ms per predict with 4,096 walks on 10x10, one core.
Both sides run on the same views (snapshots after 0-60 exploration moves at all
five levels, plus late views with the goal unseen at randomness 1.0), with the
same walks, goal candidates, walk tables and vectorised stepping; the baseline
draws walks from the generator's prior (no tilt, no resampling) and weights
them by the memory's likelihood afterwards - the scratch method the issue
reports collapsing.  Reported: CPU and wall ms per predict (CPU time is the
one-core figure on a shared machine), Kish ESS beside the ESS over distinct
particles (resampled copies counted once), and how often the prior draws found
no consistent walk.

    python tests/benchmarks/bench_posterior.py [--worlds 8] [--walks 4096]
    python -m pytest tests/benchmarks/bench_posterior.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import random
import time

import numpy as np
import pytest

from prism_plan.core.exploration import Explorer
from prism_plan.contracts.interfaces import View
from prism_plan.core.memory import Memory
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.tiles import GOAL
from prism_plan.core.worlds import generate_world
from worldmodels.posterior import PosteriorConfig, PosteriorWorldModel
from worldmodels.posterior.likelihood import read_evidence
from worldmodels.posterior.smc import CARVED_BIT, FREE, run_smc
from worldmodels.posterior.walk import tables_for

LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)


def bench_views(worlds: int, seed: int = 0) -> list[View]:
    """Views after 0, 10, 20, 40 and 60 exploration moves, ``worlds`` worlds per level."""
    views = []
    for level in LEVELS:
        for i in range(worlds):
            w = generate_world(10, level, np.random.default_rng(seed * 7919 + 100 * i + int(level * 4)))
            memory, pos, explorer, visits = Memory(w.tiles.shape), w.start, Explorer(random.Random(i)), [w.start]
            for t in range(61):
                obs = sense(w.tiles, pos, SensorConfig())
                memory.update(obs)
                if t in (0, 10, 20, 40, 60):
                    views.append(View(memory=memory.tiles.copy(), observation=obs.tiles, visible=obs.visible,
                                      lidar=None, position=pos, visits=tuple(visits), step=t))
                explorer.record(pos)
                pos = explorer.choose(memory.tiles, pos)
                visits.append(pos)
    return views


def prior_draws(model: PosteriorWorldModel, view: View, rng: np.random.Generator) -> tuple[float, int]:
    """Kish ESS and consistent-walk count of walks drawn from the prior, weighted afterwards."""
    memory = view.memory
    n = memory.size
    start = view.visits[0][0] * memory.shape[1] + view.visits[0][1]
    evidence = read_evidence(memory, start, model.law)
    cells, weights = model.goal_candidates(evidence, start, memory.shape[0])
    untilted = np.full(n, FREE, dtype=np.uint8)
    untilted[start] |= CARVED_BIT
    walks = run_smc(tables_for(model.world, memory.shape[0]), untilted, np.array([0.0, 1.0, 1.0, 1.0]), start,
                    cells, weights, np.zeros(0, dtype=np.intp), model.config.walks, 0.0, 0.0,
                    model.config.max_walk_steps, rng)
    factor = evidence.code_factor[evidence.codes & 3]
    factor[start] = 1.0
    w = np.prod(np.where(walks.carved, factor[None, :], 1.0), axis=1)
    if not w.any():
        return 0.0, 0
    w = w / w.sum()
    return 1.0 / float(w @ w), int(np.count_nonzero(w))


def run(worlds: int = 8, walks: int = 4096, seed: int = 0, progress=print) -> dict[str, float]:
    views = bench_views(worlds, seed)
    late = [v for v in views if v.step >= 40 and not (v.memory == GOAL).any()]
    model = PosteriorWorldModel(config=PosteriorConfig(walks=walks))
    rng = np.random.default_rng(seed)
    model.predict(views[0], rng)  # build the cached walk tables outside the timing
    ess, distinct, cpu, wall = [], [], [], []
    for v in views:
        c0, t0 = time.process_time(), time.perf_counter()
        hyp = model.predict(v, rng)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
        ess.append(hyp.info["ess"])
        distinct.append(hyp.info["ess_distinct"])
    prior_cpu, prior = [], []
    for v in views:
        c0 = time.process_time()
        prior.append(prior_draws(model, v, rng))
        prior_cpu.append(time.process_time() - c0)
    late_idx = [i for i, v in enumerate(views) if any(v is x for x in late)]
    row = {
        "views": len(views), "late_unseen_goal_views": len(late), "walks": walks,
        "cpu_ms_per_predict": 1000 * float(np.mean(cpu)), "wall_ms_per_predict": 1000 * float(np.mean(wall)),
        "cpu_ms_median": 1000 * float(np.median(cpu)),
        "ess_median": float(np.median(ess)), "ess_min": float(np.min(ess)), "fallbacks": model.fallbacks,
        # Kish ESS counts resampled copies of one particle as many; over distinct particles they count once.
        "ess_distinct_median": float(np.median(distinct)),
        "prior_cpu_ms_per_predict": 1000 * float(np.mean(prior_cpu)),
        "prior_ess_median": float(np.median([e for e, _ in prior])),
        "prior_no_consistent_walk": sum(k == 0 for _, k in prior),
        "late_ess_median": float(np.median([ess[i] for i in late_idx])) if late_idx else float("nan"),
        "late_ess_distinct_median": float(np.median([distinct[i] for i in late_idx])) if late_idx else float("nan"),
        "late_prior_ess_median": float(np.median([prior[i][0] for i in late_idx])) if late_idx else float("nan"),
        "late_prior_no_consistent_walk": sum(prior[i][1] == 0 for i in late_idx),
    }
    row["cpu_time_over_prior_draws"] = row["cpu_ms_per_predict"] / row["prior_cpu_ms_per_predict"]
    for k, v in row.items():
        progress(f"{k:32s} {v:.4g}" if isinstance(v, float) else f"{k:32s} {v}")
    return row


@pytest.mark.benchmark
def test_posterior_step_cost_and_ess_against_prior_draws() -> None:
    row = run(worlds=4)
    assert row["fallbacks"] == 0
    assert row["late_ess_median"] > 10 * max(row["late_prior_ess_median"], 1.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=8, help="worlds per level")
    parser.add_argument("--walks", type=int, default=4096)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    run(args.worlds, args.walks, args.seed)


if __name__ == "__main__":
    main()
