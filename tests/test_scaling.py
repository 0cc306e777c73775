"""Larger generated worlds: the size-scaled step cap, the paper's 10x10 rows unchanged, episodes at
32x32 for every planner and size-agnostic world model, the refusal of plug-ins tied to a grid size,
and the scaling study's command and page."""

from __future__ import annotations

import hashlib
import itertools
import json

import numpy as np
import pytest
from click.testing import CliRunner

from prism_plan.runs.capabilities import runnable
from prism_plan.cli import main
from prism_plan.runs.config import ConfigError, load_config
from prism_plan.errors import UserError
from prism_plan.contracts.gridsize import supports
from prism_plan.runs.harness import WorkUnit, build, build_conditions, planner_condition, run_unit
from prism_plan.episodes.navigation import run_episode
from prism_plan.runs.scaling import condition_metrics
from prism_plan.core.settings import NavigationConfig, auto_step_cap
from prism_plan.core.tiles import EMPTY, GOAL, WALL
from prism_plan.core.worlds import World, protocol_world

# -- the step cap ----------------------------------------------------------------------------


@pytest.mark.parametrize("size,cap", [(10, 100), (16, 256), (32, 1024), (64, 4096), (7, 49)],
                         ids=lambda v: str(v))
def test_auto_cap_is_one_step_per_cell_and_the_papers_100_at_10(size, cap):
    assert auto_step_cap(size, size) == cap
    config = load_config(overrides={"world": {"size": size}, "navigation": {"max_steps": 0}})
    assert config.navigation.max_steps == cap  # resolved once: run folders store the number


def test_an_explicit_cap_is_kept_at_any_size_and_a_negative_one_refused():
    assert load_config(overrides={"world": {"size": 32}, "navigation": {"max_steps": 100}}).navigation.max_steps == 100
    assert load_config().navigation.max_steps == 100  # the default stays the paper's
    with pytest.raises(ConfigError, match="navigation.max_steps"):
        load_config(overrides={"navigation": {"max_steps": -1}})


def _unreachable_goal_world(size: int) -> World:
    tiles = np.full((size, size), EMPTY, dtype=np.int64)
    tiles[size - 1, size - 1] = GOAL
    tiles[size - 2, size - 1] = tiles[size - 1, size - 2] = tiles[size - 2, size - 2] = WALL
    return World(tiles=tiles, start=(0, 0), goal=(size - 1, size - 1))


@pytest.mark.parametrize("size", [10, 20], ids=["10x10", "20x20"])
def test_an_episode_with_the_auto_cap_stops_after_one_step_per_cell(size):
    from planners.astar import AStarPlanner
    from worldmodels.memory_only import MemoryOnlyWorldModel

    result = run_episode(_unreachable_goal_world(size), MemoryOnlyWorldModel(), AStarPlanner(), 0,
                         navigation=NavigationConfig(max_steps=0))
    assert not result.success and result.terminated == "step-cap"
    assert result.steps == size * size


#: run_unit rows (timings dropped) of memory+astar and centre-prior+dstar-lite, levels 0 and 1,
#: episodes 0-5, computed with main's code before the step-cap change (PYTHONPATH=/work/main);
#: ``path_length``, a column added later (its own tests check it), is left out.
GOLDEN_10X10 = "36f00a254d5ac42f8c2bfb4f60ff46b040b5404aed9a02aab6715a95e8d5af50"


@pytest.mark.parametrize("overrides", [None, {"navigation": {"max_steps": 0}}], ids=["default", "auto-cap"])
def test_the_papers_10x10_rows_are_byte_identical(overrides):
    config = load_config(overrides=overrides)
    rows = []
    for parts in (("memory", "astar"), ("centre-prior", "dstar-lite")):
        for level in (0.0, 1.0):
            for r in run_unit(WorkUnit(planner_condition(*parts), 0, level, tuple(range(6))), config):
                rows.append({k: v for k, v in sorted(r.items())
                             if k not in ("plan_time_s", "model_time_s", "wall_time_s", "path_length")})
    assert hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest() == GOLDEN_10X10


