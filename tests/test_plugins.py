"""Plug-in discovery through real entry points of throwaway installed distributions."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from plugin_dist import make_plugin_dist

PLANNER_CODE = """
from planners.astar import AStarPlanner

IMPORTED = True

class GreedyPlanner(AStarPlanner):
    '''A third-party planner: A* with an inflated heuristic (not optimal).'''
    heuristic_weight = 3.0

class NoGoalModel:
    '''A third-party world model: unknown cells become walls.'''
    stochastic = False
    def predict(self, view, rng):
        import numpy as np
        from prism_plan.contracts.interfaces import MapHypothesis
        return MapHypothesis(tiles=np.where(view.memory < 0, 1, view.memory))
"""


def run(args: list[str], extra_path: Path, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(extra_path), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "prism_plan", *args], capture_output=True, text=True,
                          timeout=180, env=env, cwd=cwd)


@pytest.fixture()
def plugin(tmp_path) -> Path:
    return make_plugin_dist(tmp_path / "site", "my-planners", "my_planners", PLANNER_CODE, {
        "prism_plan.planners": {"greedy": "my_planners:GreedyPlanner"},
        "prism_plan.worldmodels": {"walls": "my_planners:NoGoalModel"},
    })


def test_third_party_plugins_are_listed_with_their_distribution(plugin, tmp_path):
    res = run(["list"], plugin, tmp_path)
    assert res.returncode == 0, res.stderr
    # Names are padded to the longest registered name, so match any run of spaces.
    assert re.search(r"greedy +my_planners:GreedyPlanner +\(my-planners\)", res.stdout)
    assert "walls" in res.stdout and "astar" in res.stdout


def test_third_party_plugins_run_through_compare(plugin, tmp_path):
    out = tmp_path / "run"
    res = run(["compare", "--world-models", "memory,walls", "--planners", "astar,greedy", "--no-dqn",
               "--profile", "smoke", "--no-report", "--out", str(out), "--workers", "1"], plugin, tmp_path)
    assert res.returncode == 0, res.stderr
    conditions = json.loads((out / "summary.json").read_text())["conditions"]
    assert set(conditions) == {"memory+astar", "memory+greedy", "walls+astar", "walls+greedy"}
    for cond in conditions.values():
        assert cond["diagnostics"]["episodes"] == 2 * 5 * 4
        assert cond["diagnostics"]["planner_failures"] == 0  # their paths all validated


def test_a_duplicate_name_is_an_error_naming_both_distributions(tmp_path):
    site = make_plugin_dist(tmp_path / "site", "dup-one", "dup_one", PLANNER_CODE,
                            {"prism_plan.planners": {"astar": "dup_one:GreedyPlanner"}})
    res = run(["compare", "--planners", "astar", "--world-models", "memory", "--no-dqn", "--profile", "smoke",
               "--out", str(tmp_path / "r")], site, tmp_path)
    assert res.returncode == 2
    assert "registered twice" in res.stderr and "dup-one" in res.stderr and "prism-plan" in res.stderr


def test_discovery_is_lazy_and_unknown_names_list_the_known(plugin, monkeypatch):
    monkeypatch.syspath_prepend(str(plugin))
    from prism_plan.contracts import registry

    registry.clear_cache()
    try:
        assert "greedy" in registry.names("planner")
        assert "my_planners" not in sys.modules  # discovery imports nothing
        cls = registry.load("planner", "greedy")
        assert cls.heuristic_weight == 3.0 and "my_planners" in sys.modules
        with pytest.raises(registry.PluginError, match="unknown planner 'nope'; known: .*astar.*greedy"):
            registry.resolve("planner", "nope")
    finally:
        sys.modules.pop("my_planners", None)
        registry.clear_cache()


def test_a_plugin_that_fails_to_import_says_which(tmp_path):
    site = make_plugin_dist(tmp_path / "site", "broken", "broken_mod", "raise ImportError('missing dep')\n",
                            {"prism_plan.planners": {"broken": "broken_mod:X"}})
    res = run(["compare", "--planners", "broken", "--world-models", "memory", "--no-dqn", "--profile", "smoke",
               "--out", str(tmp_path / "r")], site, tmp_path)
    assert res.returncode == 2 and "planner 'broken'" in res.stderr and "missing dep" in res.stderr


SETTINGS_CODE = """
from dataclasses import dataclass
from typing import Any, ClassVar

import click
import numpy as np

from prism_plan.contracts.interfaces import MapHypothesis


