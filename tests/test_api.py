"""The library API (prism_plan.api): the same comparison as the command line, exceptions instead of exits."""

from __future__ import annotations

import json
import sqlite3

import pytest
from click.testing import CliRunner

import prism_plan
from prism_plan import compare
from prism_plan.api.comparisons import Comparison, train
from prism_plan.api.bench import benchmark
from prism_plan.api.evaluation import evaluate_world_models
from prism_plan.api.scaling import scaling_study
from prism_plan.cli import main
from prism_plan.runs.config import ConfigError, load_config
from prism_plan.errors import UserError
from prism_plan.contracts.registry import PluginError
from prism_plan.runs.store import EPISODE_COLUMNS, EpisodeRecord

#: Columns that measure time, not what happened: they differ from run to run.
TIMING = {"plan_time_s", "model_time_s", "wall_time_s"}
SETTINGS = {"profile": "smoke", "world_models": ["memory", "centre-prior"], "planners": ["astar"], "dqn": False,
            "workers": 1}


def _rows(folder):
    db = sqlite3.connect(folder / "results.sqlite")
    keep = [c for c in EPISODE_COLUMNS if c not in TIMING]
    try:
        return db.execute(f"SELECT {', '.join(keep)} FROM episodes ORDER BY condition, estimate, randomness, "
                          "episode").fetchall()
    finally:
        db.close()


@pytest.fixture(scope="module")
def library_run(tmp_path_factory):
    return compare(tmp_path_factory.mktemp("lib") / "run", **SETTINGS, report=False, progress=False)


def test_a_library_comparison_stores_the_rows_the_command_line_stores(library_run, tmp_path):
    cli_out = tmp_path / "cli"
    result = CliRunner().invoke(main, ["compare", "--profile", "smoke", "--world-models", "memory,centre-prior",
                                       "--planners", "astar", "--no-dqn", "--workers", "1", "--no-report",
                                       "--out", str(cli_out)])
    assert result.exit_code == 0, result.output
    lib_rows = _rows(library_run.out)
    assert len(lib_rows) == 2 * 2 * 5 * 4  # conditions x estimates x levels x episodes (smoke)
    assert lib_rows == _rows(cli_out)
    cli_summary = json.loads((cli_out / "summary.json").read_text())
    assert library_run.summary["conditions"].keys() == cli_summary["conditions"].keys()
    for cond, s in cli_summary["conditions"].items():
        assert library_run.summary["conditions"][cond]["overall"] == s["overall"]
    # The command line prints the table the library prints with progress=True.
    assert "memory+astar" in result.stdout and "success %" in result.stdout


def test_the_comparison_object_reads_back_the_folder(library_run):
    assert isinstance(library_run, Comparison)
    assert library_run.summary == json.loads((library_run.out / "summary.json").read_text())
    assert [c.id for c in library_run.conditions] == ["memory+astar", "centre-prior+astar"]
    episodes = list(library_run.episodes())
    assert all(isinstance(e, EpisodeRecord) for e in episodes) and len(episodes) == 80
    some = list(library_run.episodes("memory+astar"))
    assert {e.condition for e in some} == {"memory+astar"} and len(some) == 40
    overall = library_run.summary["conditions"]["memory+astar"]["overall"]
    assert 100 * sum(e.success for e in some) / len(some) == pytest.approx(overall["success_rate"]["mean"])
    # equal episodes per estimate: the mean of the estimates' means is the mean of all episodes
    assert sum(e.steps_all for e in some) / len(some) == pytest.approx(overall["steps_all"]["mean"])
    info = json.loads((library_run.out / "run.json").read_text())
    assert info["command"].startswith("prism-plan compare --world-models memory,centre-prior --planners astar")
    assert info["sessions"] == 1 and info["executor"] == "processes"


