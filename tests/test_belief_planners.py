"""Belief planners (issue 12, item 2): astar-risk, goal-commit and hindsight on hand-built beliefs."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from planners.astar import AStarPlanner, DijkstraPlanner
from planners.belief import AStarRiskPlanner, BeliefConfig, GoalCommitPlanner, HindsightPlanner
from planners.belief.astar_risk import expected_costs, plan_on_costs
from planners.belief.beliefs import draw_samples, probs_from_samples
from planners.belief.hindsight import costs_to_goal
from prism_plan.core.encoding import one_hot
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.core.paths import validate_path
from prism_plan.core.tiles import DEFAULT_COSTS, EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL
from prism_plan.core.worlds import generate_world

PLANNERS = [AStarRiskPlanner, GoalCommitPlanner, HindsightPlanner]
IDS = ["astar-risk", "goal-commit", "hindsight"]


def harness_valid(path, tiles, start):
    """The harness's check: start, unit steps, bounds, walls of the overlaid map; any end cell."""
    assert path is not None
    return validate_path(path, tiles, start, path.cells[-1])


def known(tiles):
    """One-hot probabilities of a fully known map (float64)."""
    return one_hot(tiles).astype(np.float64)


def with_cell(probs, cell, **p):
    """``probs`` with one cell's distribution replaced (keys: empty, wall, slippery, goal)."""
    out = probs.copy()
    out[:, cell[0], cell[1]] = 0.0
    for name, value in p.items():
        out[{"empty": EMPTY, "wall": WALL, "slippery": SLIPPERY, "goal": GOAL}[name], cell[0], cell[1]] = value
    return out


# -- astar-risk -----------------------------------------------------------------------------

# A short corridor (row 2; cells (2, 2) and (2, 3) uncertain) or a detour of 8 moves through row 0.
CORRIDOR = np.array([
    [0, 0, 0, 0, 0],
    [0, 1, 1, 1, 0],
    [0, 0, 0, 0, 3],
    [1, 1, 1, 1, 1],
    [1, 1, 1, 1, 1],
])
START, GOAL_CELL = (2, 0), (2, 4)


def corridor_belief(p_wall, cells=(2, 3)):
    probs = known(CORRIDOR)
    tiles = CORRIDOR.copy()
    for c in cells:
        probs = with_cell(probs, (2, c), empty=1 - p_wall, wall=p_wall)
        tiles[2, c] = WALL if p_wall > 0.5 else EMPTY  # the argmax map
    return tiles, MapHypothesis(tiles=tiles, probs=probs)


@pytest.mark.parametrize("p_wall,lam,first", [
    (0.2, 1.0, (2, 1)),   # corridor: 4 + 2 * 0.25 < 8
    (0.4, 1.0, (2, 1)),   # 4 + 2 * 0.67 = 5.3 < 8
    (0.4, 4.0, (1, 0)),   # 4 + 8 * 0.67 = 9.3 > 8: the detour, though the argmax map shows the corridor open
    (0.7, 1.0, (1, 0)),   # 4 + 2 * 2.33 = 8.7 > 8
    (0.7, 0.0, (2, 1)),   # no penalty: the expected non-wall cost alone prefers the corridor
], ids=["low-risk-corridor", "moderate-risk-corridor", "moderate-risk-high-lambda-detour",
        "high-risk-detour", "lambda-0-ignores-risk"])
def test_astar_risk_trades_a_risky_corridor_against_a_safe_detour(p_wall, lam, first):
    tiles, belief = corridor_belief(p_wall)
    path = AStarRiskPlanner(BeliefConfig(risk_wall_penalty=lam)).plan(tiles, START, GOAL_CELL, None, belief=belief)
    valid = harness_valid(path, tiles, START)
    assert valid.cells[1] == first
    assert AStarPlanner().plan(tiles, START, GOAL_CELL).cells[1] == ((2, 1) if p_wall < 0.5 else (1, 0))


@pytest.mark.parametrize("cells,expected", [
    ((2, 3), [(2, 0), (2, 1)]),                  # stops before the tiles' wall at (2, 2)
    ((1, 2, 3), [(2, 0), (1, 0), (0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 4), (2, 4)]),
], ids=["cut-before-a-probable-wall", "first-move-a-probable-wall-replans-around"])
def test_astar_risk_keeps_its_path_inside_what_the_harness_accepts(cells, expected):
    tiles, belief = corridor_belief(0.7, cells)
    path = AStarRiskPlanner(BeliefConfig(risk_wall_penalty=0.0)).plan(tiles, START, GOAL_CELL, None, belief=belief)
    assert harness_valid(path, tiles, START).cells == expected


