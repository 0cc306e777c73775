"""The ``posterior`` world model against brute force and the real generator.

Oracles: :func:`worldmodels.posterior.exact.exact_posterior` enumerates the
walk's final carved sets exactly; it is itself checked against rejection
sampling with :func:`prism_plan.core.worlds.generate_world` (the generator's own
code), so a misreading of the generator fails one test or the other.
"""

from __future__ import annotations

import random
from dataclasses import replace

import numpy as np
import pytest

from prism_plan.runs.config import Config, load_config
from prism_plan.errors import UserError
from prism_plan.core.exploration import Explorer
from prism_plan.contracts.interfaces import PluginContext, View
from prism_plan.core.memory import Memory
from prism_plan.contracts.registry import load
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL
from prism_plan.core.worlds import WorldConfig, generate_world, place_goal
from worldmodels.posterior import PosteriorConfig, PosteriorWorldModel
from worldmodels.posterior.exact import exact_posterior
from worldmodels.posterior.walk import goal_prior

U = UNKNOWN


def _view(memory, start, position=None) -> View:
    memory = np.array(memory)
    return View(memory=memory, observation=memory, visible=memory != U, lidar=None,
                position=position or start, visits=(start,), step=0)


# -- the oracle against the generator itself ------------------------------------------------------

REJECTION_CASE = {"size": 3, "memory": [[0, 0, U], [U, U, U], [U, U, U]], "start": (0, 0), "levels": (0.0, 1.0)}


@pytest.fixture(scope="module")
def rejection_sample():
    """Worlds from ``generate_world`` with the case's start and observed cells (level drawn uniformly)."""
    c = REJECTION_CASE
    mem = np.array(c["memory"])
    seen = mem != U
    rng = np.random.default_rng(7)
    kept = []
    while len(kept) < 2500:
        w = generate_world(c["size"], c["levels"][rng.integers(len(c["levels"]))], rng)
        if w.start == c["start"] and np.array_equal(w.tiles[seen], mem[seen]):
            kept.append(w.tiles)
    return np.array(kept)


def _max_z(probs, sample):
    worst = 0.0
    for channel in (WALL, GOAL, EMPTY):
        freq = (sample == channel).mean(0)
        se = np.sqrt(np.maximum(probs[channel] * (1 - probs[channel]), 1e-4) / len(sample))
        worst = max(worst, float(np.max(np.abs(freq - probs[channel]) / se)))
    return worst


def test_exact_posterior_agrees_with_rejection_sampling_of_the_generator(rejection_sample):
    c = REJECTION_CASE
    probs = exact_posterior(np.array(c["memory"]), c["start"], WorldConfig(size=3), c["levels"])
    assert _max_z(probs, rejection_sample) < 4.5


@pytest.mark.parametrize("mutant", [{"open_prob": 0.45}, {"deviation_prob": 0.6}],
                         ids=["open-prob-0.45", "deviation-0.6"])
def test_rejection_check_catches_a_misread_generator(rejection_sample, mutant):
    c = REJECTION_CASE
    probs = exact_posterior(np.array(c["memory"]), c["start"], WorldConfig(size=3, **mutant), c["levels"])
    assert _max_z(probs, rejection_sample) > 6.0


@pytest.mark.parametrize("level", [0.0, 0.25, 0.5, 0.75, 1.0], ids=lambda lv: f"level{lv}")
def test_goal_prior_is_the_generators_goal_placement(level):
    rng = np.random.default_rng(int(level * 100))
    draws = 5000
    counts = np.zeros(100)
    for _ in range(draws):
        r, c = place_goal(10, level, rng)
        counts[r * 10 + c] += 1
    prior = goal_prior(10, (level,))[0]
    assert np.array_equal(counts > 0, prior > 0)
    se = np.sqrt(prior * (1 - prior) / draws) + 1e-12
    assert np.max(np.abs(counts / draws - prior) / se) < 4.5


# -- the sampler against the oracle ----------------------------------------------------------------

CASES = {
    "3x3-start-only": (3, [[U, U, U], [U, U, U], [U, U, 0]], (2, 2), (0.0, 1.0), {}),
    "3x3-wall-beside": (3, [[U, U, U], [U, 0, 1], [U, U, U]], (1, 1), (0.0, 0.5, 1.0), {}),
    "3x3-perpendicular": (3, [[0, 0, U], [1, U, U], [U, U, U]], (0, 0), (1.0,), {"deviations": "perpendicular"}),
    "4x4-walls-and-slippery": (4, [[U, U, U, U], [U, 0, 0, U], [U, 1, 2, U], [U, U, U, U]], (1, 1),
                               (0.0, 0.5, 1.0), {}),
    "4x4-goal-seen": (4, [[0, 0, 1, U], [U, 1, 0, U], [U, U, 3, U], [U, U, U, U]], (0, 0), (0.0, 1.0), {}),
}


