"""Direct world-model evaluation: metric definitions on hand-made cases, snapshots, baselines."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN, WALL
from prism_plan.metrics.worldmodel import (
    Snapshots,
    baselines,
    goal_metrics,
    make_snapshots,
    map_metrics,
    probability_metrics,
)
from worldmodels.centre_prior import nearest_unknown_to_centre


def _snaps(memory, truth) -> Snapshots:
    memory, truth = np.asarray(memory)[None], np.asarray(truth)[None]
    return Snapshots(memory, memory, truth, np.zeros(1, int), np.zeros(1))


def test_map_metrics_count_unknown_cells_only():
    truth = [[WALL, WALL], [EMPTY, GOAL]]
    memory = [[WALL, UNKNOWN], [UNKNOWN, UNKNOWN]]
    pred = np.array([[[EMPTY, WALL], [WALL, GOAL]]])   # the known cell is "wrong" but ignored
    m = map_metrics(pred, _snaps(memory, truth))
    assert m["unknown_cells"] == 3
    assert m["unknown_cell_accuracy"] == pytest.approx(200 / 3)
    assert m["wall_precision"] == 50.0 and m["wall_recall"] == 100.0
    # IoU: wall 1/2, empty 0/1, goal 1/1; slippery absent from both -> skipped
    assert m["macro_iou"] == pytest.approx((0.5 + 0.0 + 1.0) / 3)


def test_goal_metrics_use_unknown_cells_and_skip_seen_goals():
    truth = np.full((10, 10), EMPTY); truth[7, 7] = GOAL
    memory = np.full((10, 10), UNKNOWN)
    prob = np.zeros((1, 10, 10)); prob[0, 7, 5] = 0.9
    g = goal_metrics(prob, _snaps(memory, truth))
    assert g["goal_top1"] == 0.0 and g["goal_error"] == 2.0 and g["goal_snapshots"] == 1
    seen = memory.copy(); seen[7, 7] = GOAL
    assert goal_metrics(prob, _snaps(seen, truth))["goal_snapshots"] == 0


def test_brier_and_ece_on_a_perfect_and_a_hedged_prediction():
    truth = np.full((2, 2), WALL)
    memory = np.full((2, 2), UNKNOWN)
    perfect = np.zeros((1, 5, 2, 2)); perfect[0, 1] = 1.0
    p = probability_metrics(perfect, _snaps(memory, truth))
    assert p["brier"] == pytest.approx(0.0) and p["ece"] == pytest.approx(0.0)
    hedged = np.zeros((1, 5, 2, 2)); hedged[0, 1] = 0.6; hedged[0, 0] = 0.4
    p = probability_metrics(hedged, _snaps(memory, truth))
    assert p["brier"] == pytest.approx(0.4 ** 2 + 0.4 ** 2)
    assert p["ece"] == pytest.approx(0.4)   # confidence 0.6, always right
    assert p["cross_entropy"] == pytest.approx(-np.log(0.6))


def test_snapshots_grow_memory_with_the_budget():
    s = make_snapshots(2, (0.0, 1.0), base=0)
    assert len(s.memory) == 2 * 2 * 4
    known = (s.memory != UNKNOWN).reshape(4, 4, -1).sum(-1)    # (world, budget)
    assert (np.diff(known, axis=1) >= 0).all()
    assert np.array_equal(s.budget[:4], [0, 5, 10, 20])
    again = make_snapshots(2, (0.0, 1.0), base=0)
    assert np.array_equal(s.memory, again.memory)
    other = make_snapshots(2, (0.0, 1.0), base=1)
    assert not np.array_equal(s.truth, other.truth)


def test_trivial_baselines():
    s = make_snapshots(4, (0.0, 0.5, 1.0), base=0)
    b = baselines(s)
    unknown = s.memory == UNKNOWN
    assert b["all-wall"]["unknown_cell_accuracy"] == pytest.approx(100 * np.mean(s.truth[unknown] == WALL))
    assert b["all-wall"]["wall_recall"] == 100.0
    assert b["centre-goal"]["wall_recall"] == 0.0
    # Centre-goal top-1: how often the unknown cell nearest the centre is the true goal, goal unseen.
    unseen = [i for i in range(len(s.memory)) if not (s.memory[i] == GOAL).any()]
    hits = [nearest_unknown_to_centre(s.memory[i]) == tuple(np.argwhere(s.truth[i] == GOAL)[0]) for i in unseen]
    assert 0 < sum(hits) < len(hits)
    assert b["centre-goal"]["goal_top1"] == pytest.approx(100 * sum(hits) / len(hits))
    assert b["centre-goal"]["goal_snapshots"] == len(unseen)
