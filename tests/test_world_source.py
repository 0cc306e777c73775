"""[world] source = "movingai": episodes from scenarios, the step cap, refusals, resume and the report."""

from __future__ import annotations

import math
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from prism_plan.runs.config import ConfigError, load_config
from prism_plan.runs.harness import WorkUnit, planner_condition, run_unit
from prism_plan.core import sources as source
from prism_plan.runs import worlds
from prism_plan.runs.worlds import world_source
from prism_plan.core.movingai import read_map
from prism_plan.core.tiles import GOAL, UNKNOWN

DATA = Path(__file__).parent / "data" / "movingai"
TIMING = {"wall_time_s", "plan_time_s", "model_time_s"}


def _config_file(tmp_path: Path, body: str = "", scen: str = "rooms") -> Path:
    cfg = tmp_path / f"{scen}.toml"
    cfg.write_text(f'[world]\nsource = "movingai"\nmap = "{DATA / (scen + ".map")}"\n'
                   f'scenarios = "{DATA / (scen + ".scen")}"\n{body}')
    return cfg


def _scen_lines(path: Path) -> list[tuple[int, tuple[int, int], tuple[int, int], float]]:
    """Independent reading of a .scen: (bucket, start, goal, optimal), (row, col) = (y, x)."""
    out = []
    for line in path.read_text().splitlines()[1:]:
        parts = line.split()
        if len(parts) == 9 and parts[0].isdigit():
            b, _, _, _, sx, sy, gx, gy, opt = parts
            out.append((int(b), (int(sy), int(sx)), (int(gy), int(gx)), float(opt)))
    return out


