"""Change hints (``accepts_changes``): the harness's block is a true superset of what changed since the
planner's previous call, over many real episodes (both engines, world models whose hypothesis follows
the evidence, moves anywhere, or is overlaid on the current view only), and D* Lite given the hints
still plans A*'s path costs at every step, 4- and 8-connected."""

from __future__ import annotations

import numpy as np
import pytest

from planners.astar import AStarPlanner
from planners.dstar_lite import DStarLitePlanner
from prism_plan.core.changes import ChangeTracker, sensed_block
from prism_plan.contracts.interfaces import MapHypothesis
from prism_plan.episodes.navigation import run_episode, run_episodes
from prism_plan.core.sensing import SensorConfig, visible_cells
from prism_plan.core.settings import NavigationConfig
from prism_plan.core.tiles import EMPTY, GOAL, UNKNOWN, WALL
from prism_plan.core.worlds import generate_world
from worldmodels.memory_only import MemoryOnlyWorldModel


class _Checker:
    """A planner that checks every hint against the map of its previous call (A*'s path as its answer).

    Raises on every ``fail_every``-th call (a broken call: the next hint must be None).  What it finds
    goes into ``log["wrong"]`` (an assert here would be caught by the harness as a planner failure).
    """

    accepts_changes = True
    connectivities = (4, 8)

    def __init__(self, log: dict, connectivity: int = 4, fail_every: int = 0) -> None:
        self.log, self.connectivity, self.fail_every = log, connectivity, fail_every
        self.previous: np.ndarray | None = None
        self.failed = False
        self.calls = 0

    def for_episode(self, seed: int) -> _Checker:
        return _Checker(self.log, self.connectivity, self.fail_every)

    def plan(self, tiles, start, goal, costs=None, changed=None):
        self.calls += 1
        if changed is None:
            self.log["none"] += 1
        elif self.previous is None or self.failed:
            self.log["wrong"].append(f"a hint {changed} after a failed or without a previous call")
        else:
            r0, r1, c0, c1 = changed
            outside = self.previous != tiles
            outside[r0:r1, c0:c1] = False
            if outside.any():
                self.log["wrong"].append(f"cells changed outside the hint {changed}: {np.argwhere(outside)[:3]}")
            self.log["hinted"] += 1
            self.log["area"] = max(self.log["area"], (r1 - r0) * (c1 - c0))
        self.previous = np.array(tiles)
        self.failed = bool(self.fail_every) and self.calls % self.fail_every == 0
        if self.failed:
            raise RuntimeError("a broken call")
        return AStarPlanner(self.connectivity).plan(tiles, start, goal, costs) if goal is not None else None


class _Drifting:
    """A hypothesis that changes anywhere every step (fresh random walls), no hook: hints must be None."""

    name = "drifting"

    def predict(self, view, rng):
        tiles = np.where(rng.random(view.memory.shape) < 0.1, WALL, EMPTY)
        tiles[view.memory.shape[0] - 1, view.memory.shape[1] - 1] = GOAL
        return MapHypothesis(tiles=tiles)


class _Blank:
    """An all-unknown hypothesis, overlaid on the current view only (the no-memory evidence), hook declared:
    the map's changes lie in the previous and the current view."""

    name = "blank"
    overlay_source = "observation"
    hypothesis_follows_evidence = True

    def predict(self, view, rng):
        return MapHypothesis(tiles=np.full(view.memory.shape, UNKNOWN))


class _LyingStochastic(_Drifting):
    """Declares the hook but is stochastic (its backtrack resamples are new draws): hints must be None."""

    stochastic = True
    hypothesis_follows_evidence = True


class _KnownGoal(MemoryOnlyWorldModel):
    """Memory with the goal written in (D* Lite's setting: planned from the first step); its hypothesis
    still changes only where the memory does."""

    def __init__(self, goals: dict) -> None:
        self.goals = goals

    def predict(self, view, rng):
        tiles = view.memory.copy()
        tiles[self.goals[view.memory.shape, view.visits[0]]] = GOAL
        return MapHypothesis(tiles=tiles)


#: world model (built from the goals by start cell), whether the harness may hint
CASES = {
    "memory": (lambda goals: MemoryOnlyWorldModel(), True),
    "memory-known-goal": (_KnownGoal, True),
    "memory-known-goal-noisy-sensor": (_KnownGoal, True),
    "no-memory-evidence": (lambda goals: _Blank(), True),
    "drifting-hypothesis": (lambda goals: _Drifting(), False),
    "stochastic-with-hook": (lambda goals: _LyingStochastic(), False),
}


@pytest.mark.parametrize("connectivity", [4, 8], ids=["4-connected", "8-connected"])
@pytest.mark.parametrize("engine", ["lockstep", "sequential"])
@pytest.mark.parametrize("case", list(CASES))
def test_hints_are_supersets_of_the_changes(case: str, engine: str, connectivity: int) -> None:
    make_model, hinted = CASES[case]
    rng = np.random.default_rng(len(case) * 7 + connectivity)
    worlds = [generate_world(int(rng.choice([12, 16])), float(rng.choice([0.5, 1.0])), rng) for _ in range(40)]
    goals = {(w.tiles.shape, w.start): w.goal for w in worlds}
    sensors = SensorConfig(noise_sd=0.4) if "noisy" in case else SensorConfig(radius=float(rng.choice([1.5, 2.0])))
    log = {"none": 0, "hinted": 0, "area": 0, "wrong": []}
    planner = _Checker(log, connectivity, fail_every=5)
    kwargs = {"navigation": NavigationConfig(max_steps=60), "sensors": sensors, "connectivity": connectivity}
    seeds = list(range(len(worlds)))
    if engine == "lockstep":
        run_episodes(worlds, make_model(goals), planner, seeds, **kwargs)
    else:
        for world, seed in zip(worlds, seeds):
            run_episode(world, make_model(goals), planner, seed, **kwargs)
    assert not log["wrong"], log["wrong"][:3]
    if hinted:
        # None on first calls and after failures (every fifth call), a hint on the others
        assert log["hinted"] > (log["none"] if "known-goal" in case else 0) and log["none"] > 0, log
        assert log["area"] < 16 * 16, log  # blocks, not the whole map every time
    else:
        assert log["hinted"] == 0 and log["none"] > 100, log


