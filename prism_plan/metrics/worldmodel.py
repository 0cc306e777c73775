"""Table 2's snapshots and metrics, for any world model: what is scored and how.

1,000 held-out worlds (200 per randomness level; seeds from the
WORLDMODEL_EVAL stream, disjoint from training), the robot at the start,
snapshots of memory and view after 0, 5, 10 and 20 moves of the paper's seeded
exploration fallback (history 20; the walk does not stop at the goal).  Map
metrics over cells still unknown in memory, counts pooled over the four
budgets.  Goal metrics over snapshots whose goal is still unseen: the
predicted goal is the unknown cell with the highest goal score.  Readings where
the paper is silent: macro IoU over the four real classes (empty, wall,
slippery, goal), classes absent from both prediction and truth skipped; Brier
over all five channels; ECE's predicted class is the 5-way argmax (15
equal-width bins); cross-entropy is the mean of ``-log p(true class)`` per
unknown cell (probabilities clipped at 1e-12).  The reliability diagram bins
the predicted P(wall) of unknown cells (15 equal-width bins) against the
observed wall frequency.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from prism_plan.core.exploration import Explorer
from prism_plan.core.memory import Memory, nearest_unknown_to_centre
from prism_plan.core.seeds import WORLDMODEL_EVAL, derive_seed
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.tiles import EMPTY, GOAL, KNOWN_TILES, NUM_CHANNELS, UNKNOWN, WALL, Cell
from prism_plan.core.worlds import World, WorldConfig, generate_world

BUDGETS = (0, 5, 10, 20)
METRICS = ("unknown_cell_accuracy", "macro_iou", "wall_precision", "wall_recall", "goal_top1",
           "goal_error", "brier", "ece", "cross_entropy")
RELIABILITY_BINS = 15
#: The paper's Table 2, mean row (per-checkpoint SDs where given).
PAPER = {"unknown_cell_accuracy": 71.70, "unknown_cell_accuracy_sd": 1.26, "macro_iou": 0.292,
         "wall_precision": 75.36, "wall_recall": 75.66, "goal_top1": 28.22, "goal_top1_sd": 1.75,
         "goal_error": 2.13, "brier": 0.558, "ece": 0.074}


@dataclass
class Snapshots:
    """N partial maps: memory (N, H, W), view (N, H, W), truth (N, H, W), budget (N,), level (N,).

    ``visible`` (N, H, W) and ``visits`` (the cells stood on, start first) let a world model
    that reads the whole :class:`~prism_plan.contracts.interfaces.View` be evaluated too.
    """

    memory: np.ndarray
    observation: np.ndarray
    truth: np.ndarray
    budget: np.ndarray
    level: np.ndarray
    lidar: np.ndarray | None = None
    visible: np.ndarray | None = None
    visits: list[tuple[Cell, ...]] = field(default_factory=list)

    def subset(self, sel: np.ndarray) -> Snapshots:
        idx = np.nonzero(sel)[0]
        return Snapshots(self.memory[sel], self.observation[sel], self.truth[sel], self.budget[sel],
                         self.level[sel], None if self.lidar is None else self.lidar[sel],
                         None if self.visible is None else self.visible[sel],
                         [self.visits[i] for i in idx] if self.visits else [])


def make_snapshots(worlds_per_level: int, levels: tuple[float, ...], base: int = 0,
                   world: WorldConfig | None = None, sensors: SensorConfig | None = None,
                   budgets: tuple[int, ...] = BUDGETS, draw: Callable[[float, int], World] | None = None) -> Snapshots:
    """Memory snapshots after 0..max(budgets) exploration moves on ``worlds_per_level`` worlds per level.

    ``draw(level, i)`` gives world ``i`` of a level from a world source (a family, a MovingAI
    map: :func:`prism_plan.runs.worlds.world_source`), explored under ``world.connectivity``
    and with the goal in memory from the start where the source gives it; without ``draw``
    the worlds are the paper generator's, seeded from ``base`` apart from the episodes' worlds.
    """
    world, sensors = world or WorldConfig(), sensors or SensorConfig()
    mem, obs, truth, bud, lev, lid, vis, visits = [], [], [], [], [], [], [], []
    for level in levels:
        for i in range(worlds_per_level):
            w = generate_world(world.size, level, np.random.default_rng(
                derive_seed(base, WORLDMODEL_EVAL, "world", float(level), i)), world) if draw is None \
                else draw(level, i)
            noise = np.random.default_rng(derive_seed(base, WORLDMODEL_EVAL, "sensor", float(level), i))
            explorer_rng = random.Random(derive_seed(base, WORLDMODEL_EVAL, "explore", float(level), i))
            explorer = Explorer(explorer_rng) if draw is None else Explorer(explorer_rng,
                                                                            connectivity=world.connectivity)
            memory, pos = Memory(w.tiles.shape), w.start
            if getattr(w, "goal_known", False):  # a MovingAI query (or a family option): the goal is given
                memory.tiles[w.goal] = GOAL
            o = sense(w.tiles, pos, sensors, noise)
            memory.update(o)
            walked = [pos]
            for moves in range(max(budgets) + 1):
                if moves in budgets:
                    mem.append(memory.tiles.copy()); obs.append(o.tiles.copy()); vis.append(o.visible.copy())
                    truth.append(w.tiles); bud.append(moves); lev.append(level); lid.append(o.lidar)
                    visits.append(tuple(walked))
                explorer.record(pos)
                nxt = explorer.choose(memory.tiles, pos)
                if nxt is not None:  # stuck (never on a connected start): later snapshots repeat
                    pos = nxt
                    walked.append(pos)
                    o = sense(w.tiles, pos, sensors, noise)
                    memory.update(o)
    return Snapshots(np.stack(mem), np.stack(obs), np.stack(truth), np.array(bud), np.array(lev),
                     np.stack(lid) if sensors.lidar else None, np.stack(vis), visits)


def one_hot5(tiles: np.ndarray) -> np.ndarray:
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
    target = np.moveaxis(one_hot5(snaps.truth), 1, -1)[unknown]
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


def reliability(probs: np.ndarray, snaps: Snapshots, bins: int = RELIABILITY_BINS) -> dict[str, list[float]]:
    """Predicted P(wall) of unknown cells in equal-width bins: cell count, mean prediction, wall frequency."""
    unknown = snaps.memory == UNKNOWN
    p = probs[:, WALL][unknown].astype(np.float64)
    wall = (snaps.truth[unknown] == WALL).astype(np.float64)
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.digitize(p, edges[1:-1], right=True), 0, bins - 1)
    count = np.bincount(which, minlength=bins).astype(float)
    psum = np.bincount(which, weights=p, minlength=bins)
    wsum = np.bincount(which, weights=wall, minlength=bins)
    return {"edges": edges.tolist(), "count": count.tolist(), "predicted_sum": psum.tolist(),
            "wall_sum": wsum.tolist()}


def pool_reliability(parts: list[dict[str, list[float]]]) -> dict[str, list[float | None]]:
    """Sum the bins of several estimates; add the per-bin mean prediction and observed frequency."""
    out: dict[str, list] = {"edges": parts[0]["edges"]}
    for key in ("count", "predicted_sum", "wall_sum"):
        out[key] = np.sum([p[key] for p in parts], axis=0).tolist()
    out["predicted"] = [s / n if n else None for s, n in zip(out["predicted_sum"], out["count"])]
    out["observed"] = [s / n if n else None for s, n in zip(out["wall_sum"], out["count"])]
    return out


def baselines(snaps: Snapshots) -> dict[str, dict[str, float]]:
    """The trivial guesses Table 2 always carries."""
    n = len(snaps.memory)
    wall = np.where(snaps.memory == UNKNOWN, WALL, snaps.memory)
    all_wall = map_metrics(wall, snaps) | probability_metrics(one_hot5(wall), snaps)
    centre_map = np.where(snaps.memory == UNKNOWN, EMPTY, snaps.memory)
    goal_prob = np.zeros(snaps.memory.shape, dtype=np.float32)
    for i in range(n):
        if not (snaps.memory[i] == GOAL).any():
            cell = nearest_unknown_to_centre(snaps.memory[i])
            if cell is not None:
                centre_map[i][cell] = GOAL
                goal_prob[i][cell] = 1.0
    centre = map_metrics(centre_map, snaps) | goal_metrics(goal_prob, snaps) | probability_metrics(
        one_hot5(centre_map), snaps)
    return {"all-wall": all_wall, "centre-goal": centre}


def summarise(per_checkpoint: dict[str, dict[str, float]]) -> tuple[dict[str, float], dict[str, float]]:
    """Unweighted mean and sample SD across checkpoints, per metric."""
    mean, sd = {}, {}
    keys = [k for k, v in next(iter(per_checkpoint.values())).items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)]
    for k in keys:
        vals = np.array([m[k] for m in per_checkpoint.values() if isinstance(m.get(k), (int, float))], dtype=float)
        mean[k] = float(vals.mean())
        sd[k] = float(vals.std(ddof=1)) if len(vals) > 1 else 0.0
    return mean, sd
