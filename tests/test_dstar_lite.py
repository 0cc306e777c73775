"""D* Lite: at every step of hundreds of partially known episodes its path cost equals A*'s on the
same overlaid map (4- and 8-connected), it really repairs instead of replanning, it starts over when
the episode changes under it, and it runs in the real navigation loop."""

from __future__ import annotations

import numpy as np
import pytest

from planners.astar import AStarPlanner
from planners.dstar_lite import DStarLitePlanner
from prism_plan.contracts import registry
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.paths import validate_path
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL
from prism_plan.core.worlds import World, generate_world


def _episode(world, connectivity: int, radius: int, rng: np.random.Generator, flips: int = 0,
             hinted: bool = False):
    """Walk D* Lite's path with the goal known and a square window revealed per step.

    ``flips`` random unknown cells per step are shown as walls for that step only (as a
    world model's changing hypothesis would), so costs rise and fall between calls.
    ``hinted``: D* Lite is told the window as its change hint (``changed=``; only
    without flips, where the window is all that changes).
    Yields (step, D* Lite path, A* path, map) at every step.
    """
    assert not (hinted and flips)
    memory = np.full(world.tiles.shape, UNKNOWN, dtype=np.int64)
    memory[world.goal] = GOAL
    dstar = DStarLitePlanner(connectivity).for_episode(0)
    astar = AStarPlanner(connectivity)
    pos = world.start
    for step in range(4 * world.tiles.size):
        r, c = pos
        window = (slice(max(0, r - radius), r + radius + 1), slice(max(0, c - radius), c + radius + 1))
        memory[window] = world.tiles[window]
        tiles = memory.copy()
        if flips:
            unknown = np.argwhere(tiles == UNKNOWN)
            for cell in unknown[rng.permutation(len(unknown))[:flips]]:
                tiles[tuple(cell)] = WALL
        hint = {"changed": (window[0].start, window[0].stop, window[1].start, window[1].stop)} if hinted else {}
        pd, pa = dstar.plan(tiles, pos, world.goal, **hint), astar.plan(tiles, pos, world.goal)
        yield step, pd, pa, tiles
        if pd is None:
            return
        pos = pd.cells[1] if len(pd.cells) > 1 else pos
        if pos == world.goal:
            return


@pytest.mark.parametrize("connectivity", [4, 8], ids=["4-connected", "8-connected"])
@pytest.mark.parametrize(("flips", "hinted"), [(0, False), (0, True), (3, False)],
                         ids=["reveal-only", "reveal-only-hinted", "changing-hypothesis"])
def test_cost_equals_astar_at_every_step(connectivity: int, flips: int, hinted: bool) -> None:
    rng = np.random.default_rng(connectivity * 10 + flips)
    steps = repaired = 0
    for _ in range(100):
        world = generate_world(int(rng.choice([10, 16, 24])), float(rng.choice([0.5, 1.0])), rng)
        for step, pd, pa, tiles in _episode(world, connectivity, radius=2, rng=rng, flips=flips, hinted=hinted):
            steps += 1
            assert (pd is None) == (pa is None), step
            if pd is None:
                continue
            assert pd.cost == pytest.approx(pa.cost, rel=1e-9, abs=1e-9), step
            checked = validate_path(pd, tiles, pd.cells[0], pd.cells[-1], connectivity=connectivity)
            assert checked.cost == pytest.approx(pd.cost, rel=1e-12)
            repaired += step > 0 and not pd.info["rebuilt"] and pd.info["changed_cells"] > 0
    assert steps > 800
    assert repaired > steps // 2  # most steps are repairs, not fresh searches



def _open_world(rng: np.random.Generator) -> World:
    """A mostly open map (12% walls, 3% slippery, 12 to 40 a side), start and goal anywhere."""
    side = int(rng.integers(12, 41))
    tiles = rng.choice([EMPTY, WALL, SLIPPERY], size=(side, side), p=[0.85, 0.12, 0.03]).astype(np.int64)
    start, goal = (tuple(int(x) for x in rng.integers(0, side, 2)) for _ in range(2))
    tiles[start], tiles[goal] = EMPTY, GOAL
    return World(tiles, start, goal, 1.0)


@pytest.mark.parametrize("flips", [0, 12], ids=["reveal-only", "changing-hypothesis"])
def test_cost_equals_astar_on_open_4_connected_maps_where_paths_tie(flips: int) -> None:
    """On open 4-connected maps every cell of the start-goal box lies on some shortest path, so most
    keys tie: the ordering of ties must not let the search stop on a stale g (a toward-the-start
    second key component in every call, tried for issue 14, fails here and in the test above)."""
    rng = np.random.default_rng(7 + flips)
    steps = 0
    for _ in range(150):
        world = _open_world(rng)
        if world.start == world.goal:
            continue
        for step, pd, pa, tiles in _episode(world, 4, radius=2, rng=rng, flips=flips):
            steps += 1
            assert (pd is None) == (pa is None), step
            if pd is None:
                continue
            assert pd.cost == pytest.approx(pa.cost, rel=1e-9, abs=1e-9), step
            validate_path(pd, tiles, pd.cells[0], pd.cells[-1], connectivity=4)
    assert steps > 2000