@pytest.fixture(scope="module")
def exact_cases():
    return {name: exact_posterior(np.array(m), s, WorldConfig(size=n, **kw), lv)
            for name, (n, m, s, lv, kw) in CASES.items()}


def _smc(name, walks=8192, seed=0, sampler=None, **world_changes):
    n, memory, start, levels, kw = CASES[name]
    model = PosteriorWorldModel(WorldConfig(size=n, **(kw | world_changes)), levels,
                                PosteriorConfig(walks=walks, samples=8, **(sampler or {})))
    return model.predict(_view(memory, start), np.random.default_rng(seed))


@pytest.mark.parametrize("name", list(CASES), ids=list(CASES))
def test_sampler_marginals_match_the_exact_posterior(name, exact_cases):
    hyp = _smc(name)
    exact = exact_cases[name]
    assert hyp.info["fallback"] is None
    for channel in (EMPTY, WALL, SLIPPERY, GOAL):
        assert np.max(np.abs(hyp.probs[channel] - exact[channel])) < 0.025, channel


SAMPLERS = {"no-resampling-no-roulette": {"resample_threshold": 0.0, "roulette": 0.0},
            "eager-resampling-and-roulette": {"resample_threshold": 0.95, "roulette": 0.5}}


@pytest.mark.parametrize("sampler", list(SAMPLERS), ids=list(SAMPLERS))
def test_resampling_and_roulette_leave_the_posterior_unbiased(sampler, exact_cases):
    name = "4x4-walls-and-slippery"
    hyp = _smc(name, sampler=SAMPLERS[sampler])
    if sampler.startswith("eager"):
        assert hyp.info["resamples"] > 0 and hyp.info["roulette_killed"] > 0
    else:
        assert hyp.info["resamples"] == 0 and hyp.info["roulette_killed"] == 0
    for channel in (WALL, GOAL):
        assert np.max(np.abs(hyp.probs[channel] - exact_cases[name][channel])) < 0.025


@pytest.mark.parametrize("mutant", ["open-prob-0.4", "observations-ignored"], ids=str)
def test_a_wrong_posterior_fails_the_comparison(mutant, exact_cases):
    name = "4x4-walls-and-slippery"
    if mutant == "open-prob-0.4":
        hyp = _smc(name, open_prob=0.4)
    else:
        n, memory, start, levels, _ = CASES[name]
        blind = np.full((n, n), U)
        blind[start] = EMPTY
        model = PosteriorWorldModel(WorldConfig(size=n), levels, PosteriorConfig(walks=8192))
        hyp = model.predict(_view(blind, start), np.random.default_rng(0))
        memory = np.array(memory)
        hyp.probs[:, memory != U] = exact_cases[name][:, memory != U]  # the harness would overlay these
    diff = max(np.max(np.abs(hyp.probs[c] - exact_cases[name][c])) for c in (WALL, GOAL))
    assert diff > 0.05


# -- late in long episodes, at full randomness --------------------------------------------------


def late_unseen_goal_views(count: int, level: float = 1.0) -> list[View]:
    """Views 30-60 exploration moves into episodes whose goal is still unseen (the hard case)."""
    views = []
    for episode in range(200):
        w = generate_world(10, level, np.random.default_rng(1000 + episode))
        memory, pos, explorer, visits = Memory(w.tiles.shape), w.start, Explorer(random.Random(episode)), [w.start]
        for t in range(61):
            obs = sense(w.tiles, pos, SensorConfig())
            memory.update(obs)
            if t in (30, 45, 60) and not (memory.tiles == GOAL).any():
                views.append(View(memory=memory.tiles.copy(), observation=obs.tiles, visible=obs.visible,
                                  lidar=None, position=pos, visits=tuple(visits), step=t))
                if len(views) == count:
                    return views
            explorer.record(pos)
            pos = explorer.choose(memory.tiles, pos)
            visits.append(pos)
    raise AssertionError("too few late views with the goal unseen")


