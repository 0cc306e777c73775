"""The transfer table, U-Net checkpoint selection, and refusing a checkpoint on its own training worlds."""

from __future__ import annotations

import json
import shutil
import sqlite3
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from prism_plan.api.comparisons import compare
from prism_plan.api.transfer import transfer
from prism_plan.cli import main
from prism_plan.runs import checkpoint_worlds as cw
from prism_plan.runs.checkpoint_worlds import TrainedOnTestWorlds, leaks, trained_on
from prism_plan.runs.config import load_config
from worldmodels.unet import selection
from worldmodels.unet.checkpoints import SHIPPED_DIR, CheckpointError

SMALL = {"protocol": {"episodes_per_level": 2}}


def _episodes(folder: Path) -> list[dict]:
    with sqlite3.connect(folder / "results.sqlite") as db:
        db.row_factory = sqlite3.Row
        return [dict(r) for r in db.execute("SELECT condition, estimate, randomness, episode, world_seed, success, "
                                            "steps_all FROM episodes")]


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    out = tmp_path_factory.mktemp("transfer")
    return transfer(out, checkpoints=["paper"], families=["rooms", "maze"], size=16, profile="smoke",
                    baseline_models=["memory"], baseline_rules=["astar", "astar-risk"], rule="astar-risk",
                    config=SMALL, workers=1, progress=False)


def test_the_table_equals_what_the_cells_stores_give(table):
    """Every number of a cell, recomputed from the two SQLite stores with plain numpy."""
    assert [(c["selection"], c["test"]) for c in table.cells] == [("paper", "rooms"), ("paper", "maze")]
    for c in table.cells:
        rows = _episodes(table.out / c["test"] / "baseline") + _episodes(table.out / c["test"] / "paper")
        by = defaultdict(dict)
        for r in rows:
            by[r["condition"]][(r["estimate"], r["randomness"], r["episode"])] = r
        assert set(by) == {"memory+astar", "memory+astar-risk", "unet+astar-risk"}
        means = {k: np.mean([r["steps_all"] for r in v.values()]) for k, v in by.items()}
        best = min(["memory+astar", "memory+astar-risk"], key=lambda k: means[k])  # ties: the first listed
        assert c["baseline"] == best and c["learned"] == "unet+astar-risk"
        learned, base = by["unet+astar-risk"], by[best]
        assert set(learned) == set(base) and c["pairs"] == len(base) == 2 * 5 * 2  # estimates x levels x episodes
        assert all(learned[k]["world_seed"] == base[k]["world_seed"] for k in base)
        per_estimate = [np.mean([learned[k]["steps_all"] - base[k]["steps_all"] for k in base if k[0] == e])
                        for e in (0, 1)]
        assert c["difference"] == pytest.approx(np.mean(per_estimate))
        assert c["learned_steps"] == pytest.approx(means["unet+astar-risk"])
        assert c["baseline_steps"] == pytest.approx(means[best])
        assert c["relative"] == pytest.approx(c["difference"] / means[best])
        lo, hi = c["relative_ci95"]
        assert lo <= c["relative"] <= hi
        assert c["learned_success"] == pytest.approx(100 * np.mean([r["success"] for r in learned.values()]))
        assert c["baseline_success"] == pytest.approx(100 * np.mean([r["success"] for r in base.values()]))
        assert not c["in_distribution"] and "paper's generator 10x10" in c["trained_on"]
    stored = json.loads((table.out / "transfer.json").read_text())
    assert stored["cells"] == json.loads(json.dumps(table.cells))
    assert (table.out / "transfer.png").stat().st_size > 10_000
    page = (table.out / "transfer.html").read_text()
    assert 'src="transfer.png"' in page and f"{table.cells[1]['learned_steps']:.2f}" in page


def test_a_second_call_resumes_without_running_again(table):
    before = sorted(table.out.rglob("results.sqlite"))
    again = transfer(table.out, checkpoints=["paper"], families=["rooms", "maze"], size=16, profile="smoke",
                     baseline_models=["memory"], baseline_rules=["astar", "astar-risk"], rule="astar-risk",
                     config=SMALL, workers=1, progress=False)
    assert again.cells == table.cells
    assert len(before) == 4
    # baseline folders: 2 conditions x 20 episodes; learned: 1 x 20; nothing ran twice
    assert sorted(len(_episodes(p.parent)) for p in before) == [20, 20, 40, 40]


