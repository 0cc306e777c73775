"""Table 2 numbers for the posterior: the paper's direct world-model evaluation, oracle row.

Uses the GAN evaluation's snapshots and metrics (:mod:`worldmodels.gan.evaluation`):
held-out worlds from the WORLDMODEL_EVAL stream, memory after 0, 5, 10 and 20
moves of the seeded exploration fallback, metrics over cells still unknown.
The start cell is the first cell a snapshot's walk stood on.  Hard predictions are the posterior's ``tiles``; probabilities its
``probs``.  Beside the five-class accuracy it reports wall/non-wall accuracy
with the Bayes rule ``P(wall) > 0.5`` and the all-wall guess on the same cells,
and the sampler's effective sample size two ways: Kish's over the final weights
(``ess_median``; resampled copies of one particle count as many) and over
distinct particles (``ess_distinct_median``; copies count once), the honest one.
The posterior is a Monte Carlo estimate of the exact posterior, not the exact one.

    python -m worldmodels.posterior.table2 [--worlds-per-level 40] [--walks 4096] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from prism_plan.contracts.interfaces import View
from prism_plan.core.seeds import WORLDMODEL_EVAL, derive_seed
from prism_plan.core.settings import PAPER_LEVELS
from prism_plan.core.tiles import GOAL, UNKNOWN, WALL
from prism_plan.metrics.worldmodel import (
    BUDGETS,
    baselines,
    goal_metrics,
    make_snapshots,
    map_metrics,
    probability_metrics,
)
from prism_plan.core.worlds import WorldConfig
from worldmodels.posterior.config import PosteriorConfig
from worldmodels.posterior.model import PosteriorWorldModel


def posterior_table2(worlds_per_level: int = 200, levels: tuple[float, ...] = PAPER_LEVELS, base: int = 0,
                     config: PosteriorConfig | None = None, seed: int = 0,
                     world: WorldConfig | None = None) -> dict[str, object]:
    """Every Table 2 metric of the posterior (and the trivial guesses) on the held-out snapshots."""
    world = world or WorldConfig()
    snaps = make_snapshots(worlds_per_level, levels, base, world)
    model = PosteriorWorldModel(world, levels, config or PosteriorConfig())
    starts = [visits[0] for visits in snaps.visits]
    rng = np.random.default_rng(derive_seed(seed, WORLDMODEL_EVAL, "posterior"))
    tiles, probs, ess, distinct = [], [], [], []
    t0 = time.process_time()
    for memory, start in zip(snaps.memory, starts, strict=True):
        view = View(memory=memory, observation=memory, visible=memory != UNKNOWN, lidar=None,
                    position=start, visits=(start,), step=0)
        hyp = model.predict(view, rng)
        tiles.append(hyp.tiles)
        probs.append(hyp.probs)
        ess.append(hyp.info["ess"])
        distinct.append(hyp.info.get("ess_distinct", 0.0))
    cpu = time.process_time() - t0
    tiles, probs = np.stack(tiles), np.stack(probs)
    unknown = snaps.memory == UNKNOWN
    truth_wall = snaps.truth[unknown] == WALL
    out: dict[str, object] = map_metrics(tiles, snaps) | goal_metrics(probs[:, GOAL], snaps) | \
        probability_metrics(probs, snaps)
    out["wall_nonwall_accuracy"] = 100.0 * float(np.mean((probs[:, WALL][unknown] > 0.5) == truth_wall))
    out["all_wall_wall_nonwall_accuracy"] = 100.0 * float(np.mean(truth_wall))
    out |= {"snapshots": len(snaps.memory), "fallbacks": model.fallbacks,
            "ess_median": float(np.median(ess)), "ess_distinct_median": float(np.median(distinct)),
            "cpu_ms_per_snapshot": 1000.0 * cpu / len(snaps.memory)}
    out["by_budget"] = {}
    for b in BUDGETS:
        sel = snaps.budget == b
        u = unknown[sel]
        out["by_budget"][str(b)] = {
            "wall_nonwall_accuracy": 100.0 * float(np.mean((probs[sel, WALL][u] > 0.5) == (snaps.truth[sel][u] == WALL))),
            "all_wall": 100.0 * float(np.mean(snaps.truth[sel][u] == WALL)),
            "goal_top1": goal_metrics(probs[sel, GOAL], snaps.subset(sel))["goal_top1"]}
    out["baselines"] = baselines(snaps)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds-per-level", type=int, default=200)
    parser.add_argument("--walks", type=int, default=4096)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    result = posterior_table2(args.worlds_per_level, config=PosteriorConfig(walks=args.walks), seed=args.seed)
    text = json.dumps(result, indent=1, default=float)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text)
    keys = ("wall_nonwall_accuracy", "all_wall_wall_nonwall_accuracy", "unknown_cell_accuracy", "goal_top1",
            "goal_snapshots", "brier", "ece", "cross_entropy", "snapshots", "fallbacks", "ess_median",
            "ess_distinct_median", "cpu_ms_per_snapshot")
    for k in keys:
        print(f"{k:34s} {result[k]:.4g}")
    for name, row in result["baselines"].items():
        print(f"{name:34s} acc {row['unknown_cell_accuracy']:.2f}  goal_top1 {row.get('goal_top1', float('nan')):.2f}")


if __name__ == "__main__":
    main()
