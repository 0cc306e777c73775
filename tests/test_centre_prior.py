"""The centre prior: unknown reads empty, the unknown cell nearest the centre is the goal guess."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.contracts.interfaces import View
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL
from worldmodels.centre_prior import CentrePriorWorldModel, nearest_unknown_to_centre


def _oracle(memory: np.ndarray):
    """Scan in row-major order, keep the first strictly nearer cell."""
    h, w = memory.shape
    best, best_d = None, None
    for r in range(h):
        for c in range(w):
            if memory[r, c] == UNKNOWN:
                d = (r - h // 2) ** 2 + (c - w // 2) ** 2
                if best_d is None or d < best_d:
                    best, best_d = (r, c), d
    return best


def _view(memory: np.ndarray) -> View:
    return View(memory=memory, observation=memory, visible=memory != UNKNOWN, lidar=None,
                position=(0, 0), visits=((0, 0),), step=0)


def test_ties_go_to_the_first_cell_in_row_major_order():
    memory = np.full((10, 10), UNKNOWN)
    memory[5, 5] = EMPTY
    assert nearest_unknown_to_centre(memory) == (4, 5)  # not (5, 4), (5, 6) or (6, 5)
    memory[4, 5] = WALL
    assert nearest_unknown_to_centre(memory) == (5, 4)


@pytest.mark.parametrize("shape", [(10, 10), (7, 7), (6, 9), (1, 5)], ids=lambda s: f"{s[0]}x{s[1]}")
def test_nearest_unknown_matches_a_row_major_scan(shape):
    rng = np.random.default_rng(shape[0] * 31 + shape[1])
    for known_fraction in (0.0, 0.2, 0.5, 0.8, 0.95):
        for _ in range(20):
            memory = np.where(rng.random(shape) < known_fraction, rng.integers(0, 4, shape), UNKNOWN)
            got = nearest_unknown_to_centre(memory)
            assert got == _oracle(memory)
            assert got is None or all(type(v) is int for v in got)


def test_no_unknown_cell_means_no_guess():
    assert nearest_unknown_to_centre(np.zeros((4, 4), dtype=np.int64)) is None


def test_predict_reads_unknown_as_empty_and_puts_the_goal_at_the_guess():
    memory = np.full((5, 5), UNKNOWN)
    memory[0, :] = [EMPTY, WALL, SLIPPERY, WALL, EMPTY]
    memory[2, 2] = WALL
    hyp = CentrePriorWorldModel().predict(_view(memory), np.random.default_rng(0))
    expected = np.where(memory == UNKNOWN, EMPTY, memory)
    expected[1, 2] = GOAL  # (1,2), (2,1), (2,3), (3,2) tie; row-major first
    np.testing.assert_array_equal(hyp.tiles, expected)
    assert (memory[1:, :] == UNKNOWN).sum() == 19  # the view's memory is not written into


def test_predict_adds_no_goal_once_the_goal_is_known():
    memory = np.full((5, 5), UNKNOWN)
    memory[4, 4] = GOAL
    hyp = CentrePriorWorldModel().predict(_view(memory), np.random.default_rng(0))
    assert list(zip(*np.nonzero(hyp.tiles == GOAL))) == [(4, 4)]
    assert (hyp.tiles[memory == UNKNOWN] == EMPTY).all()


def test_predict_on_a_fully_known_map_without_goal_returns_memory():
    memory = np.zeros((3, 3), dtype=np.int64)
    memory[1, 1] = WALL
    hyp = CentrePriorWorldModel().predict(_view(memory), np.random.default_rng(0))
    np.testing.assert_array_equal(hyp.tiles, memory)


def test_the_prior_is_deterministic_and_declares_it():
    model = CentrePriorWorldModel()
    assert model.stochastic is False  # the loop never redraws a deterministic model
    memory = np.full((10, 10), UNKNOWN)
    a = model.predict(_view(memory), np.random.default_rng(1)).tiles
    b = model.predict(_view(memory), np.random.default_rng(2)).tiles
    np.testing.assert_array_equal(a, b)
    assert a[5, 5] == GOAL and (a == GOAL).sum() == 1