# -- 32x32 episodes ----------------------------------------------------------------------------

@pytest.mark.parametrize("planner", ["astar", "dstar-lite", "ompl-rrtconnect"])
@pytest.mark.parametrize("world_model", ["memory", "centre-prior", "unet"])
def test_an_episode_at_32x32_completes_with_legal_moves(world_model, planner):
    config = load_config(overrides={"world": {"size": 32}, "navigation": {"max_steps": 0}})
    world = protocol_world(0.5, 3, 0, config.world)
    assert world.tiles.shape == (32, 32)
    result = run_episode(world, build("worldmodel", world_model, config, 0), build("planner", planner, config, 0),
                         11, navigation=config.navigation, sensors=config.sensors, costs=config.costs)
    path = result.path
    assert path[0] == world.start and len(path) == result.steps + 1
    assert result.bumps == 0 and result.planner_failures == 0
    for a, b in itertools.pairwise(path):
        assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1, (a, b)
        assert 0 <= b[0] < 32 and 0 <= b[1] < 32 and world.tiles[b] != WALL
    assert result.planned_steps > 0  # the planner really steered at this size
    assert result.success == (path[-1] == world.goal)
    assert result.success or (result.terminated == "step-cap" and result.steps == 1024)


# -- plug-ins tied to a grid size -----------------------------------------------------------------

@pytest.mark.parametrize("kind,name", [("worldmodel", "gan"), ("worldmodel", "no-memory"),
                                       ("policy", "dqn-memory"), ("policy", "dqn-no-memory")])
def test_checkpoint_bound_plugins_support_only_their_checkpoints_size(kind, name):
    config = load_config()
    assert supports(kind, name, config, 10, 10)
    assert not supports(kind, name, config, 16, 16)
    assert not supports(kind, name, config, 10, 12)


@pytest.mark.parametrize("kind,name", [("worldmodel", "memory"), ("worldmodel", "unet"),
                                       ("worldmodel", "centre-prior"), ("planner", "dstar-lite")])
def test_size_agnostic_plugins_run_everywhere(kind, name):
    assert supports(kind, name, load_config(), 64, 64)


def test_default_selections_tied_to_10x10_are_skipped_with_one_warning():
    config = load_config(overrides={"world": {"size": 16}})
    conditions = build_conditions(["memory", "gan"], ["astar"], ["dqn-memory"])
    warnings: list[str] = []
    kept = runnable(conditions, config, {}, warnings.append)
    assert [c.id for c in kept] == ["memory+astar"]
    assert len(warnings) == 2 and "'gan'" in warnings[0] and "'dqn-memory'" in warnings[1]
    assert all("16x16" in w and w.startswith("warning: skipping") for w in warnings)
    assert runnable(conditions, load_config(), {}, warnings.append) == conditions  # 10x10: all run
    assert len(warnings) == 2


def test_a_named_policy_on_a_refused_world_model_is_refused():
    config = load_config(overrides={"world": {"size": 16}})
    with pytest.raises(UserError, match=r"policy 'dqn-gan' \(it reads the world model 'gan' does not run on 16x16"):
        runnable(build_conditions([], [], ["dqn-gan"]), config, {"policy": ["dqn-gan"]}, print)


def test_compare_refuses_named_plugins_tied_to_10x10_in_one_line(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[world]\nsize = 16\n")
    result = CliRunner().invoke(main, ["compare", "--world-models", "gan,memory", "--planners", "astar",
                                       "--policies", "dqn-memory", "--config", str(cfg), "--out",
                                       str(tmp_path / "run")])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.startswith("Error")]
    assert len(lines) == 1
    assert "world model 'gan' does not run on 16x16 grids" in lines[0] and "policy 'dqn-memory'" in lines[0]
    assert "Traceback" not in result.output and not (tmp_path / "run").exists()


