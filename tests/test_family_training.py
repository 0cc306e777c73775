"""Training the U-Net on world families: train-split worlds only, the sidecar says what it learned from."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from prism_plan.core import families as fam
from prism_plan.cli import main as cli
from worldmodels.unet import family_data
from worldmodels.unet.checkpoints import CheckpointError
from worldmodels.unet.config import UNetConfig
from worldmodels.unet.family_data import FamilyData, distance_field, make_family_batch
from worldmodels.unet.training import Trainer

SMOKE = UNetConfig(steps=2, batch_size=4, width=4, checkpoint_every=1)


def test_batches_draw_only_train_split_worlds(monkeypatch):
    seen: list[tuple[str, int]] = []
    real = fam.world_rng

    def spy(name, size, level, seed):
        seen.append((name, int(seed)))
        return real(name, size, level, seed)

    monkeypatch.setattr(family_data, "world_rng", spy)
    data = FamilyData(("rooms", "maze"), 8)
    make_family_batch(40, np.random.default_rng(3), SMOKE, data)
    assert len(seen) == 40 and {n for n, _ in seen} == {"rooms", "maze"}
    assert all(fam.FAMILIES[n].splits.split_of(s) == "train" for n, s in seen)


@pytest.mark.parametrize("goal_known", [True, False], ids=["goal-given", "goal-unseen"])
def test_a_given_goal_is_in_every_snapshot(goal_known):
    batch = make_family_batch(6, np.random.default_rng(0), SMOKE, FamilyData(("random",), 16, goal_known))
    goal_in_memory = [(m == fam.GOAL).any() for m in batch.memory]
    if goal_known:
        assert all(goal_in_memory)
    else:  # start-only snapshots at 16 x 16 rarely see the goal; some must not
        assert not all(goal_in_memory)
    assert ((batch.truth == fam.GOAL).sum((1, 2)) == 1).all()


def test_distance_field_is_the_bfs_distance():
    world = fam.draw("maze", 16, 0.75, np.random.default_rng(2))
    field = distance_field(world.tiles, world.goal)
    from prism_plan.core.connectivity import bfs_moves
    assert field[world.start] == bfs_moves(world.tiles, world.start, world.goal, 4, fam.WALL)
    assert (field[world.tiles == fam.WALL] == -1).all()


def test_family_checkpoint_records_families_size_split_and_seeds(tmp_path):
    data = FamilyData(("rooms", "caves"), 8)
    trainer = Trainer(SMOKE, 1, 0, fam.LEVELS, families=data)
    trainer.train(2)
    trainer.save(tmp_path)
    meta = json.loads((tmp_path / "seed-1.json").read_text())
    worlds = meta["worlds"]
    assert worlds["families"] == ["rooms", "caves"] and worlds["size"] == 8 and worlds["split"] == "train"
    assert worlds["seed_ranges"]["rooms"] == [fam.Splits().train.start, fam.Splits().train.stop]
    assert "world" not in meta  # the paper generator's settings made none of these worlds


def test_a_family_run_is_a_function_of_its_seed_and_resumes_as_one():
    data = FamilyData(("warehouse",), 8)
    a, b = Trainer(SMOKE, 2, 0, fam.LEVELS, families=data), Trainer(SMOKE, 2, 0, fam.LEVELS, families=data)
    a.train(2)
    b.train(2)
    assert all(np.array_equal(x.detach().numpy(), y.detach().numpy())
               for x, y in zip(a.net.parameters(), b.net.parameters()))


def test_a_family_state_resumes_only_as_the_same_family_run(tmp_path):
    data = FamilyData(("rooms",), 8)
    trainer = Trainer(SMOKE, 1, 0, fam.LEVELS, families=data)
    trainer.train(1)
    trainer.save(tmp_path)
    Trainer(SMOKE, 1, 0, fam.LEVELS, families=data).resume(tmp_path)
    with pytest.raises(CheckpointError, match="worlds"):
        Trainer(SMOKE, 1, 0, fam.LEVELS).resume(tmp_path)
    with pytest.raises(CheckpointError, match="worlds"):
        Trainer(SMOKE, 1, 0, fam.LEVELS, families=FamilyData(("maze",), 8)).resume(tmp_path)


def test_a_paper_run_keeps_its_sidecar(tmp_path):
    trainer = Trainer(SMOKE, 1, 0, (0.0, 0.5))
    trainer.train(1)
    trainer.save(tmp_path)
    meta = json.loads((tmp_path / "seed-1.json").read_text())
    assert "worlds" not in meta and meta["world"]["size"] == 10 and meta["data"].startswith("fresh batch")


@pytest.mark.parametrize(("args", "accepted"), [
    (["--worlds", "corridors"], "accepted: rooms, maze, random, warehouse, caves"),
    (["--worlds", "rooms", "--size", "300"], "accepted: an integer 8..256"),
    (["--worlds", ","], "names no family"),
    (["--size", "32"], "--size needs --worlds"),
], ids=["unknown-family", "size-300", "empty-list", "size-alone"])
def test_bad_family_options_exit_2_with_one_line(args, accepted, tmp_path):
    result = CliRunner().invoke(cli, ["train", "unet", "--profile", "smoke", "--out", str(tmp_path), *args])
    assert result.exit_code == 2
    assert accepted in result.output and "Traceback" not in result.output