@pytest.mark.parametrize("levels", [(0.0, 0.25, 0.5, 0.75, 1.0), (0.0, 1.0), (0.5,)], ids=["5-levels", "2", "1"])
def test_episodes_take_start_and_goal_from_the_scenarios_of_their_bucket_range(tmp_path, levels):
    body = f"[protocol]\nrandomness_levels = {list(levels)}\nepisodes_per_level = 200\n"
    config = load_config("paper", _config_file(tmp_path, body))
    scen = _scen_lines(DATA / "rooms.scen")
    buckets = sorted({b for b, *_ in scen})
    true_map = read_map(DATA / "rooms.map")
    seen = []
    for i, level in enumerate(sorted(levels)):
        mine = set(buckets[i * len(buckets) // len(levels):(i + 1) * len(buckets) // len(levels)])
        expected = [s for s in scen if s[0] in mine]
        assert world_source(config).episode_count(level) == len(expected)
        for e, (_, start, goal, optimal) in enumerate(expected):
            world = world_source(config).world(level, e)
            assert (world.start, world.goal) == (start, goal)
            assert world.tiles[goal] == GOAL and (world.tiles == GOAL).sum() == 1
            rest = np.ones(true_map.shape, dtype=bool)
            rest[goal] = False
            assert np.array_equal(world.tiles[rest], true_map[rest])
            assert world.max_steps == math.ceil(4 * optimal - 1e-9) + 20
            seen.append((start, goal))
    assert len(seen) == len(scen)  # every scenario plays exactly once


def test_a_level_plays_at_most_episodes_per_level(tmp_path):
    config = load_config("paper", _config_file(tmp_path, "[protocol]\nepisodes_per_level = 3\n"))
    assert [world_source(config).episode_count(lv) for lv in config.protocol.randomness_levels] == [3] * 5


@pytest.mark.parametrize(("optimal", "factor", "extra", "cap"), [
    (10.0, 4.0, 20, 60), (10.41421356, 4.0, 20, 62), (3.0, 1.0, 0, 3), (7.5, 2.5, 5, 24)],
    ids=["whole", "octile", "factor-1", "fractional-factor"])
def test_step_cap_formula(optimal, factor, extra, cap):
    cfg = load_config("paper", overrides={"world": {"scenario_cap_factor": factor, "scenario_cap_extra": extra}})
    assert source.step_cap(optimal, cfg.world) == cap


class NoPlanner:
    """Never plans: the agent only explores, so most episodes run into their cap."""

    def plan(self, tiles, start, goal, costs=None):
        return None


def test_an_episode_stops_at_its_own_scenario_cap_and_failures_count_it(tmp_path, monkeypatch):
    from prism_plan.runs import harness

    config = load_config("paper", _config_file(tmp_path, "scenario_cap_factor = 1.0\nscenario_cap_extra = 2\n"))
    real = harness.build
    monkeypatch.setattr(harness, "build", lambda kind, name, cfg, est: NoPlanner() if kind == "planner"
                        else real(kind, name, cfg, est))
    level = 1.0
    rows = run_unit(WorkUnit(planner_condition("memory", "astar"), 0, level,
                             tuple(range(world_source(config).episode_count(level)))), config)
    failures = 0
    for row in rows:
        cap = world_source(config).world(level, row["episode"]).max_steps
        assert row["steps"] <= cap
        if not row["success"]:
            failures += 1
            assert row["steps"] == row["steps_all"] == cap != config.navigation.max_steps
    assert failures


def test_the_goal_is_known_from_the_first_step_unless_switched_off(tmp_path):
    from prism_plan.episodes.navigation import Episode
    from prism_plan.core.sensing import SensorConfig
    from prism_plan.core.settings import NavigationConfig
    from prism_plan.core.tiles import TraversalCosts
    from worldmodels.memory_only import MemoryOnlyWorldModel

    for known in (True, False):
        config = load_config("paper", _config_file(tmp_path, f"scenario_goal_known = {str(known).lower()}\n"))
        world = world_source(config).world(1.0, 0)
        ep = Episode(world, MemoryOnlyWorldModel(), NoPlanner(), 0, kind="planner", navigation=NavigationConfig(),
                     sensors=SensorConfig(), costs=TraversalCosts())
        view = ep.observe()
        assert view.memory[world.goal] == (GOAL if known else UNKNOWN)


def test_relative_paths_are_read_from_the_config_files_folder(tmp_path):
    folder = tmp_path / "cfg"
    folder.mkdir()
    for name in ("rooms.map", "rooms.scen"):
        (folder / name).write_bytes((DATA / name).read_bytes())
    cfg = folder / "c.toml"
    cfg.write_text('[world]\nsource = "movingai"\nmap = "rooms.map"\nscenarios = "rooms.scen"\n')
    config = load_config("paper", cfg)
    assert config.world.map == str((folder / "rooms.map").resolve())
    assert world_source(config).shape == (24, 40)


@pytest.mark.parametrize(("body", "message"), [
    ('[world]\nsource = "movingai"\n', "needs world.scenarios"),
    ('[world]\nsource = "elsewhere"\n', "is not a registered world source; known: caves, generated, maze, movingai"),
    ("[world]\nconnectivity = 6\n", "accepted: 4, 8"),
    ("[world]\nscenario_cap_factor = 0.5\n", "out of range"),
], ids=["no-scenarios", "unknown-source", "connectivity-6", "cap-factor"])
def test_bad_world_settings_are_config_errors(tmp_path, body, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(body)
    with pytest.raises(ConfigError, match=message):
        load_config("paper", cfg)


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "prism_plan", *args], capture_output=True, text=True, timeout=300,
                          check=False)


@pytest.mark.parametrize(("options", "named"), [
    (["--world-models", "gan", "--planners", "astar"], "world model 'gan' does not run on 40x24 grids (the map rooms.map): it is tied to another grid size"),
    (["--world-models", "posterior", "--planners", "astar"], "world model 'posterior' runs only on world source(s) generated"),
    (["--world-models", "memory", "--planners", "goal-commit"], "planner 'goal-commit' supports connectivity 4 only"),
    (["--world-models", "memory", "--planners", "astar", "--policies", "dqn-memory"], "policy 'dqn-memory' does not run on 40x24 grids (the map rooms.map)"),
], ids=["gan", "posterior", "goal-commit-8", "dqn"])
def test_a_named_plugin_that_cannot_run_there_is_refused_before_any_episode(tmp_path, options, named):
    cfg = _config_file(tmp_path, "connectivity = 8\n")
    out = tmp_path / "run"
    opts = options if "--policies" in options else [*options, "--no-dqn"]
    res = cli("compare", "--config", str(cfg), *opts, "--out", str(out), "--no-report")
    assert res.returncode == 2, res.stderr
    lines = [line for line in res.stderr.splitlines() if line.startswith("Error:")]
    assert len(lines) == 1 and named in lines[0] and "Traceback" not in res.stderr, res.stderr
    assert not (out / "results.sqlite").exists()


def test_a_missing_scenario_file_is_one_line_naming_it(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[world]\nsource = "movingai"\nscenarios = "nowhere/x.scen"\n')
    res = cli("compare", "--config", str(cfg), "--world-models", "memory", "--planners", "astar", "--no-dqn",
              "--out", str(tmp_path / "run"), "--no-report")
    assert res.returncode == 2
    lines = [line for line in res.stderr.splitlines() if line.startswith("Error:")]
    assert len(lines) == 1 and str(tmp_path / "nowhere" / "x.scen") in lines[0], res.stderr


def _rows(out: Path) -> list[tuple]:
    db = sqlite3.connect(out / "results.sqlite")
    db.row_factory = sqlite3.Row
    query = "SELECT * FROM episodes ORDER BY condition, estimate, randomness, episode"
    data = [tuple((k, r[k]) for k in r.keys() if k not in TIMING) for r in db.execute(query)]  # noqa: SIM118
    db.close()
    return data


@pytest.fixture(scope="module")
def tempt_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tempt")
    cfg = tmp / "t.toml"
    cfg.write_text(f'[world]\nsource = "movingai"\nmap = "{DATA / "tempt.map"}"\nscenarios = "{DATA / "tempt.scen"}"\n'
                   'connectivity = 8\n[protocol]\nestimates = 2\nchunk_size = 4\n')
    args = ["--config", str(cfg), "--world-models", "memory,centre-prior", "--planners", "astar,dstar-lite",
            "--no-dqn", "--workers", "1"]
    out = tmp / "full"
    res = cli("compare", *args, "--out", str(out))  # with the report
    assert res.returncode == 0, res.stderr
    return tmp, args, out


def test_a_movingai_run_resumes_to_the_rows_of_an_uninterrupted_run(tempt_run):
    tmp, args, full = tempt_run
    part = tmp / "part"
    assert cli("compare", *args, "--out", str(part), "--no-report").returncode == 0
    db = sqlite3.connect(part / "results.sqlite")
    with db:  # as if killed part-way: a third of the episodes never stored
        removed = db.execute("DELETE FROM episodes WHERE (episode + estimate) % 3 = 0").rowcount
    db.close()
    assert removed
    res = cli("compare", *args, "--out", str(part), "--no-report")
    assert res.returncode == 0, res.stderr
    assert f"{removed} to run" in res.stderr
    assert _rows(part) == _rows(full)
    assert len(_rows(full)) == 4 * 2 * 30  # every scenario once per condition and estimate


def test_the_report_of_a_movingai_run_names_bucket_ranges_and_no_paper_values(tempt_run):
    tmp, _, full = tempt_run
    html = (full / "index.html").read_text()
    assert "Levels are scenario bucket ranges" in html and "tempt.map" in html
    labels = worlds.level_labels(load_config("paper", tmp / "t.toml"))
    assert labels[0.0] == "bucket 0" and labels[1.0] == "buckets 5-6"  # 7 buckets over 5 levels: 1,1,2,1,2
    assert all(f"{v:.2f}: {lab}" in html for v, lab in labels.items())
    assert "Goal randomness 0.00" not in html and 'class="paper"' not in html
    # no paper vocabulary either: method names, grey paper values, goal-randomness axes
    for paper_word in ("Memory-only A*", "Grey: the paper", "across goal-randomness levels", "Δ steps, r =",
                       "shown underneath in grey", "Dashed, hollow: the paper"):
        assert paper_word not in html, paper_word
    import json

    summary = json.loads((full / "summary.json").read_text())
    assert summary["levels"]["labels"] == {repr(float(v)): lab for v, lab in labels.items()}
    assert set(summary["conditions"]["memory+astar"]["by_randomness"]) == set(summary["levels"]["labels"])


def test_a_run_folder_refuses_a_changed_scenario_file(tmp_path):
    for name in ("tempt.map", "tempt.scen"):
        (tmp_path / name).write_bytes((DATA / name).read_bytes())
    cfg = tmp_path / "t.toml"
    cfg.write_text('[world]\nsource = "movingai"\nmap = "tempt.map"\nscenarios = "tempt.scen"\n'
                   "[protocol]\nestimates = 1\nepisodes_per_level = 1\n")
    args = ["compare", "--config", str(cfg), "--world-models", "memory", "--planners", "astar", "--no-dqn",
            "--out", str(tmp_path / "run"), "--no-report", "--workers", "1"]
    assert cli(*args).returncode == 0
    scen = tmp_path / "tempt.scen"
    scen.write_text(scen.read_text() + "edited after the run\n")  # tolerated trailing text: same scenarios
    res = cli(*args)
    assert res.returncode == 2
    lines = [line for line in res.stderr.splitlines() if line.startswith("Error:")]
    assert len(lines) == 1 and "world.scenarios (tempt.scen)" in lines[0], res.stderr


def test_generated_worlds_are_kept_read_only_per_process_and_are_the_protocol_cases(monkeypatch):
    from prism_plan.core.worlds import protocol_world

    # An empty cache: earlier tests of the process (test_executors.py's units) fill it.
    source.forget_generated_worlds()
    config = load_config("paper")
    first = world_source(config).world(0.5, 3)
    assert world_source(config).world(0.5, 3) is first  # kept: later units do not regenerate it
    fresh = protocol_world(0.5, 3, config.protocol.seed, config.world)
    assert np.array_equal(first.tiles, fresh.tiles) and (first.start, first.goal) == (fresh.start, fresh.goal)
    assert not first.tiles.flags.writeable  # shared by every episode that plays it
    other_seed = load_config("paper", overrides={"protocol": {"seed": 7}})
    assert not np.array_equal(world_source(other_seed).world(0.5, 3).tiles, first.tiles)
    # Past the cell budget the kept worlds are dropped, and the next ones kept again.
    monkeypatch.setattr(source, "WORLD_CACHE_CELLS", 250)
    worlds = [world_source(config).world(0.25, e) for e in range(5)]
    assert source.generated_cells() <= 250
    assert world_source(config).world(0.25, 4) is worlds[4]
    # No module attribute holds the kept worlds (a plug-in could read the world it plays).
    held = [name for name, value in vars(source).items()
            if isinstance(value, dict) and any(v is worlds[4] for v in value.values())]
    assert held == []