@pytest.mark.parametrize("args, words", [
    (["--checkpoints", "nosuch"], "shipped: paper"),
    (["--families", "rooms,nosuch"], "accepted: rooms, maze, random, warehouse, caves"),
    (["--rule", "astar"], "accepted: astar-risk, goal-commit"),
    (["--maps", "nowhere.map"], "expected a MovingAI .map file"),
], ids=["selection", "family", "rule", "map"])
def test_bad_input_is_one_line(tmp_path, args, words):
    r = CliRunner().invoke(main, ["transfer", "--profile", "smoke", "--size", "16", "--out", str(tmp_path / "t"),
                                  *args])
    assert r.exit_code == 2 and words in r.output and "Traceback" not in r.output, r.output
    errors = [line for line in r.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1 and words in errors[0] and not (tmp_path / "t").exists()


def _fake_set(folder: Path) -> Path:
    folder.mkdir(parents=True)
    (folder / "seed-1.safetensors").write_bytes(b"")
    return folder


def test_the_selection_follows_the_source_and_names_what_exists(tmp_path):
    root = _fake_set(tmp_path / "unet")
    rooms32, rooms16 = _fake_set(root / "rooms-32"), _fake_set(root / "rooms-16")
    general = _fake_set(root / "general")
    (root / "maze-32").mkdir()  # no checkpoints in it: not a shipped set
    assert set(selection.shipped(root)) == {"paper", "rooms", "general"}
    assert selection.default_selection("generated", root) == "paper"  # the paper's rows never move
    assert selection.default_selection("rooms", root) == "rooms"
    assert selection.default_selection("maze", root) == "general"
    assert selection.default_selection("maze", tmp_path / "empty") == "paper"
    assert selection.resolve("", "rooms", 32, root) == rooms32
    assert selection.resolve("", "rooms", 16, root) == rooms16
    assert selection.resolve("rooms", "maze", 64, root) == rooms16  # no 64: the first sized set
    assert selection.resolve("", "movingai", 32, root) == general
    assert selection.resolve("paper", "rooms", 32, root) == root
    assert selection.resolve(str(rooms32), "generated", 10, root) == rooms32
    with pytest.raises(CheckpointError, match=r"'maze' names no shipped set") as err:
        selection.resolve("maze", "maze", 32, root)
    assert "shipped: paper (" in str(err.value) and "rooms (rooms-16, rooms-32)" in str(err.value)
    assert "general (general)" in str(err.value) and "maze" not in str(err.value).split("shipped:")[1]


def test_the_shipped_default_on_the_paper_generator_is_the_paper_set():
    cfg = load_config("smoke")
    assert selection.checkpoint_folder(cfg) == SHIPPED_DIR


def _config(**world):
    return load_config("smoke", overrides={"world": world} if world else None)


def test_leaks_refuse_training_seeds_and_maps_and_say_what_is_not_recorded(tmp_path):
    paper = json.loads((SHIPPED_DIR / "seed-1.json").read_text())
    assert leaks(paper, _config()) is None
    assert "no seed range recorded" in trained_on(paper)
    generated = {"worlds": {"seed_ranges": {"generated": [0, 5]}}}
    assert "base seeds 0-4" in leaks(generated, _config())
    assert leaks(generated, load_config("smoke", overrides={"protocol": {"seed": 5}})) is None
    rooms = {"worlds": {"families": ["rooms"], "size": 16, "split": "train", "goal_known": True,
                        "seed_ranges": {"rooms": [0, 100]}}}
    assert leaks(rooms, _config(source="rooms", size=16)) is None  # the test split is disjoint by construction
    on_test = dict(rooms, worlds=dict(rooms["worlds"], split="test"))
    assert "rooms family's test split" in leaks(on_test, _config(source="rooms", size=16))
    assert trained_on(rooms) == "rooms 16x16, train split (rooms seeds 0-99), goal given"
    assert cw.tested_on(_config(source="maze", size=16)).startswith("maze 16x16, test split")
    run_map = tmp_path / "room.map"
    run_map.write_text("type octile\nheight 1\nwidth 2\nmap\n..\n")
    mapped = {"worlds": {"maps": ["room.map"]}}
    assert "room.map" in leaks(mapped, _config(source="movingai", map=str(run_map), scenarios="x.scen"))
    assert leaks({"worlds": {"maps": ["other.map"]}}, _config(source="movingai", map=str(run_map),
                                                             scenarios="x.scen")) is None


def test_compare_refuses_a_checkpoint_on_its_training_seeds(tmp_path):
    folder = tmp_path / "ck"
    folder.mkdir()
    for k in (1, 2):
        shutil.copy(SHIPPED_DIR / f"seed-{k}.safetensors", folder)
        meta = json.loads((SHIPPED_DIR / f"seed-{k}.json").read_text())
        meta["worlds"] = {"seed_ranges": {"generated": [0, 10]}}
        (folder / f"seed-{k}.json").write_text(json.dumps(meta))
    with pytest.raises(TrainedOnTestWorlds, match="base seeds 0-9, and this run plays base seed 0"):
        compare(tmp_path / "run", profile="smoke", world_models=["unet"], planners=["astar-risk"], dqn=False,
                config={"unet": {"checkpoints": str(folder)}}, report=False, progress=False, workers=1)
    assert not (tmp_path / "run" / "results.sqlite").exists()


def test_the_report_names_train_and_test_distributions(tmp_path):
    from prism_plan.reporting.checkpoints import distributions

    rows = distributions([(1, SHIPPED_DIR / "seed-1.json"), (2, SHIPPED_DIR / "seed-2.json")],
                         _config(source="rooms", size=16))
    assert len(rows) == 1 and rows[0]["seeds"] == [1, 2] and not rows[0]["in_distribution"]
    assert rows[0]["train"].startswith("the paper's generator 10x10") and rows[0]["test"].startswith("rooms 16x16")
    assert distributions([(1, SHIPPED_DIR / "seed-1.json")], _config())[0]["in_distribution"]


def test_maps_become_movingai_columns(tmp_path):
    from prism_plan.api.transfer import _tests
    from prism_plan.errors import UserError

    folder = tmp_path / "maps"
    folder.mkdir()
    for name in ("a", "b"):
        (folder / f"{name}.map").write_text("type octile\nheight 1\nwidth 2\nmap\n..\n")
        (folder / f"{name}.map.scen").write_text("version 1\n")
    tests = _tests(["rooms"], [folder], 16, True)
    assert [t.name for t in tests] == ["rooms", "map:a", "map:b"]
    assert tests[1].world == {"source": "movingai", "map": str((folder / "a.map").resolve()),
                              "scenarios": str((folder / "a.map.scen").resolve())}
    (folder / "b.map.scen").unlink()
    with pytest.raises(UserError, match="b.map has no scenario file"):
        _tests([], [folder], 16, True)
