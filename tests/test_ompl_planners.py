"""OMPL planner plug-ins: valid paths, costs vs A*, seeds, path reuse, configuration."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from planners.astar import AStarPlanner
from planners.ompl import KPIECE1, LBKPIECE1, PRM, FMTstar, RRTConnect, RRTstar
from planners.ompl_config import OMPLConfig
from prism_plan.contracts import registry
from prism_plan.runs.config import load_config
from prism_plan.contracts.interfaces import PluginContext, build_plugin
from prism_plan.core.paths import validate_path
from prism_plan.core.tiles import GOAL, WALL
from prism_plan.core.worlds import generate_world

OMPL_NAMES = [n for n in registry.names("planner") if n.startswith("ompl-")]
OPTIMIZING = {"ompl-rrtstar", "ompl-prmstar", "ompl-bitstar", "ompl-fmtstar"}
CONFIG = OMPLConfig(reuse_paths=False)


def _worlds(count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return [generate_world(10, 1.0, rng) for _ in range(count)]


WORLDS = _worlds(30)
OPTIMA = [AStarPlanner().plan(w.tiles, w.start, w.goal).cost for w in WORLDS]


def test_the_eight_planners_of_the_issue_are_registered() -> None:
    assert set(OMPL_NAMES) >= {"ompl-rrtconnect", "ompl-prm", "ompl-rrtstar", "ompl-prmstar",
                               "ompl-bitstar", "ompl-fmtstar", "ompl-kpiece1", "ompl-lbkpiece1"}


@pytest.mark.parametrize("name", OMPL_NAMES)
def test_valid_paths_on_known_worlds_and_costs_at_least_astar(name: str) -> None:
    config = load_config("paper").with_section("ompl", CONFIG)
    planner = build_plugin(registry.load("planner", name), PluginContext(config, 0))
    planner.seed(1)
    valid = 0
    for world, optimum in zip(WORLDS, OPTIMA):
        tiles = world.tiles.copy()
        answer = planner.plan(tiles, world.start, world.goal, config.costs)
        np.testing.assert_array_equal(tiles, world.tiles)  # never writes into its input
        if answer is None:
            continue
        path = validate_path(answer, world.tiles, world.start, world.goal)  # raises if invalid
        assert answer.cost == pytest.approx(path.cost)
        assert path.cost >= optimum - 1e-9
        valid += 1
    assert valid >= 29, f"{name}: {valid}/30 valid paths"


@pytest.mark.parametrize("cls", [RRTConnect, KPIECE1, RRTstar], ids=["rrtconnect", "kpiece1", "rrtstar"])
def test_sampled_motion_checks_that_cut_corners_are_repaired(cls) -> None:
    """OMPL's own coarse motion check cuts corners; the converted paths still never do."""
    # At resolution 0.05 RRT*'s time-bounded runs cut a corner in 0-1 of these 40 queries, depending
    # on the machine's speed; at 0.1 in 3 of them on every run measured.
    planner = cls(replace(CONFIG, motion_check="discrete", motion_resolution=0.1))
    planner.seed(3)
    for world in _worlds(40, seed=5):
        answer = planner.plan(world.tiles, world.start, world.goal)
        if answer is not None:
            validate_path(answer, world.tiles, world.start, world.goal)
    assert planner.stats["repaired"] > 0  # the coarse check really produced corner cuts


def test_corner_cut_only_world_gives_no_path() -> None:
    # Start and goal touch only diagonally: every continuous path cuts the corner.
    tiles = np.array([[0, WALL], [WALL, GOAL]])
    for precheck in (True, False):
        planner = RRTConnect(replace(CONFIG, precheck_reachable=precheck, feasibility_time_s=0.05,
                                     motion_check="discrete"))
        assert planner.plan(tiles, (0, 0), (1, 1)) is None


@pytest.mark.parametrize("cls", [RRTConnect, KPIECE1, LBKPIECE1, FMTstar],
                         ids=["rrtconnect", "kpiece1", "lbkpiece1", "fmtstar"])