@dataclass(frozen=True)
class WallsConfig:
    '''The [walls] section: this plug-in's own settings.'''
    wall_value: int = 1
    '''Tile code written into unknown cells.'''
    RANGES: ClassVar[dict] = {"wall_value": (0, 2)}
    PROFILES: ClassVar[dict[str, dict[str, Any]]] = {"smoke": {"wall_value": 2}}


class ConfiguredModel:
    '''Fills unknown cells with [walls] wall_value; raises at step 2 when told to.'''
    stochastic = False
    name = "configured"

    def __init__(self, value):
        self.value = value

    @classmethod
    def from_context(cls, ctx):
        return cls(ctx.config.section("walls").wall_value)

    def predict(self, view, rng):
        if self.value == 0 and view.step == 2:
            raise FloatingPointError("operands could not be broadcast")
        return MapHypothesis(tiles=np.where(view.memory < 0, self.value, view.memory))


@click.command()
@click.option("--seeds", default="1", help="Checkpoint seeds.")
def train(seeds):
    '''Train the configured model (a stand-in that only reports its settings).'''
    from prism_plan.runs.config import load_config
    click.echo(f"walls training {seeds} value {load_config('smoke').section('walls').wall_value}")
"""


@pytest.fixture()
def settings_plugin(tmp_path) -> Path:
    return make_plugin_dist(tmp_path / "site", "walls-model", "walls_model", SETTINGS_CODE, {
        "prism_plan.worldmodels": {"configured": "walls_model:ConfiguredModel"},
        "prism_plan.config_sections": {"walls": "walls_model:WallsConfig"},
        "prism_plan.commands": {"train.walls": "walls_model:train"},
    })


def test_a_plugin_brings_its_own_settings_profile_and_train_command(settings_plugin, tmp_path):
    res = run(["train", "walls", "--seeds", "3"], settings_plugin, tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "walls training 3 value 2"  # its smoke profile applied
    (tmp_path / "c.toml").write_text("[walls]\nwall_value = 2\n")
    out = tmp_path / "run"
    res = run(["compare", "--world-models", "configured", "--planners", "astar", "--no-dqn", "--profile", "smoke",
               "--no-report", "--config", str(tmp_path / "c.toml"), "--out", str(out), "--workers", "1"],
              settings_plugin, tmp_path)
    assert res.returncode == 0, res.stderr
    assert "[walls]\nwall_value = 2" in (out / "config.toml").read_text()
    (tmp_path / "bad.toml").write_text("[walls]\nwall_value = 7\n")
    res = run(["compare", "--world-models", "configured", "--config", str(tmp_path / "bad.toml")],
              settings_plugin, tmp_path)
    assert res.returncode == 2 and "walls.wall_value = 7 is out of range; accepted: [0, 2]" in res.stderr


def test_a_raising_world_model_is_named_with_its_condition_and_debug_shows_the_traceback(settings_plugin, tmp_path):
    (tmp_path / "c.toml").write_text("[walls]\nwall_value = 0\n")
    args = ["compare", "--world-models", "configured", "--planners", "astar", "--no-dqn", "--profile", "smoke",
            "--no-report", "--config", str(tmp_path / "c.toml"), "--workers", "1"]
    res = run([*args, "--out", str(tmp_path / "a")], settings_plugin, tmp_path)
    assert res.returncode == 1, res.stderr
    errors = [line for line in res.stderr.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1 and "Traceback" not in res.stderr
    assert "world model 'configured' raised FloatingPointError" in errors[0]
    assert "condition configured+astar (estimate 0" in errors[0] and "Usage:" not in res.stderr
    res = run(["--debug", *args, "--out", str(tmp_path / "b")], settings_plugin, tmp_path)
    assert res.returncode == 1 and "Traceback" in res.stderr and "walls_model.py" in res.stderr


def test_changed_plugin_code_makes_its_episodes_stale(plugin, tmp_path):
    out = tmp_path / "run"
    args = ["compare", "--world-models", "memory", "--planners", "astar,greedy", "--no-dqn", "--profile", "smoke",
            "--no-report", "--out", str(out), "--workers", "1"]
    assert run(args, plugin, tmp_path).returncode == 0
    source = plugin / "my_planners.py"
    source.write_text(source.read_text().replace("heuristic_weight = 3.0", "heuristic_weight = 4.0"))
    res = run(args, plugin, tmp_path)
    assert res.returncode == 2 and "other checkpoints or plug-in code" in res.stderr
    assert "memory+greedy estimate 0" in res.stderr and "memory+astar" not in res.stderr
    res = run([*args, "--rerun-stale"], plugin, tmp_path)
    assert res.returncode == 0, res.stderr
    assert "discarded 40 episodes of 2 condition estimate(s)" in res.stderr  # greedy's 2 estimates x 20