def test_expected_cost_is_the_renormalised_mean_plus_the_wall_odds():
    probs = np.zeros((5, 1, 4))
    probs[[EMPTY, SLIPPERY], 0, 0] = 0.5                  # 0.5 * 1 + 0.5 * 3 = 2
    probs[[EMPTY, WALL], 0, 1] = 0.5                      # 1 + lambda * 1
    probs[[SLIPPERY, WALL], 0, 2] = [0.25, 0.75]          # 3 + lambda * 3
    probs[WALL, 0, 3] = 1.0                               # certain wall
    got = expected_costs(probs, DEFAULT_COSTS, wall_penalty=2.0)
    np.testing.assert_allclose(got, [[2.0, 3.0, 9.0, np.inf]])


@pytest.mark.parametrize("seed", range(6), ids=lambda s: f"belief-{s}")
def test_astar_risk_search_is_optimal_on_the_expected_cost_grid(seed):
    # Oracle: scipy's Dijkstra over the same entry costs.
    r = np.random.default_rng(seed)
    probs = r.dirichlet([1, 0.6, 0.2, 0.05, 0.01], size=(7, 7)).transpose(2, 0, 1)
    cost = expected_costs(probs, DEFAULT_COSTS, 1.5)
    n = cost.size
    rows, cols, data = [], [], []
    for i in range(n):
        a, b = divmod(i, 7)
        for a2, b2 in ((a - 1, b), (a + 1, b), (a, b - 1), (a, b + 1)):
            if 0 <= a2 < 7 and 0 <= b2 < 7 and np.isfinite(cost[a2, b2]) and np.isfinite(cost[a, b]):
                rows.append(i), cols.append(a2 * 7 + b2), data.append(cost[a2, b2])
    from scipy.sparse import csr_matrix
    dist = dijkstra(csr_matrix((data, (rows, cols)), shape=(n, n)), indices=0)
    found = plan_on_costs(cost, (0, 0), (6, 6)) if np.isfinite(cost[0, 0]) else None
    if found is None:
        assert not np.isfinite(cost[0, 0]) or not np.isfinite(dist[n - 1])
    else:
        assert found[1] == pytest.approx(dist[n - 1])


def test_astar_risk_heads_for_the_most_likely_reachable_goal():
    tiles = np.zeros((5, 5), dtype=np.int64)
    tiles[0:2, 3] = WALL
    tiles[1, 4] = WALL                       # (0, 4) is walled in
    probs = known(tiles)
    probs = with_cell(probs, (0, 4), goal=0.6, empty=0.4)
    probs = with_cell(probs, (4, 4), goal=0.3, empty=0.7)
    probs = with_cell(probs, (4, 0), goal=0.1, empty=0.9)
    tiles[0, 4] = GOAL
    path = AStarRiskPlanner().plan(tiles, (2, 2), (0, 4), None, belief=MapHypothesis(tiles=tiles, probs=probs))
    assert path.cells[-1] == (4, 4) and path.info["target"] == (4, 4)


def test_astar_risk_reads_samples_as_frequencies_and_tiles_alone_as_plain_astar(worlds):
    w = worlds[200]
    samples = np.stack([w.tiles, np.where(w.tiles == SLIPPERY, EMPTY, w.tiles)])
    from_samples = AStarRiskPlanner().plan(w.tiles, w.start, w.goal, None,
                                           belief=MapHypothesis(tiles=w.tiles, samples=samples))
    from_probs = AStarRiskPlanner().plan(w.tiles, w.start, w.goal, None,
                                         belief=MapHypothesis(tiles=w.tiles, probs=probs_from_samples(samples)))
    assert from_samples.cells == from_probs.cells
    plain = AStarRiskPlanner().plan(w.tiles, w.start, w.goal, None, belief=MapHypothesis(tiles=w.tiles))
    assert plain.cells == AStarPlanner().plan(w.tiles, w.start, w.goal).cells


# -- goal-commit ----------------------------------------------------------------------------

