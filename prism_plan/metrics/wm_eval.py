"""Table 2 for any registered world model: build it per estimate, predict every snapshot, score.

A world model is scored through the plug-in contract: each snapshot becomes a
:class:`~prism_plan.contracts.interfaces.View` (memory, view, visits from the start) and
the model's ``predict_batch`` (one call per chunk) or ``predict`` answers with a
:class:`~prism_plan.contracts.interfaces.MapHypothesis`.  Hard predictions are its
``tiles``; the goal score is its goal channel (``probs[GOAL]``) or, without
``probs``, its goal tile; Brier, ECE and cross-entropy use ``probs`` (or the
one-hot of ``tiles``: a hard guess is scored as a certain one).  Snapshot ``i``
of estimate ``e`` is predicted with ``derive_seed(base, WORLDMODEL_EVAL,
"predict", model, e, i)``.

A model may instead offer ``table2_outputs(snaps, seed, samples)`` returning a
:class:`Outputs` -- the GAN does, to keep the paper's procedure (first sample for
hard predictions, the mean of 10 for the probability metrics).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prism_plan.contracts.interfaces import View
from prism_plan.contracts.interfaces import hook as plugin_hook
from prism_plan.core.seeds import WORLDMODEL_EVAL, derive_seed
from prism_plan.core.tiles import GOAL
from prism_plan.metrics.worldmodel import (
    Snapshots,
    goal_metrics,
    map_metrics,
    one_hot5,
    probability_metrics,
    reliability,
)

CHUNK = 500


@dataclass
class Outputs:
    """What Table 2 scores for N snapshots."""

    tiles: np.ndarray                  # (N, H, W) hard predictions
    goal_score: np.ndarray             # (N, H, W) goal probability (or any score) per cell
    probs: np.ndarray | None           # (N, 5, H, W) class probabilities, None for hard guesses
    extra: dict[str, Any] = field(default_factory=dict)


def views(snaps: Snapshots, start: int = 0, stop: int | None = None) -> list[View]:
    """The agent's View at each snapshot (LiDAR only when the snapshots carry it)."""
    stop = len(snaps.memory) if stop is None else stop
    out = []
    for i in range(start, stop):
        visits = snaps.visits[i] if snaps.visits else ()
        visible = snaps.visible[i] if snaps.visible is not None else snaps.observation[i] >= 0
        out.append(View(memory=snaps.memory[i], observation=snaps.observation[i], visible=visible,
                        lidar=None if snaps.lidar is None else snaps.lidar[i],
                        position=visits[-1] if visits else (-1, -1), visits=visits,
                        step=int(snaps.budget[i])))
    return out


def predict_all(model: Any, snaps: Snapshots, name: str, estimate: int, base: int) -> Outputs:
    """Every snapshot through the plug-in contract (``predict_batch`` per chunk where offered)."""
    tiles, goal, probs, have_probs = [], [], [], True
    n = len(snaps.memory)
    for s in range(0, n, CHUNK):
        vs = views(snaps, s, min(s + CHUNK, n))
        rngs = [np.random.default_rng(derive_seed(base, WORLDMODEL_EVAL, "predict", name, estimate, i))
                for i in range(s, s + len(vs))]
        if hasattr(model, "predict_batch"):
            hyps = model.predict_batch(vs, rngs)
        else:
            hyps = [model.predict(v, r) for v, r in zip(vs, rngs)]
        for h in hyps:
            t = np.asarray(h.tiles)
            tiles.append(t)
            if h.probs is None:
                have_probs = False
            else:
                probs.append(np.asarray(h.probs, dtype=np.float32))
            goal.append(probs[-1][GOAL] if h.probs is not None else (t == GOAL).astype(np.float32))
    tiles_a = np.stack(tiles)
    return Outputs(tiles_a, np.stack(goal), np.stack(probs) if have_probs else None)


def score(out: Outputs, snaps: Snapshots) -> tuple[dict[str, Any], dict[str, list[float]]]:
    """Every Table 2 metric (pooled and per budget) and the reliability bins of one estimate."""
    probs = out.probs if out.probs is not None else one_hot5(out.tiles)
    metrics = (map_metrics(out.tiles, snaps) | goal_metrics(out.goal_score, snaps)
               | probability_metrics(probs, snaps) | out.extra)
    metrics["has_probs"] = out.probs is not None
    metrics["by_budget"] = {}
    for b in sorted(set(snaps.budget.tolist())):
        sel = snaps.budget == b
        sub = snaps.subset(sel)
        metrics["by_budget"][str(b)] = (map_metrics(out.tiles[sel], sub) | goal_metrics(out.goal_score[sel], sub)
                                        | probability_metrics(probs[sel], sub))
    return metrics, reliability(probs, snaps)


def evaluate(model: Any, snaps: Snapshots, name: str, estimate: int = 0, base: int = 0,
             samples: int = 10) -> tuple[dict[str, Any], dict[str, list[float]]]:
    """Table 2 metrics and reliability bins of one built world model on ``snaps``."""
    hook = plugin_hook(model, "table2_outputs")
    out = hook(snaps, seed=base, samples=samples) if callable(hook) else predict_all(model, snaps, name, estimate, base)
    return score(out, snaps)


__all__ = ["CHUNK", "Outputs", "evaluate", "predict_all", "score", "views"]
