"""eval-worldmodel (Table 2) on any world source: snapshots of the run's own worlds, no paper row beside them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from prism_plan.cli import main
from prism_plan.core.tiles import GOAL, UNKNOWN, WALL
from prism_plan.metrics.worldmodel import make_snapshots
from prism_plan.runs.config import load_config
from prism_plan.runs.worlds import world_source

DATA = Path(__file__).parent / "data" / "movingai"


def test_snapshots_of_a_family_are_the_family_test_worlds():
    config = load_config("smoke", overrides={"world": {"source": "rooms", "size": 16}})
    source = world_source(config)
    snaps = make_snapshots(2, (0.0, 1.0), config.protocol.seed, config.world, config.sensors, draw=source.world)
    budgets = len(set(snaps.budget.tolist()))
    worlds = [source.world(lv, i) for lv in (0.0, 1.0) for i in range(2)]
    for k, w in enumerate(worlds):
        assert np.array_equal(snaps.truth[k * budgets], w.tiles)
        known = snaps.memory[k * budgets] != UNKNOWN
        assert np.array_equal(snaps.memory[k * budgets][known], w.tiles[known])  # memory holds only the truth


def test_a_given_goal_is_in_every_snapshots_memory():
    config = load_config("smoke", overrides={"world": {"source": "movingai", "map": str(DATA / "rooms.map"),
                                                       "scenarios": str(DATA / "rooms.scen"), "connectivity": 8}})
    source = world_source(config)
    snaps = make_snapshots(2, source.levels[:2], 0, config.world, config.sensors, draw=source.world)
    assert all((m == GOAL).sum() == 1 for m in snaps.memory)


def _eval(tmp_path: Path, body: str, *args: str):
    cfg = tmp_path / "c.toml"
    cfg.write_text(body)
    return CliRunner().invoke(main, ["eval-worldmodel", "--config", str(cfg), "--out", str(tmp_path / "out"),
                                     "--world-models", "memory,centre-prior", "--worlds", "10", *args])


def test_eval_worldmodel_on_a_family_scores_the_family_and_shows_no_paper_row(tmp_path):
    res = _eval(tmp_path, '[world]\nsource = "rooms"\nsize = 16\n')
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "out" / "worldmodel-eval.json").read_text())
    assert data["paper"] == {} and "\npaper " not in res.output
    config = load_config("paper", tmp_path / "c.toml")
    source = world_source(config)
    worlds = [source.world(lv, i) for lv in config.protocol.randomness_levels for i in range(2)]
    truth_walls = np.mean([np.mean(w.tiles == WALL) for w in worlds])
    # all-wall scores exactly the wall share of the unknown cells: of rooms' walls, not the paper generator's
    all_wall = data["baselines"]["all-wall"]["unknown_cell_accuracy"]
    assert abs(all_wall - 100 * truth_walls) < 10 and all_wall < 45, all_wall


def test_eval_worldmodel_refuses_the_posterior_on_a_family_in_one_line(tmp_path):
    res = _eval(tmp_path, '[world]\nsource = "rooms"\nsize = 16\n', "--world-models", "posterior")
    lines = [line for line in res.output.splitlines() if line.startswith("Error:")]
    assert res.exit_code == 2 and len(lines) == 1
    assert "'posterior' runs only on world source(s) generated" in lines[0] and "paper's generator" in lines[0]


def test_eval_worldmodel_asks_for_no_more_worlds_than_a_map_holds(tmp_path):
    body = f'[world]\nsource = "movingai"\nmap = "{DATA / "rooms.map"}"\nscenarios = "{DATA / "rooms.scen"}"\n'
    res = _eval(tmp_path, body, "--worlds", "1000")
    assert res.exit_code == 2 and "use --worlds 30 or fewer" in res.output, res.output


def test_the_paper_row_stays_on_the_paper_worlds(tmp_path):
    res = _eval(tmp_path, "[protocol]\nseed = 0\n", "--worlds", "5")
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "out" / "worldmodel-eval.json").read_text())
    assert data["paper"]["unknown_cell_accuracy"] == 71.70 and "\npaper " in res.output