# -- the study ---------------------------------------------------------------------------------

def test_condition_metrics_divide_summed_times_by_summed_steps():
    rows = [{"success": True, "steps": 10, "steps_all": 10, "planner_calls": 5, "fallback_steps": 5,
             "plan_time_s": 0.01, "model_time_s": 0.02, "wall_time_s": 0.05},
            {"success": False, "steps": 30, "steps_all": 100, "planner_calls": 0, "fallback_steps": 30,
             "plan_time_s": 0.0, "model_time_s": 0.02, "wall_time_s": 0.1}]
    m = condition_metrics(rows)
    assert m["success"] == 50.0 and m["success_se"] == pytest.approx(50.0)
    assert m["steps_all"] == 55.0 and m["steps_solved"] == 10.0
    assert m["plan_ms_per_step"] == pytest.approx(0.25) and m["plan_ms_per_call"] == pytest.approx(2.0)
    assert m["model_ms_per_step"] == pytest.approx(1.0) and m["wall_ms_per_step"] == pytest.approx(3.75)
    assert m["fallback_share"] == pytest.approx(35 / 40)


def _scaling(out, sizes):
    return CliRunner().invoke(main, ["scaling", "--sizes", sizes, "--episodes", "1", "--world-models", "memory",
                                     "--planners", "astar", "--no-size-reports", "--workers", "1", "--out", str(out)])


def test_the_scaling_section_appears_only_with_several_sizes(tmp_path):
    one = _scaling(tmp_path / "one", "6")
    assert one.exit_code == 0, one.output
    page = (tmp_path / "one" / "index.html").read_text()
    assert 'id="one-size"' in page and 'id="scaling"' not in page
    assert not (tmp_path / "one" / "figures" / "scaling.png").exists()

    two = _scaling(tmp_path / "two", "8,6")
    assert two.exit_code == 0, two.output
    page = (tmp_path / "two" / "index.html").read_text()
    assert 'id="scaling"' in page and 'id="one-size"' not in page
    assert (tmp_path / "two" / "figures" / "scaling.png").stat().st_size > 10_000
    data = json.loads((tmp_path / "two" / "scaling.json").read_text())
    assert data["sizes"] == [6, 8] and {str(k): v for k, v in data["caps"].items()} == {"6": 36, "8": 64}
    assert [(r["size"], r["condition"], r["episodes"]) for r in data["rows"]] == [(6, "memory+astar", 5),
                                                                                 (8, "memory+astar", 5)]
    assert page.count("<code class=\"cid\">memory+astar</code>") == 2  # one table row per size

    again = _scaling(tmp_path / "two", "6,8")  # the same study again: resumes, runs nothing
    assert again.exit_code == 0 and again.output.count("is complete") == 2


@pytest.mark.parametrize("args,needle", [(["--sizes", "10,x"], "--sizes"), (["--sizes", "2"], "from 3 to 256"),
                                         (["--sizes", "16", "--world-models", "gan"], "world model 'gan'")],
                         ids=["not-a-number", "too-small", "gan-at-16"])
def test_scaling_refuses_bad_input_in_one_line(tmp_path, args, needle):
    result = CliRunner().invoke(main, ["scaling", *args, "--out", str(tmp_path / "s")])
    assert result.exit_code == 2 and needle in result.output and "Traceback" not in result.output
    assert not (tmp_path / "s").exists()


def test_eval_worldmodel_refuses_a_world_model_tied_to_10x10(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[world]\nsize = 16\n")
    result = CliRunner().invoke(main, ["eval-worldmodel", "--world-models", "unet,gan", "--worlds", "5",
                                       "--config", str(cfg), "--out", str(tmp_path / "ev")])
    assert result.exit_code == 2 and "world model 'gan' does not run on 16x16 grids" in result.output
    assert "'unet'" not in result.output and "Traceback" not in result.output