def two_goal_belief(p_a, p_b, a_seen_empty=False):
    """Open 7x7, unknown cells (0, 0) = A and (0, 6) = B may hold the goal; start (6, 3)."""
    tiles = np.zeros((7, 7), dtype=np.int64)
    probs = known(tiles)
    probs = with_cell(probs, (0, 0), goal=p_a, empty=1 - p_a)
    probs = with_cell(probs, (0, 6), goal=p_b, empty=1 - p_b)
    rest = 1.0 - p_a - p_b
    if rest > 0:
        probs = with_cell(probs, (0, 3), goal=rest, empty=1 - rest)
    if a_seen_empty:
        probs = with_cell(probs, (0, 0), empty=1.0)
    tiles[np.unravel_index(np.argmax(probs[GOAL]), tiles.shape)] = GOAL
    return tiles, MapHypothesis(tiles=tiles, probs=probs)


def test_goal_commit_keeps_its_guess_through_small_changes_and_drops_it_on_evidence():
    planner = GoalCommitPlanner(BeliefConfig(commit_ratio=0.5, commit_smoothing=1.0)).for_episode(0)
    steps = [((0.50, 0.50, False), (0, 0)),   # a tie: the first argmax, A
             ((0.45, 0.55, False), (0, 0)),   # B now best, A not far behind: keep A (argmax would switch)
             ((0.30, 0.55, False), (0, 0)),   # 0.30 >= 0.5 * 0.55: keep
             ((0.55, 0.45, False), (0, 0)),
             ((0.20, 0.70, False), (0, 6)),   # 0.20 < 0.35: switch to B
             ((0.40, 0.45, False), (0, 6)),   # back near A, but B is kept
             ((0.60, 0.40, True), (0, 6))]    # A seen empty (and B kept anyway)
    for (p_a, p_b, seen), expected in steps:
        tiles, belief = two_goal_belief(p_a, p_b, seen)
        path = planner.plan(tiles, (6, 3), None, None, belief=belief)
        assert harness_valid(path, tiles, (6, 3)).cells[-1] == expected, (p_a, p_b, seen)
    assert planner.switches == 1


def test_goal_commit_switches_as_soon_as_its_goal_cell_is_seen_empty():
    planner = GoalCommitPlanner(BeliefConfig(commit_ratio=0.01, commit_smoothing=0.2)).for_episode(0)
    tiles, belief = two_goal_belief(0.6, 0.1)
    assert planner.plan(tiles, (6, 3), None, None, belief=belief).cells[-1] == (0, 0)
    tiles, belief = two_goal_belief(0.6, 0.1, a_seen_empty=True)  # A observed, not the goal
    assert planner.plan(tiles, (6, 3), None, None, belief=belief).cells[-1] != (0, 0)
    assert planner.switches == 1


@pytest.mark.parametrize("smoothing,switches", [(1.0, 1), (0.5, 0)], ids=["newest-belief", "running-mean"])
def test_goal_commit_smoothing_rides_out_one_noisy_draw(smoothing, switches):
    # A stochastic model's single draw puts A far below B once; the running mean keeps A.
    planner = GoalCommitPlanner(BeliefConfig(commit_ratio=0.5, commit_smoothing=smoothing))
    for p_a, p_b in [(0.5, 0.4), (0.5, 0.4), (0.15, 0.75), (0.5, 0.4)]:  # mean: 0.325 vs 0.575
        tiles, belief = two_goal_belief(p_a, p_b)
        planner.plan(tiles, (6, 3), None, None, belief=belief)
    assert planner.switches == switches


def test_goal_commit_ratio_1_is_the_argmax_rule():
    planner = GoalCommitPlanner(BeliefConfig(commit_ratio=1.0, commit_smoothing=1.0))
    tiles, belief = two_goal_belief(0.5, 0.5)
    planner.plan(tiles, (6, 3), None, None, belief=belief)
    tiles, belief = two_goal_belief(0.45, 0.55)
    assert planner.plan(tiles, (6, 3), None, None, belief=belief).cells[-1] == (0, 6)


def test_goal_commit_for_episode_is_fresh_and_leaves_the_prototype_alone():
    proto = GoalCommitPlanner()
    first = proto.for_episode(1)
    tiles, belief = two_goal_belief(0.5, 0.5)
    first.plan(tiles, (6, 3), None, None, belief=belief)
    second = proto.for_episode(2)
    assert first.goal == (0, 0) and second.goal is None and proto.goal is None and second is not first