def test_the_sensed_block_holds_every_visible_cell() -> None:
    rng = np.random.default_rng(0)
    for _ in range(300):
        h, w = (int(x) for x in rng.integers(3, 14, 2))
        tiles = np.where(rng.random((h, w)) < 0.3, WALL, EMPTY)
        pos = (int(rng.integers(h)), int(rng.integers(w)))
        radius = float(rng.choice([1.0, 1.5, 2.0, 2.9, 3.0]))
        r0, r1, c0, c1 = sensed_block(pos, radius, (h, w))
        seen = visible_cells(tiles, pos, radius, line_of_sight=False)
        inside = np.zeros_like(seen)
        inside[r0:r1, c0:c1] = True
        assert not (seen & ~inside).any()
        assert (r1 - r0) * (c1 - c0) <= (2 * int(radius) + 1) ** 2


def test_the_tracker_unions_the_steps_between_calls_and_forgets_after_a_failure() -> None:
    tracker = ChangeTracker((20, 20), 2.0, exact=True, observation_only=False)
    tracker.sensed((5, 5))
    assert tracker.take() is None  # no previous call
    tracker.sensed((5, 6))
    tracker.sensed((9, 6))  # a step without a planner call between
    assert tracker.take() == (3, 12, 4, 9)
    assert tracker.take() == (0, 0, 0, 0)  # nothing sensed since: nothing changed
    tracker.forget()
    tracker.sensed((5, 5))
    assert tracker.take() is None
    view = ChangeTracker((20, 20), 2.0, exact=True, observation_only=True)
    view.sensed((5, 5))
    view.take()
    view.sensed((10, 10))  # the old view is no longer evidence: both views may differ
    assert view.take() == (3, 13, 3, 13)
    assert ChangeTracker((20, 20), 2.0, exact=False, observation_only=False).take() is None


class _CheckedDStar:
    """D* Lite in the real loop, fed the harness's hints; every call compared with A* on the same map."""

    accepts_changes = True
    connectivities = (4, 8)

    def __init__(self, log: dict, connectivity: int) -> None:
        self.log, self.connectivity = log, connectivity
        self.dstar = DStarLitePlanner(connectivity)

    def for_episode(self, seed: int) -> _CheckedDStar:
        return _CheckedDStar(self.log, self.connectivity)

    def plan(self, tiles, start, goal, costs=None, changed=None):
        got = self.dstar.plan(tiles, start, goal, costs, changed=changed)
        want = AStarPlanner(self.connectivity).plan(tiles, start, goal, costs)
        if (got is None) != (want is None) or (got is not None and abs(got.cost - want.cost) > 1e-9 * want.cost):
            self.log["wrong"].append((start, got and got.cost, want and want.cost))  # the harness catches asserts
        if got is not None:
            self.log["repaired"] += changed is not None and not got.info["rebuilt"]
        self.log["calls"] += 1
        return got


@pytest.mark.parametrize("connectivity", [4, 8], ids=["4-connected", "8-connected"])
def test_dstar_lite_with_the_harness_hints_costs_what_astar_costs(connectivity: int) -> None:
    DStarLitePlanner().warm_up()
    rng = np.random.default_rng(connectivity)
    worlds = [generate_world(int(rng.choice([12, 16, 24])), 1.0, rng) for _ in range(60)]
    goals = {(w.tiles.shape, w.start): w.goal for w in worlds}
    log = {"calls": 0, "repaired": 0, "wrong": []}
    results = run_episodes(worlds, _KnownGoal(goals), _CheckedDStar(log, connectivity), list(range(len(worlds))),
                           navigation=NavigationConfig(max_steps=300), connectivity=connectivity)
    assert not log["wrong"], log["wrong"][:3]
    assert sum(r.planner_failures for r in results) == 0
    assert log["calls"] > 300 and log["repaired"] > log["calls"] // 2, log


def test_dstar_lite_clips_a_hint_to_the_map_and_rejects_one_that_is_not_a_block() -> None:
    tiles = np.zeros((10, 10), dtype=np.int64)
    planner = DStarLitePlanner()
    assert planner.plan(tiles, (0, 0), (9, 9)).cost == 18.0
    tiles[1:9, 5] = WALL
    assert planner.plan(tiles, (0, 1), (9, 9), changed=(-3, 40, 4, 6)).info["changed_cells"] == 8
    tiles[1:9, 5] = EMPTY
    tiles[3, 0:4] = WALL  # a hint outside the map names no cell: nothing is compared (a wrong hint)
    assert planner.plan(tiles, (1, 1), (9, 9), changed=(12, 20, 12, 20)).info["changed_cells"] == 0
    assert planner.plan(tiles, (1, 2), (9, 9)).info["changed_cells"] == 12  # None: the whole map
    with pytest.raises(ValueError, match=r"changed must be None or a block \(r0, r1, c0, c1\)"):
        planner.plan(tiles, (1, 1), (9, 9), changed=(1, 2))
