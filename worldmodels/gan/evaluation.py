"""Direct world-model evaluation (the paper's Table 2).

1,000 held-out worlds (200 per randomness level; seeds from the
WORLDMODEL_EVAL stream, disjoint from training), the robot at the start,
snapshots of memory and view after 0, 5, 10 and 20 moves of the paper's seeded
exploration fallback (history 20; the walk does not stop at the goal).  Map
metrics over cells still unknown in memory, counts pooled over the four
budgets; hard predictions from the first generator sample (the inference
pipeline: noise, jitter 0.05, goal clamp); Brier and ECE on the mean of 10
samples.  Goal metrics over snapshots whose goal is still unseen: the predicted
goal is the unknown cell with the highest goal probability (first sample; the
10-sample mean is reported as ``*_mean10``).  Readings where the paper is
silent: macro IoU over the four real classes (empty, wall, slippery, goal),
classes absent from both prediction and truth skipped; a fifth-channel argmax
reads as empty for hard predictions; Brier over all five channels; ECE's
predicted class is the 5-way argmax of the mean vector (15 equal-width bins).
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np
import torch

from prism_plan.exploration import Explorer
from prism_plan.memory import Memory
from prism_plan.seeds import WORLDMODEL_EVAL, derive_seed
from prism_plan.sensing import SensorConfig, sense
from prism_plan.tiles import EMPTY, GOAL, KNOWN_TILES, NUM_CHANNELS, UNKNOWN, WALL, decode_classes
from prism_plan.worlds import WorldConfig, generate_world
from worldmodels.centre_prior import nearest_unknown_to_centre

BUDGETS = (0, 5, 10, 20)
METRICS = ("unknown_cell_accuracy", "macro_iou", "wall_precision", "wall_recall", "goal_top1",
           "goal_error", "brier", "ece", "cross_entropy")
#: The paper's Table 2, mean row (per-checkpoint SDs where given).
PAPER = {"unknown_cell_accuracy": 71.70, "unknown_cell_accuracy_sd": 1.26, "macro_iou": 0.292,
         "wall_precision": 75.36, "wall_recall": 75.66, "goal_top1": 28.22, "goal_top1_sd": 1.75,
         "goal_error": 2.13, "brier": 0.558, "ece": 0.074}


@dataclass
class Snapshots:
    """N partial maps: memory (N, H, W), view (N, H, W), truth (N, H, W), budget (N,), level (N,)."""

    memory: np.ndarray
    observation: np.ndarray
    truth: np.ndarray
    budget: np.ndarray
    level: np.ndarray
    lidar: np.ndarray | None = None


def make_snapshots(worlds_per_level: int, levels: tuple[float, ...], base: int = 0,
                   world: WorldConfig | None = None, sensors: SensorConfig | None = None,
                   budgets: tuple[int, ...] = BUDGETS) -> Snapshots:
    world, sensors = world or WorldConfig(), sensors or SensorConfig()
    mem, obs, truth, bud, lev, lid = [], [], [], [], [], []
    for level in levels:
        for i in range(worlds_per_level):
            w = generate_world(world.size, level, np.random.default_rng(
                derive_seed(base, WORLDMODEL_EVAL, "world", float(level), i)), world)
            noise = np.random.default_rng(derive_seed(base, WORLDMODEL_EVAL, "sensor", float(level), i))
            explorer = Explorer(random.Random(derive_seed(base, WORLDMODEL_EVAL, "explore", float(level), i)))
            memory, pos = Memory(w.tiles.shape), w.start
            o = sense(w.tiles, pos, sensors, noise)
            memory.update(o)
            for moves in range(max(budgets) + 1):
                if moves in budgets:
                    mem.append(memory.tiles.copy()); obs.append(o.tiles.copy())
                    truth.append(w.tiles); bud.append(moves); lev.append(level); lid.append(o.lidar)
                explorer.record(pos)
                nxt = explorer.choose(memory.tiles, pos)
                if nxt is not None:  # stuck (never on a connected start): later snapshots repeat
                    pos = nxt
                    o = sense(w.tiles, pos, sensors, noise)
                    memory.update(o)
    return Snapshots(np.stack(mem), np.stack(obs), np.stack(truth), np.array(bud), np.array(lev),
                     np.stack(lid) if sensors.lidar else None)


def _one_hot5(tiles: np.ndarray) -> np.ndarray:
    """(N, 5, H, W) one-hot of tile codes 0..3 (channel 4 stays zero)."""
    out = np.zeros((tiles.shape[0], NUM_CHANNELS, *tiles.shape[1:]), dtype=np.float32)
    for ch, code in enumerate(KNOWN_TILES):
        out[:, ch] = tiles == code
    return out


def map_metrics(pred: np.ndarray, snaps: Snapshots) -> dict[str, float]:
    """Accuracy, macro IoU (4 classes) and wall precision/recall over unknown cells."""
    unknown = snaps.memory == UNKNOWN
    p, t = pred[unknown], snaps.truth[unknown]
    ious = []
    for code in KNOWN_TILES:
        inter = np.sum((p == code) & (t == code))
        union = np.sum((p == code) | (t == code))
        if union:
            ious.append(inter / union)
    pw, tw = p == WALL, t == WALL
    return {"unknown_cell_accuracy": 100.0 * float(np.mean(p == t)) if len(t) else float("nan"),
            "macro_iou": float(np.mean(ious)) if ious else float("nan"),
            "wall_precision": 100.0 * float(np.sum(pw & tw) / max(np.sum(pw), 1)),
            "wall_recall": 100.0 * float(np.sum(pw & tw) / max(np.sum(tw), 1)),
            "unknown_cells": len(t)}


def goal_metrics(goal_prob: np.ndarray, snaps: Snapshots) -> dict[str, float]:
    """Top-1 and Manhattan error of the highest-goal-probability unknown cell, goal still unseen."""
    unseen = ~(snaps.memory == GOAL).reshape(len(snaps.memory), -1).any(1)
    hits, errors = [], []
    w = snaps.truth.shape[2]
    for i in np.nonzero(unseen)[0]:
        score = np.where(snaps.memory[i] == UNKNOWN, goal_prob[i], -np.inf)
        r, c = divmod(int(np.argmax(score)), w)
        tr, tc = np.argwhere(snaps.truth[i] == GOAL)[0]
        hits.append(r == tr and c == tc)
        errors.append(abs(r - tr) + abs(c - tc))
    return {"goal_top1": 100.0 * float(np.mean(hits)) if hits else float("nan"),
            "goal_error": float(np.mean(errors)) if errors else float("nan"),
            "goal_snapshots": len(hits)}


def probability_metrics(mean_probs: np.ndarray, snaps: Snapshots, bins: int = 15) -> dict[str, float]:
    """5-class Brier, ECE (15 equal-width bins) and cross-entropy over unknown cells."""
    unknown = snaps.memory == UNKNOWN
    probs = np.moveaxis(mean_probs, 1, -1)[unknown]          # (cells, 5)
    target = np.moveaxis(_one_hot5(snaps.truth), 1, -1)[unknown]
    brier = float(np.mean(np.sum((probs - target) ** 2, axis=1)))
    conf, cls = probs.max(1), probs.argmax(1)
    correct = target[np.arange(len(cls)), cls] == 1
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.digitize(conf, edges[1:-1], right=True), 0, bins - 1)
    ece = 0.0
    for b in range(bins):
        sel = which == b
        if sel.any():
            ece += sel.mean() * abs(correct[sel].mean() - conf[sel].mean())
    ce = float(np.mean(-np.log(np.clip(np.sum(probs * target, axis=1), 1e-12, None))))
    return {"brier": brier, "ece": float(ece), "cross_entropy": ce}


def evaluate_model(model, snaps: Snapshots, samples: int = 10, seed: int = 0,
                   chunk: int = 1000) -> dict[str, float]:
    """Every metric of one GAN world model (``model.sample_probs``) on ``snaps``."""
    gen = torch.Generator().manual_seed(derive_seed(seed, WORLDMODEL_EVAL, "noise"))
    firsts, means, seconds = [], [], []
    for s in range(0, len(snaps.memory), chunk):
        lidar = None if snaps.lidar is None else snaps.lidar[s:s + chunk]
        probs = model.sample_probs(snaps.memory[s:s + chunk], snaps.observation[s:s + chunk], gen, samples, lidar)
        firsts.append(probs[0].numpy()); means.append(probs.mean(0).numpy())
        seconds.append(probs[min(1, samples - 1)].numpy().argmax(1))
    first, mean = np.concatenate(firsts), np.concatenate(means)
    pred = decode_classes(first.argmax(1))
    unknown = snaps.memory == UNKNOWN
    # Diagnostics: how often the always-zero fifth channel wins, and how much two noise draws differ.
    diag = {"fifth_channel_argmax": 100.0 * float(np.mean(first.argmax(1)[unknown] == NUM_CHANNELS - 1)),
            "sample_disagreement": 100.0 * float(np.mean((first.argmax(1) != np.concatenate(seconds))[unknown])),
            # Alternative readings of the metric definitions, for the gap investigation.
            "unknown_cell_accuracy_mean10": map_metrics(decode_classes(mean.argmax(1)), snaps)["unknown_cell_accuracy"]}
    out = map_metrics(pred, snaps) | goal_metrics(first[:, GOAL], snaps) | probability_metrics(mean, snaps)
    g10 = goal_metrics(mean[:, GOAL], snaps)
    out |= {"goal_top1_mean10": g10["goal_top1"], "goal_error_mean10": g10["goal_error"]} | diag
    out["by_budget"] = {str(b): map_metrics(pred[snaps.budget == b], _subset(snaps, snaps.budget == b))
                        | goal_metrics(first[snaps.budget == b, GOAL], _subset(snaps, snaps.budget == b))
                        for b in sorted(set(snaps.budget.tolist()))}
    return out


def _subset(snaps: Snapshots, sel: np.ndarray) -> Snapshots:
    return Snapshots(snaps.memory[sel], snaps.observation[sel], snaps.truth[sel], snaps.budget[sel], snaps.level[sel],
                     None if snaps.lidar is None else snaps.lidar[sel])


def baselines(snaps: Snapshots) -> dict[str, dict[str, float]]:
    """The trivial guesses Table 2 always carries."""
    n = len(snaps.memory)
    wall = np.where(snaps.memory == UNKNOWN, WALL, snaps.memory)
    all_wall = map_metrics(wall, snaps) | probability_metrics(_one_hot5(wall), snaps)
    centre_map = np.where(snaps.memory == UNKNOWN, EMPTY, snaps.memory)
    goal_prob = np.zeros(snaps.memory.shape, dtype=np.float32)
    for i in range(n):
        if not (snaps.memory[i] == GOAL).any():
            cell = nearest_unknown_to_centre(snaps.memory[i])
            if cell is not None:
                centre_map[i][cell] = GOAL
                goal_prob[i][cell] = 1.0
    centre = map_metrics(centre_map, snaps) | goal_metrics(goal_prob, snaps) | probability_metrics(
        _one_hot5(centre_map), snaps)
    return {"all-wall": all_wall, "centre-goal": centre}


def summarise(per_checkpoint: dict[str, dict[str, float]]) -> tuple[dict[str, float], dict[str, float]]:
    """Unweighted mean and sample SD across checkpoints, per metric."""
    mean, sd = {}, {}
    keys = [k for k, v in next(iter(per_checkpoint.values())).items() if isinstance(v, (int, float))]
    for k in keys:
        vals = np.array([m[k] for m in per_checkpoint.values()], dtype=float)
        mean[k] = float(vals.mean())
        sd[k] = float(vals.std(ddof=1)) if len(vals) > 1 else 0.0
    return mean, sd