def test_goal_commit_plans_through_unknown_cells_the_model_calls_walls():
    # Freespace: the model's guessed wall across row 3 is ignored; the path is cut where the tiles say wall.
    tiles, belief = two_goal_belief(1.0, 0.0)
    probs = belief.probs.copy()
    for c in range(7):
        probs = with_cell(probs, (3, c), wall=0.9, empty=0.1)
    tiles = tiles.copy()
    tiles[3, :] = WALL
    path = GoalCommitPlanner().plan(tiles, (6, 3), None, None, belief=MapHypothesis(tiles=tiles, probs=probs))
    valid = harness_valid(path, tiles, (6, 3))
    assert valid.cells[-1][0] == 4 and path.info["target"] == (0, 0)


# -- hindsight ------------------------------------------------------------------------------

def spread_goal_samples():
    """Open 5x5, start (2, 2): the goal is east (2, 4) in 4 of 10 samples, (0, 0) in 3, (4, 0) in 3."""
    samples = np.zeros((10, 5, 5), dtype=np.int64)
    for i, cell in enumerate([(2, 4)] * 4 + [(0, 0)] * 3 + [(4, 0)] * 3):
        samples[i][cell] = GOAL
    probs = probs_from_samples(samples)
    tiles = np.zeros((5, 5), dtype=np.int64)
    tiles[2, 4] = GOAL  # the argmax map: the single most likely goal
    return tiles, MapHypothesis(tiles=tiles, probs=probs, samples=samples)


def test_hindsight_takes_the_move_best_on_average_where_the_argmax_map_disagrees():
    tiles, belief = spread_goal_samples()
    assert AStarPlanner().plan(tiles, (2, 2), (2, 4)).cells[1] == (2, 3)
    assert AStarRiskPlanner().plan(tiles, (2, 2), (2, 4), None, belief=belief).cells[1] == (2, 3)
    path = HindsightPlanner().plan(tiles, (2, 2), (2, 4), None, belief=belief)
    assert harness_valid(path, tiles, (2, 2)).cells[1] == (2, 1)
    # west: 1 + 3 on every sample; east: 1 + (4 * 1 + 6 * 5) / 10
    assert path.info["q"][(2, 1)] == pytest.approx(4.0) and path.info["q"][(2, 3)] == pytest.approx(4.4)


def test_hindsight_averages_two_samples_where_the_argmax_map_mixes_them():
    # Sample 1: (1, 0) is a wall, the goal (2, 1).  Sample 2: (1, 0) open, the goal (2, 2).
    # The per-cell argmax map takes sample 2's open cell and sample 1's goal, a map neither
    # sample is, on which west is best; on the samples east is best on average.
    s1 = np.array([[0, 0, 0, 0, 0], [1, 1, 1, 0, 0], [0, 3, 0, 0, 0]])
    s2 = np.array([[0, 0, 0, 0, 0], [0, 1, 1, 0, 0], [0, 0, 3, 0, 0]])
    argmax_map = np.array([[0, 0, 0, 0, 0], [0, 1, 1, 0, 0], [0, 3, 0, 0, 0]])
    belief = MapHypothesis(tiles=argmax_map, probs=probs_from_samples(np.stack([s1, s2])),
                           samples=np.stack([s1, s2]))
    assert AStarPlanner().plan(argmax_map, (0, 1), (2, 1)).cells[1] == (0, 0)
    path = HindsightPlanner().plan(argmax_map, (0, 1), (2, 1), None, belief=belief)
    # west: (1 + 7 [dead end, back and round] + 1 + 4) / 2; east: (1 + 5 + 1 + 4) / 2
    assert path.info["q"] == {(0, 2): pytest.approx(5.5), (0, 0): pytest.approx(6.5)}
    assert harness_valid(path, argmax_map, (0, 1)).cells[1] == (0, 2)