def test_effective_sample_size_stays_usable_late_at_full_randomness():
    model = PosteriorWorldModel(WorldConfig(), (0.0, 0.25, 0.5, 0.75, 1.0), PosteriorConfig())
    walks = model.config.walks
    for view in late_unseen_goal_views(4):
        a, b = (model.predict(view, np.random.default_rng(seed)) for seed in (1, 2))
        assert a.info["fallback"] is None
        assert a.info["ess"] >= 0.25 * walks and a.info["n_consistent"] >= 0.5 * walks
        assert a.info["ess_distinct"] >= 25
        # Two independent runs agree: the estimate is usable, not one lucky walk.
        unknown = view.memory == U
        assert np.max(np.abs(a.probs[WALL] - b.probs[WALL])[unknown]) < 0.25
        assert 0.5 * np.abs(a.probs[GOAL] - b.probs[GOAL]).sum() < 0.6
    assert model.fallbacks == 0


# -- the hypothesis it returns ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def late_view():
    return late_unseen_goal_views(1)[0]


def test_hypothesis_is_a_consistent_belief(late_view):
    hyp = PosteriorWorldModel().predict(late_view, np.random.default_rng(0))
    memory = late_view.memory
    assert hyp.probs.shape == (5, 10, 10) and np.allclose(hyp.probs.sum(0), 1.0)
    assert np.all(hyp.probs[4] == 0) and np.isclose(hyp.probs[GOAL].sum(), 1.0)
    assert np.all(hyp.probs[GOAL][memory != U] == 0)
    assert (hyp.tiles == GOAL).sum() == 1
    assert hyp.tiles.reshape(-1)[np.argmax(hyp.probs[GOAL])] == GOAL
    known = memory != U
    assert np.array_equal(hyp.tiles[known], memory[known])
    assert hyp.samples.shape == (16, 10, 10)
    for sample in hyp.samples:
        assert (sample == GOAL).sum() == 1 and np.array_equal(sample[known], memory[known])
        assert set(np.unique(sample)) <= {EMPTY, WALL, SLIPPERY, GOAL}


def test_same_generator_same_belief_and_batch_equals_single(late_view):
    model = PosteriorWorldModel(config=PosteriorConfig(walks=512))
    a = model.predict(late_view, np.random.default_rng(3))
    b = model.predict(late_view, np.random.default_rng(3))
    assert np.array_equal(a.probs, b.probs) and np.array_equal(a.samples, b.samples)
    batch = model.predict_batch([late_view, late_view], [np.random.default_rng(3), np.random.default_rng(4)])
    assert np.array_equal(batch[0].probs, a.probs) and np.array_equal(batch[0].samples, a.samples)
    assert not np.array_equal(batch[1].probs, a.probs)


def test_a_seen_goal_is_certain_and_level_posterior_sums_to_one():
    n, memory, start, levels, _ = CASES["4x4-goal-seen"]
    model = PosteriorWorldModel(WorldConfig(size=n), levels, PosteriorConfig(walks=256))
    hyp = model.predict(_view(memory, start), np.random.default_rng(0))
    assert hyp.probs[GOAL][2, 2] == 1.0 and hyp.tiles[2, 2] == GOAL
    assert np.isclose(sum(hyp.info["level_posterior"].values()), 1.0)


def test_an_impossible_memory_is_reported_not_hidden():
    memory = np.full((4, 4), U)
    memory[0, 0] = WALL  # the start is never a wall
    model = PosteriorWorldModel(WorldConfig(size=4), (1.0,), PosteriorConfig(walks=64))
    hyp = model.predict(_view(memory, (0, 0)), np.random.default_rng(0))
    assert hyp.info["fallback"] and model.fallbacks == 1 and hyp.info["n_consistent"] == 0


# -- plug-in wiring ------------------------------------------------------------------------------


def test_entry_point_builds_from_the_run_configuration():
    config = load_config("paper", overrides={"world": {"open_prob": 0.25}, "protocol": {"randomness_levels": [0.5, 1.0]}})
    model = load("worldmodel", "posterior").from_context(PluginContext(config))
    assert model.levels == (0.5, 1.0) and model.world.open_prob == 0.25 and model.name == "posterior"


@pytest.mark.parametrize("change,match", [({"sensors": SensorConfig(noise_sd=0.2)}, "noise_sd"),
                                          ({"world": WorldConfig(size=40)}, "world.size")],
                         ids=["noisy-sensing", "grid-40"])
def test_unsupported_settings_are_refused_as_user_errors(change, match):
    with pytest.raises(UserError, match=match):
        PosteriorWorldModel.from_context(PluginContext(replace(Config(), **change)))


@pytest.mark.parametrize("field,value", [("walks", 0), ("resample_threshold", 1.5)], ids=["walks-0", "threshold-1.5"])
def test_config_out_of_range_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"posterior.{field}"):
        PosteriorConfig(**{field: value})
