"""overlay_belief: evidence written into a world model's probabilities and samples."""

from __future__ import annotations

import numpy as np

from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.core.memory import overlay_belief
from prism_plan.core.tiles import EMPTY, GOAL, NUM_CHANNELS, SLIPPERY, UNKNOWN, WALL


def _belief(seed: int, shape=(4, 5), k: int = 3) -> MapHypothesis:
    rng = np.random.default_rng(seed)
    probs = rng.random((NUM_CHANNELS, *shape))
    probs /= probs.sum(axis=0)
    samples = rng.integers(0, 4, size=(k, *shape))
    return MapHypothesis(tiles=rng.integers(0, 4, size=shape), probs=probs, info={"ess": 2.5}, samples=samples)


def _evidence(shape=(4, 5), goal: bool = False) -> np.ndarray:
    evidence = np.full(shape, UNKNOWN)
    evidence[0, :4] = [EMPTY, WALL, SLIPPERY, EMPTY]
    evidence[1, 0] = WALL
    if goal:
        evidence[1, 1] = GOAL
    return evidence


def test_known_cells_become_one_hot_and_unknown_cells_keep_the_model_belief():
    hyp, evidence = _belief(0), _evidence()
    tiles = np.zeros((4, 5), dtype=np.int64)
    out = overlay_belief(hyp, tiles, evidence)
    known = evidence != UNKNOWN
    for r, c in zip(*np.nonzero(known)):
        expected = np.zeros(NUM_CHANNELS)
        expected[evidence[r, c]] = 1.0
        np.testing.assert_array_equal(out.probs[:, r, c], expected)
    np.testing.assert_allclose(out.probs[:, ~known], hyp.probs[:, ~known])
    assert out.tiles is tiles and out.info == {"ess": 2.5}


def test_a_known_goal_takes_all_goal_probability_and_the_rest_renormalises():
    hyp, evidence = _belief(1), _evidence(goal=True)
    model_probs = hyp.probs.copy()
    out = overlay_belief(hyp, np.zeros((4, 5), dtype=np.int64), evidence)
    np.testing.assert_array_equal(hyp.probs, model_probs)  # the model's array is not written into
    unknown = evidence == UNKNOWN
    assert (out.probs[GOAL][unknown] == 0).all() and out.probs[GOAL][1, 1] == 1.0
    np.testing.assert_allclose(out.probs.sum(axis=0), 1.0)
    rest = hyp.probs.copy()
    rest[GOAL] = 0.0
    np.testing.assert_allclose(out.probs[:, unknown], (rest / rest.sum(axis=0))[:, unknown])


def test_a_cell_whose_only_mass_was_goal_gets_no_probability_once_the_goal_is_known():
    hyp = _belief(2)
    probs = hyp.probs.copy()
    probs[:, 3, 4] = 0.0
    probs[GOAL, 3, 4] = 1.0
    out = overlay_belief(MapHypothesis(tiles=hyp.tiles, probs=probs), hyp.tiles, _evidence(goal=True))
    assert (out.probs[:, 3, 4] == 0).all() and np.isfinite(out.probs).all()


def test_samples_carry_the_evidence_and_drop_a_stray_goal_once_it_is_known():
    hyp = _belief(3)
    samples = hyp.samples.copy()
    samples[:, 3, 3] = GOAL
    hyp = MapHypothesis(tiles=hyp.tiles, probs=hyp.probs, samples=samples)
    before = samples.copy()
    for goal in (False, True):
        evidence = _evidence(goal=goal)
        known = evidence != UNKNOWN
        out = overlay_belief(hyp, hyp.tiles, evidence)
        assert (out.samples[:, known] == evidence[known]).all()
        assert (out.samples[:, 3, 3] == (EMPTY if goal else GOAL)).all()
        other = ~known
        other[3, 3] = False
        if goal:
            other &= before[0] != GOAL
        assert (out.samples[0][other] == before[0][other]).all()
    np.testing.assert_array_equal(hyp.samples, before)  # the model's own arrays are not written
    assert not np.shares_memory(out.probs, hyp.probs)


def test_a_belief_without_probabilities_or_samples_stays_without():
    tiles = np.zeros((4, 5), dtype=np.int64)
    out = overlay_belief(MapHypothesis(tiles=tiles), tiles, _evidence(goal=True))
    assert out.probs is None and out.samples is None and out.tiles is tiles