def test_hindsight_charges_a_move_into_a_sampled_wall_one_wasted_step():
    # An unseen neighbour (0, 1): open in sample 1, a wall in sample 2.
    s1 = np.array([[0, 0, 3], [0, 0, 0]])
    s2 = np.array([[0, 1, 3], [0, 0, 0]])
    tiles = s1.copy()
    path = HindsightPlanner().plan(tiles, (0, 0), (0, 2), None, belief=MapHypothesis(tiles=tiles,
                                                                                     samples=np.stack([s1, s2])))
    # east: (1 + 1 + [1 wasted + 4 from the start]) / 2; south: (1 + 3 + 1 + 3) / 2
    assert path.info["q"] == {(0, 1): pytest.approx(3.5), (1, 0): pytest.approx(4.0)}


def test_hindsight_falls_back_to_the_freespace_map_when_no_sample_connects():
    # Both samples wall the goal off; the belief is unsure of those walls, so freespace reaches it.
    s1 = np.array([[0, 0, 1, 3], [0, 0, 1, 0], [0, 0, 1, 0]])
    probs = known(s1)
    for r in range(3):
        probs = with_cell(probs, (r, 2), wall=0.9, empty=0.1)
    samples = np.stack([s1, s1])
    path = HindsightPlanner().plan(s1, (2, 0), (0, 3), None,
                                   belief=MapHypothesis(tiles=s1, probs=probs, samples=samples))
    assert path.info["samples_used"] == 0 and path.cells[:2] in ([(2, 0), (2, 1)], [(2, 0), (1, 0)])
    assert harness_valid(path, s1, (2, 0)).cells[-1][1] == 1  # cut before the tiles' wall column


def test_hindsight_costs_to_goal_match_dijkstra_on_every_sample(worlds):
    samples = np.stack([w.tiles for w in worlds[::37]])
    _, dist = costs_to_goal(samples, DEFAULT_COSTS)
    oracle = DijkstraPlanner()
    for k, w in enumerate(worlds[::37]):
        for cell in [(0, 0), (9, 9), (4, 5), w.start]:
            found = oracle.plan(w.tiles, cell, w.goal)
            got = dist[k, cell[0] * 10 + cell[1]]
            assert (found is None and got == np.inf) or got == pytest.approx(found.cost)


def test_hindsight_draws_are_seeded_per_episode():
    tiles, belief = spread_goal_samples()
    probs_only = MapHypothesis(tiles=tiles, probs=belief.probs)
    proto = HindsightPlanner(BeliefConfig(hindsight_samples=16))
    a = proto.for_episode(5).samples_for(tiles, probs_only)
    b = proto.for_episode(5).samples_for(tiles, probs_only)
    c = proto.for_episode(6).samples_for(tiles, probs_only)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert proto.for_episode(5).plan(tiles, (2, 2), None, None, belief=probs_only).cells == \
        proto.for_episode(5).plan(tiles, (2, 2), None, None, belief=probs_only).cells


def test_drawn_samples_follow_the_probabilities_with_one_goal_each():
    r = np.random.default_rng(0)
    probs = r.dirichlet([2, 1, 0.5, 0.3, 0.1], size=(4, 6)).transpose(2, 0, 1)
    probs[:, 0, 0] = [0, 1, 0, 0, 0]   # a known wall stays a wall
    draws = draw_samples(probs, 20000, np.random.default_rng(1))
    assert ((draws == GOAL).reshape(len(draws), -1).sum(axis=1) == 1).all()
    assert (draws[:, 0, 0] == WALL).all()
    goal_freq = (draws == GOAL).mean(axis=0)
    np.testing.assert_allclose(goal_freq, probs[GOAL] / probs[GOAL].sum(), atol=0.01)
    non_goal = draws != GOAL
    wall_freq = ((draws == WALL) & non_goal).sum(0) / non_goal.sum(0)
    expect = probs[WALL] / (1 - probs[GOAL])
    np.testing.assert_allclose(wall_freq, expect, atol=0.025)


# -- all three -----------------------------------------------------------------------------