def test_one_seed_gives_one_path(cls) -> None:
    # FMT*'s retry after fmt_retry_s depends on the clock: given time, its attempts repeat exactly.
    planner = cls(replace(CONFIG, fmt_retry_s=30.0) if cls is FMTstar else CONFIG)
    runs = []
    for _ in range(2):
        planner.seed(42)
        runs.append([tuple(p.cells) if (p := planner.plan(w.tiles, w.start, w.goal)) else None
                     for w in WORLDS[:8]])
    assert runs[0] == runs[1]


def test_different_seeds_give_different_paths() -> None:
    planner = RRTConnect(CONFIG)
    paths = []
    for seed in (1, 2):
        planner.seed(seed)
        paths.append([tuple(planner.plan(w.tiles, w.start, w.goal).cells) for w in WORLDS[:10]])
    assert paths[0] != paths[1]


def test_path_reuse_returns_the_suffix_without_calling_ompl() -> None:
    planner = RRTConnect(OMPLConfig(reuse_paths=True))
    world = WORLDS[0]
    first = planner.plan(world.tiles, world.start, world.goal)
    second = planner.plan(world.tiles, first.cells[1], world.goal)
    assert second.cells == first.cells[1:]
    assert planner.stats["reused"] == 1 and planner.stats["ompl_calls"] == 1
    validate_path(second, world.tiles, first.cells[1], world.goal)
    changed = world.tiles.copy()
    changed[first.cells[-2]] = 0 if changed[first.cells[-2]] != 0 else 2  # any map change replans
    planner.plan(changed, first.cells[1], world.goal)
    assert planner.stats["ompl_calls"] == 2


def test_reused_path_cost_is_that_of_its_own_map() -> None:
    planner = RRTConnect(OMPLConfig(reuse_paths=True))
    world = next(w for w in WORLDS if (w.tiles == 2).any())  # a world with slippery cells
    first = planner.plan(world.tiles, world.start, world.goal)
    walled = np.zeros((10, 10), dtype=np.int64)
    walled[:, 5] = WALL
    assert planner.plan(walled, (0, 0), (0, 9)) is None  # an intervening query on another map
    again = planner.plan(world.tiles, first.cells[1], world.goal)
    assert again.info.get("reused") is True
    assert again.cost == validate_path(again, world.tiles, first.cells[1], world.goal).cost


def test_unreachable_goal_is_answered_at_once() -> None:
    tiles = np.zeros((10, 10), dtype=np.int64)
    tiles[:, 5] = WALL
    tiles[0, 9] = GOAL
    planner = PRM(OMPLConfig())
    assert planner.plan(tiles, (0, 0), (0, 9)) is None
    assert planner.stats["unreachable"] == 1 and planner.stats["ompl_calls"] == 0


def test_from_context_reads_the_ompl_section() -> None:
    config = load_config("paper", overrides={"ompl": {"optimizing_time_s": 0.004, "fmt_samples": 12}})
    planner = build_plugin(registry.load("planner", "ompl-fmtstar"), PluginContext(config, 0))
    assert planner.config.optimizing_time_s == 0.004 and planner.config.fmt_samples == 12


@pytest.mark.parametrize("bad,match", [({"motion_check": "exact"}, "motion_check"),
                                        ({"optimizing_time_s": 0.0}, "optimizing_time_s"),
                                        ({"fmt_samples": 0}, "fmt_samples")],
                         ids=["motion-check", "budget", "samples"])
def test_bad_ompl_settings_are_rejected(bad: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        load_config("paper", overrides={"ompl": bad})


def test_no_console_output_and_no_leak_report_at_exit() -> None:
    code = ("import numpy as np\n"
            "from prism_plan.core.worlds import generate_world\n"
            "from planners.ompl import RRTstar, PRM\n"
            "w = generate_world(10, 1.0, np.random.default_rng(0))\n"
            "for cls in (RRTstar, PRM):\n"
            "    assert cls().plan(w.tiles, w.start, w.goal) is not None\n")
    done = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "" and done.stderr == ""
