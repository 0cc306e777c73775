"""Benchmark: GAN training throughput, as ratios against the plain loop, in one process.

    python tests/benchmarks/bench_gan_training.py [--samples 640] [--reps 5] [--threads 1]

Rows: the plain loop (one nn.Module pair, torch.optim.Adam, one seed); the fast
path with one seed (the ensemble code with K = 1: sparse first layer, fused
Adam); the five-seed ensemble.  Each variant trains the same paper-sized
batches; variants are timed in turn, ``reps`` times, and the best time is kept
(the machine is shared).  "seed-epochs/s" counts an ensemble epoch as five.
The paper's full schedule is 127,350 batches per seed; the last column
extrapolates the time for all five paper checkpoints from the measured rate.
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from worldmodels.gan.config import GANConfig
from worldmodels.gan.training import EnsembleTrainer, PlainTrainer

PAPER_BATCHES = 127_350


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=640, help="dataset size (batches of 64)")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", default=None, help="also write the results here")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.set_flush_denormal(True)
    cfg = GANConfig(initial_samples=args.samples, refresh_every=10**6)
    variants = {
        "plain loop, 1 seed": (PlainTrainer(cfg, 1, 0), 1),
        "fast path, 1 seed": (EnsembleTrainer(cfg, [1], 0), 1),
        "ensemble, 5 seeds": (EnsembleTrainer(cfg, [1, 2, 3, 4, 5], 0), 5),
        "ensemble, 5 seeds, dense layer 1": (EnsembleTrainer(cfg, [1, 2, 3, 4, 5], 0, sparse=False), 5),
    }
    for tr, _ in variants.values():
        tr.train_epoch(0)  # data generation and warm-up
    best = {name: float("inf") for name in variants}
    for rep in range(args.reps):
        for name, (tr, _) in variants.items():
            t0 = time.perf_counter()
            tr.train_epoch(1 + rep)
            best[name] = min(best[name], time.perf_counter() - t0)
    batches = -(-args.samples // cfg.batch_size)
    base = 1 / best["plain loop, 1 seed"]
    rows = {}
    print(f"{'variant':<34} {'epochs/s':>9} {'seed-epochs/s':>14} {'x plain':>8} {'5 paper ckpts':>14}")
    for name, (_, k) in variants.items():
        eps = 1 / best[name]
        five_min = PAPER_BATCHES * 5 / (k * batches * eps) / 60
        rows[name] = {"epochs_per_s": eps, "seed_epochs_per_s": k * eps, "ratio_vs_plain": k * eps / base,
                      "five_paper_checkpoints_min": five_min}
        print(f"{name:<34} {eps:>9.2f} {k * eps:>14.2f} {k * eps / base:>8.2f} {five_min:>11.0f} min")
    print(f"({batches} batches of {cfg.batch_size} per epoch, {args.threads} thread(s), best of {args.reps})")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"rows": rows, "samples": args.samples, "threads": args.threads}, fh, indent=1)


if __name__ == "__main__":
    main()