@pytest.mark.parametrize("cls", PLANNERS, ids=IDS)
@pytest.mark.parametrize("source", ["probs", "samples", "both", "tiles-only"])
def test_paths_on_generated_worlds_are_valid_and_deterministic(worlds, cls, source):
    r = np.random.default_rng(0)
    for w in worlds[::25]:
        memory = np.where(r.random(w.tiles.shape) < 0.5, w.tiles, UNKNOWN)
        memory[w.start] = EMPTY
        memory[w.goal] = UNKNOWN
        probs = known(memory)
        unknown = memory == UNKNOWN
        probs[:, unknown] = np.array([0.55, 0.3, 0.1, 0.05, 0.0])[:, None]
        samples = draw_samples(probs, 8, np.random.default_rng(1))
        tiles = np.where(unknown, EMPTY, memory)
        tiles[w.goal] = GOAL
        belief = MapHypothesis(tiles=tiles, probs=None if source in ("samples", "tiles-only") else probs,
                               samples=samples if source in ("samples", "both") else None)
        a = cls().for_episode(3) if hasattr(cls, "for_episode") else cls()
        b = cls().for_episode(3) if hasattr(cls, "for_episode") else cls()
        pa = a.plan(tiles, w.start, w.goal, None, belief=belief)
        pb = b.plan(tiles, w.start, w.goal, None, belief=belief)
        assert pa is not None and pa.cells == pb.cells
        harness_valid(pa, tiles, w.start)
        assert len(pa.cells) >= 2


@pytest.mark.parametrize("cls", PLANNERS, ids=IDS)
def test_a_misshapen_belief_is_a_clear_error(cls):
    tiles = np.zeros((4, 4), dtype=np.int64)
    tiles[3, 3] = GOAL
    with pytest.raises(ValueError, match=r"belief.probs has shape \(5, 3, 3\); expected \(5, 4, 4\)"):
        cls().plan(tiles, (0, 0), (3, 3), None, belief=MapHypothesis(tiles=tiles, probs=np.zeros((5, 3, 3))))


@pytest.mark.parametrize("cls", PLANNERS, ids=IDS)
def test_from_context_reads_the_belief_section(cls):
    from prism_plan.runs.config import load_config
    from prism_plan.contracts.interfaces import PluginContext
    cfg = load_config("paper", overrides={"belief": {"commit_ratio": 0.25, "hindsight_samples": 7}})
    planner = cls.from_context(PluginContext(cfg))
    assert planner.config == BeliefConfig(commit_ratio=0.25, hindsight_samples=7)
    assert planner.uses_belief is True


# -- existing conditions are untouched ------------------------------------------------------

#: Digests of 12 episodes (levels 0, 0.5, 1 x 4) per condition: success, steps, planned/fallback
#: steps, planner calls, resamples adopted, termination and the full path of every episode.
#: memory and centre-prior: recorded on main at 5357e60, before belief planners existed.  gan:
#: re-recorded at 853bab6, after the batch merge deliberately changed the GAN's noise stream
#: (5357e60 gave d44e9de8bc289d9a: the same 12 paths, planner calls differing in 3 episodes).
GOLDEN = {"memory": "5c6dec08934ad23d", "centre-prior": "5710b4a0d63d7ebd", "gan": "98622ecc843f73f7"}


@pytest.mark.parametrize("model", list(GOLDEN))
def test_existing_conditions_rows_are_unchanged(model):
    from prism_plan.runs.config import Config
    from prism_plan.episodes.navigation import run_episode
    from prism_plan.core.seeds import agent_seed, rng, world_seed
    from worldmodels.centre_prior import CentrePriorWorldModel
    from worldmodels.memory_only import MemoryOnlyWorldModel
    if model == "gan":
        from worldmodels.gan.checkpoints import SHIPPED_DIR, generator_path
        from worldmodels.gan.model import GANWorldModel
        wm = GANWorldModel.load(generator_path(SHIPPED_DIR, 1), Config())
    else:
        wm = {"memory": MemoryOnlyWorldModel, "centre-prior": CentrePriorWorldModel}[model]()
    rows = []
    for level in (0.0, 0.5, 1.0):
        for ep in range(4):
            world = generate_world(10, level, rng(world_seed(0, level, ep)))
            r = run_episode(world, wm, AStarPlanner(), agent_seed(0, model + "+astar", 0, level, ep))
            rows.append([r.success, r.steps, r.planned_steps, r.fallback_steps, r.planner_calls,
                         r.resamples_adopted, r.terminated, [list(c) for c in r.path]])
    assert hashlib.sha256(json.dumps(rows).encode()).hexdigest()[:16] == GOLDEN[model]


# -- through the navigation loop ----------------------------------------------------------