def test_resuming_runs_nothing_and_the_executor_lives_in_the_config(library_run, capsys):
    again = compare(library_run.out, **SETTINGS, report=False, progress=True)
    err = capsys.readouterr()
    assert "(80 episodes already stored, 0 to run" in err.err and "executor processes" in err.err
    assert "centre-prior+astar" in err.out  # progress=True prints the command's table
    assert again.summary["conditions"] == library_run.summary["conditions"]
    local = compare(library_run.out.parent / "local", **{**SETTINGS, "world_models": ["memory"]}, executor="local",
                    report=False, progress=False)
    assert local.config.harness.executor == "local"
    assert json.loads((local.out / "run.json").read_text())["executor"] == "local"
    assert "executor = \"local\"" in (local.out / "config.toml").read_text()


def test_report_writes_the_page(library_run):
    path = library_run.report()
    assert path == library_run.out / "index.html" and "memory+astar" in path.read_text()


def test_config_may_be_overrides_or_a_config_object(tmp_path):
    a = compare(tmp_path / "a", profile="smoke", world_models="memory", planners="astar", dqn=False,
                config={"protocol": {"estimates": 1, "episodes_per_level": 1}}, seed=3, report=False, progress=False)
    assert a.config.protocol.seed == 3 and a.config.protocol.estimates == 1
    assert len(list(a.episodes())) == 5
    cfg = load_config("smoke", None, {"protocol": {"estimates": 1, "episodes_per_level": 1, "seed": 3}})
    b = compare(tmp_path / "b", profile="smoke", world_models="memory", planners="astar", dqn=False, config=cfg,
                report=False, progress=False)
    assert _rows(a.out) == _rows(b.out)
    assert "--config" in json.loads((b.out / "run.json").read_text())["command"]


@pytest.mark.parametrize(("call", "error", "words"), [
    (lambda out: compare(out, profile="smoke", planners=["nope"], dqn=False, progress=False), PluginError,
     "unknown planner 'nope'"),
    (lambda out: compare(out, profile="nope"), ConfigError, "unknown profile"),
    (lambda out: compare(out, profile="smoke", planners=[], progress=False), UserError, "needs at least one"),
    (lambda out: compare(out, profile="smoke", ray_address="auto", dqn=False, planners="astar",
                         world_models="memory", progress=False), UserError, "--ray-address needs --executor ray"),
    (lambda out: evaluate_world_models(out, world_models="gan,gan", progress=False), UserError, "once"),
    (lambda out: benchmark(out, sizes="x", progress=False), UserError, "--sizes"),
    (lambda out: scaling_study(out, sizes="2", progress=False), UserError, "from 3 to 256"),
    (lambda out: train("nope"), UserError, "unknown training entry point 'nope'"),
    (lambda out: train("gan", seeds="0-x", out=str(out)), UserError, "--seeds"),
    (lambda out: train("gan", epochs=3), UserError, "unknown option(s) epochs"),
], ids=["planner", "profile", "empty", "ray", "eval", "bench", "scaling", "train", "train-seeds", "train-option"])
def test_mistakes_raise_the_project_errors_not_system_exit(call, error, words, tmp_path):
    with pytest.raises(error) as caught:
        call(tmp_path / "out")
    assert words in str(caught.value)
    assert not (tmp_path / "out" / "results.sqlite").exists()


def test_train_runs_the_registered_entry_point(tmp_path):
    train("unet", profile="smoke", seeds="1", steps=2, out=str(tmp_path), device="cpu")
    assert json.loads((tmp_path / "seed-1.json").read_text())["steps_done"] == 2


def test_the_package_exports_the_library_lazily():
    assert prism_plan.compare is compare
    assert prism_plan.evaluate_world_models is evaluate_world_models
    assert prism_plan.benchmark is benchmark and prism_plan.scaling_study is scaling_study
    assert {"compare", "Comparison", "train", "World"} <= set(dir(prism_plan))
    with pytest.raises(AttributeError):
        prism_plan.no_such_name  # noqa: B018
