"""The GAN's Table 2 procedure: first sample for hard predictions, the mean of 10 for probabilities.

The snapshots and metrics are :mod:`prism_plan.metrics.worldmodel` (shared by every
world model; re-exported here).  What is GAN-specific is how its outputs are
drawn: hard predictions and the goal from the first generator sample (the
inference pipeline: noise, jitter 0.05, goal clamp; a fifth-channel argmax
reads as empty), Brier, ECE and cross-entropy on the mean of ``samples``
draws.  Alternative readings are reported beside them (``*_mean10``: the
10-sample mean for accuracy and the goal), with two diagnostics.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from prism_plan.core.seeds import WORLDMODEL_EVAL, derive_seed
from prism_plan.core.tiles import GOAL, NUM_CHANNELS, UNKNOWN, decode_classes
from prism_plan.metrics.wm_eval import Outputs, score
from prism_plan.metrics.worldmodel import (
    BUDGETS,
    METRICS,
    PAPER,
    Snapshots,
    baselines,
    goal_metrics,
    make_snapshots,
    map_metrics,
    probability_metrics,
    summarise,
)


def table2_outputs(model: Any, snaps: Snapshots, seed: int = 0, samples: int = 10, chunk: int = 1000) -> Outputs:
    """The GAN's hard predictions, goal scores and mean probabilities on ``snaps``."""
    gen = torch.Generator().manual_seed(derive_seed(seed, WORLDMODEL_EVAL, "noise"))
    firsts, means, seconds = [], [], []
    for s in range(0, len(snaps.memory), chunk):
        lidar = None if snaps.lidar is None else snaps.lidar[s:s + chunk]
        probs = model.sample_probs(snaps.memory[s:s + chunk], snaps.observation[s:s + chunk], gen, samples, lidar)
        firsts.append(probs[0].numpy()); means.append(probs.mean(0).numpy())
        seconds.append(probs[min(1, samples - 1)].numpy().argmax(1))
    first, mean = np.concatenate(firsts), np.concatenate(means)
    unknown = snaps.memory == UNKNOWN
    g10 = goal_metrics(mean[:, GOAL], snaps)
    # Diagnostics: how often the always-zero fifth channel wins, and how much two noise draws differ.
    extra = {"goal_top1_mean10": g10["goal_top1"], "goal_error_mean10": g10["goal_error"],
             "fifth_channel_argmax": 100.0 * float(np.mean(first.argmax(1)[unknown] == NUM_CHANNELS - 1)),
             "sample_disagreement": 100.0 * float(np.mean((first.argmax(1) != np.concatenate(seconds))[unknown])),
             "unknown_cell_accuracy_mean10": map_metrics(decode_classes(mean.argmax(1)), snaps)["unknown_cell_accuracy"]}
    return Outputs(decode_classes(first.argmax(1)), first[:, GOAL], mean, extra)


def evaluate_model(model: Any, snaps: Snapshots, samples: int = 10, seed: int = 0,
                   chunk: int = 1000) -> dict[str, Any]:
    """Every metric of one GAN world model (``model.sample_probs``) on ``snaps``."""
    return score(table2_outputs(model, snaps, seed, samples, chunk), snaps)[0]


__all__ = ["BUDGETS", "METRICS", "PAPER", "Snapshots", "baselines", "evaluate_model", "goal_metrics",
           "make_snapshots", "map_metrics", "probability_metrics", "summarise", "table2_outputs"]