class IndependentCellBelief:
    """A test world model with a real belief: every unseen cell independently follows the
    generator's rough class frequencies, the unseen goal is uniform over unseen cells;
    ``samples`` > 0 also draws that many complete maps from the step's rng."""

    name = "independent-cells"
    stochastic = False

    def __init__(self, samples: int = 0) -> None:
        self.samples = samples

    def predict(self, view, rng):
        memory = view.memory
        unknown = memory == UNKNOWN
        probs = known(memory)
        if (memory == GOAL).any() or not unknown.any():
            p_goal = 0.0
        else:
            p_goal = 1.0 / unknown.sum()
        probs[:, unknown] = (np.array([0.3, 0.6, 0.1, 0.0, 0.0]) * (1 - p_goal))[:, None]
        probs[GOAL, unknown] = p_goal
        tiles = np.where(unknown, WALL, memory)
        if p_goal:
            tiles[np.unravel_index(int(np.argmax(probs[GOAL])), memory.shape)] = GOAL
        samples = draw_samples(probs, self.samples, rng) if self.samples else None
        return MapHypothesis(tiles=tiles, probs=probs, samples=samples)


def _episodes(worlds, model, planner, n=15):
    from prism_plan.episodes.navigation import run_episode
    return [run_episode(w, model, planner, seed=i) for i, w in enumerate(worlds[::len(worlds) // n][:n])]


@pytest.mark.parametrize("cls", PLANNERS, ids=IDS)
@pytest.mark.parametrize("samples", [0, 16], ids=["probs", "probs-and-samples"])
def test_belief_planners_navigate_through_run_episode(worlds, cls, samples):
    results = _episodes(worlds, IndependentCellBelief(samples), cls())
    again = _episodes(worlds, IndependentCellBelief(samples), cls())
    assert [r.path for r in results] == [r.path for r in again]
    assert sum(r.planner_failures for r in results) == 0, [r.failure_reasons for r in results]
    assert np.mean([r.success for r in results]) >= 0.9
    for r in results:
        assert r.planned_steps > 0 and all(abs(a[0] - b[0]) + abs(a[1] - b[1]) <= 1
                                           for a, b in zip(r.path, r.path[1:]))


@pytest.mark.parametrize("cls", PLANNERS, ids=IDS)
@pytest.mark.parametrize("draws", [0, 8], ids=["gan-probs", "gan-repeated-draws"])
def test_belief_planners_run_on_the_gan(worlds, cls, draws):
    from prism_plan.runs.config import load_config
    from worldmodels.gan.checkpoints import SHIPPED_DIR, generator_path
    from worldmodels.gan.model import GANWorldModel
    config = load_config("paper", overrides={"gan": {"belief_samples": draws}})
    gan = GANWorldModel.load(generator_path(SHIPPED_DIR, 1), config)
    results = _episodes(worlds, gan, cls(), n=8)
    assert sum(r.planner_failures for r in results) == 0, [r.failure_reasons for r in results]
    assert sum(r.planned_steps for r in results) > 0 and np.mean([r.success for r in results]) >= 0.75


@pytest.mark.parametrize("cls", PLANNERS, ids=IDS)
def test_lockstep_engine_gives_the_sequential_rows(worlds, cls):
    # Per-episode state (goal-commit's guess, hindsight's draws) must not leak between episodes.
    from prism_plan.episodes.navigation import run_episode, run_episodes
    chosen = worlds[5::40]
    model, planner = IndependentCellBelief(0), cls(BeliefConfig(hindsight_samples=8))  # hindsight draws
    together = run_episodes(chosen, model, planner, list(range(len(chosen))))
    alone = [run_episode(w, model, planner, seed=i) for i, w in enumerate(chosen)]
    assert [r.path for r in together] == [r.path for r in alone]


@pytest.mark.parametrize("cls", PLANNERS, ids=IDS)
def test_belief_planners_run_on_the_posterior(worlds, cls):
    from prism_plan.runs.config import load_config
    from prism_plan.contracts.interfaces import PluginContext
    from worldmodels.posterior.model import PosteriorWorldModel
    posterior = PosteriorWorldModel.from_context(PluginContext(load_config("smoke")))
    results = _episodes(worlds, posterior, cls(), n=5)
    assert sum(r.planner_failures for r in results) == 0, [r.failure_reasons for r in results]
    assert all(r.success for r in results) and all(r.fallback_steps == 0 for r in results)