def test_repairs_expand_fewer_nodes_than_searching_again() -> None:
    rng = np.random.default_rng(5)
    world = generate_world(48, 1.0, rng)
    incremental = fresh = 0
    for step, pd, _, tiles in _episode(world, 8, radius=2, rng=rng):
        if step and pd is not None:
            incremental += pd.info["expansions"]
            fresh += DStarLitePlanner(8).plan(tiles, pd.cells[0], pd.cells[-1]).info["expansions"]
    assert fresh > 3 * incremental


def test_for_episode_gives_a_fresh_planner_and_it_starts_over_on_surprises() -> None:
    tiles = np.zeros((12, 12), dtype=np.int64)
    planner = DStarLitePlanner(8)
    assert planner.plan(tiles, (0, 0), (11, 11)).info["rebuilt"]
    assert not planner.plan(tiles, (1, 1), (11, 11)).info["rebuilt"]  # one move: repair
    fresh = planner.for_episode(7)
    assert fresh is not planner and fresh.connectivity == 8 and fresh._state is None
    assert planner.plan(tiles, (5, 5), (11, 11)).info["rebuilt"]  # the start jumped
    assert planner.plan(tiles, (5, 5), (0, 11)).info["rebuilt"]  # a new goal
    assert planner.plan(np.zeros((13, 12), dtype=np.int64), (5, 5), (0, 11)).info["rebuilt"]  # new shape


def test_walled_off_goal_then_reopened() -> None:
    tiles = np.zeros((8, 8), dtype=np.int64)
    planner, astar = DStarLitePlanner(), AStarPlanner()
    assert planner.plan(tiles, (0, 0), (0, 7)).cost == 7.0
    tiles[:, 4] = WALL
    assert planner.plan(tiles, (0, 1), (0, 7)) is None
    tiles[6, 4] = 0
    path = planner.plan(tiles, (0, 1), (0, 7))
    assert path.cost == astar.plan(tiles, (0, 1), (0, 7)).cost == 18.0


@pytest.mark.parametrize("code", [7, -2], ids=["code-7", "code-minus-2"])
def test_bad_tile_codes(code: int) -> None:
    tiles = np.zeros((30, 30), dtype=np.int64)
    tiles[3, 3] = code
    with pytest.raises(ValueError, match="tiles must hold codes"):
        DStarLitePlanner().plan(tiles, (0, 0), (29, 29))


class _KnownGoal:
    """Memory with the goal written in: the goal is known, the map is not (D* Lite's setting)."""

    def __init__(self, goal) -> None:
        self.goal = goal

    def predict(self, view, rng) -> MapHypothesis:
        tiles = view.memory.copy()
        tiles[self.goal] = GOAL
        return MapHypothesis(tiles=tiles)


def test_runs_in_the_navigation_loop_from_the_registry() -> None:
    cls = registry.load("planner", "dstar-lite")
    cls().warm_up()  # as from_context does: compiling inside a timed call would count as over budget
    rng = np.random.default_rng(3)
    for seed in range(10):
        world = generate_world(16, 1.0, rng)
        planner = cls().for_episode(seed)
        result = run_episode(world, _KnownGoal(world.goal), planner, seed)
        assert result.success and result.planner_failures == 0
        assert result.planned_steps == result.steps and result.fallback_steps == 0


def test_a_rebuild_after_many_changed_cells_plans_from_scratch() -> None:
    """More than a quarter of the cells changing (a GAN's new draw) rebuilds the search; it once
    repaired from the new state's unfilled change list and crashed the process."""
    from planners.astar import AStarPlanner

    rng = np.random.default_rng(7)
    planner = registry.load("planner", "dstar-lite")().for_episode(0)
    tiles = np.zeros((10, 10), dtype=np.int64)
    start, goal = (0, 0), (9, 9)
    for step in range(30):
        tiles = np.where(rng.random((10, 10)) < 0.3, 1, 0)  # every call: a new map, most cells changed
        tiles[start] = tiles[goal] = 0
        got = planner.plan(tiles, start, goal)
        want = AStarPlanner().plan(tiles, start, goal)
        assert (got is None) == (want is None)
        if got is not None:
            assert got.cost == pytest.approx(want.cost) and not got.info.get("recovered")
            assert got.info["rebuilt"] or step == 0


def test_kept_arrays_that_do_not_fit_the_map_restart_the_search_instead_of_crashing() -> None:
    """The full-map diff runs without per-access bounds checks; it checks the kept arrays' sizes
    once, and a misfit restarts the search from scratch (recorded as ``recovered``)."""
    from planners.astar import AStarPlanner

    tiles = np.zeros((12, 12), dtype=np.int64)
    tiles[3:9, 6] = 1
    planner = registry.load("planner", "dstar-lite")().for_episode(0)
    assert not planner.plan(tiles, (0, 0), (11, 11)).info.get("recovered")
    planner._state["tiles"] = planner._state["tiles"][:-1]  # a defect of the kept state
    tiles[5, 2] = 1
    got = planner.plan(tiles, (0, 1), (11, 11))
    assert got.info["recovered"] and got.cost == pytest.approx(AStarPlanner().plan(tiles, (0, 1), (11, 11)).cost)
