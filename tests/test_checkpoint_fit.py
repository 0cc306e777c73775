"""Checkpoints check what they were trained for: a sidecar's worlds against the run's."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from prism_plan.runs import checkpoint_fit
from prism_plan.cli import main
from prism_plan.runs.config import load_config

ROOT = Path(__file__).resolve().parent.parent
GAN_SIDECAR = json.loads((ROOT / "worldmodels/checkpoints/gan/seed-1.json").read_text())
DQN_SIDECAR = json.loads((ROOT / "planners/checkpoints/dqn/memory-seed-1.json").read_text())


@pytest.mark.parametrize("sidecar", [GAN_SIDECAR, DQN_SIDECAR], ids=["gan", "dqn"])
def test_the_shipped_checkpoints_fit_the_paper_worlds(sidecar):
    assert checkpoint_fit.sidecar_mismatches(sidecar, load_config("paper")) == []


@pytest.mark.parametrize(("overrides", "expected"), [
    ({"world": {"open_prob": 0.25}}, "world.open_prob: trained 0.3, run 0.25"),
    ({"world": {"connectivity": 8}}, "world.connectivity: trained 4 (not recorded"),
    ({"sensors": {"radius": 3.0}}, "sensors.radius: trained 2.0, run 3.0"),
    ({"world": {"size": 12}}, "world.size: trained 10, run 12"),
    ({"protocol": {"randomness_levels": [0.5, 0.6]}}, "run has [0.6] besides"),
], ids=["generator", "connectivity", "sensor", "size", "levels"])
@pytest.mark.parametrize("sidecar", [GAN_SIDECAR, DQN_SIDECAR], ids=["gan", "dqn"])
def test_each_setting_that_differs_is_named(sidecar, overrides, expected):
    lines = checkpoint_fit.sidecar_mismatches(sidecar, load_config("paper", overrides=overrides))
    assert len(lines) == 1 and expected in lines[0], lines


def test_a_subset_of_the_trained_levels_is_no_mismatch():
    config = load_config("paper", overrides={"protocol": {"randomness_levels": [0.5, 1.0]}})
    assert checkpoint_fit.sidecar_mismatches(GAN_SIDECAR, config) == []


def test_compare_warns_and_strict_refuses(tmp_path):
    (tmp_path / "open.toml").write_text("[world]\nopen_prob = 0.25\n[protocol]\nrandomness_levels = [1.0]\n")
    args = ["compare", "--profile", "smoke", "--no-dqn", "--world-models", "gan", "--planners", "astar",
            "--config", str(tmp_path / "open.toml"), "--workers", "1", "--executor", "local", "--no-report"]
    warned = CliRunner().invoke(main, [*args, "--out", str(tmp_path / "run")])
    assert warned.exit_code == 0, warned.output + warned.stderr
    assert warned.stderr.count("was trained for other worlds than this run's: world.open_prob: trained 0.3, "
                               "run 0.25") == 2  # once per checkpoint (the smoke profile's two estimates)
    strict = CliRunner().invoke(main, [*args, "--strict", "--out", str(tmp_path / "strict")])
    assert strict.exit_code == 2
    assert "--strict: checkpoint" in strict.stderr and "Traceback" not in strict.output + strict.stderr
    assert not (tmp_path / "strict").exists()  # refused before the run folder is made
