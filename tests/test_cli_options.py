"""Command-line consistency: help on every option, one --profile choice and one --device
default everywhere, broken plug-ins flagged by `list --check` and skipped by a default compare,
duplicate names run once."""

from __future__ import annotations

import json

import click
import pytest
from click.testing import CliRunner
from plugin_dist import make_plugin_dist

from prism_plan.contracts import registry
from prism_plan.cli import main
from prism_plan.api.parts import select_names as _names
from prism_plan.runs.config import PROFILE_NAMES


def _commands(cmd: click.Command, path: tuple[str, ...] = ("prism-plan",)):
    if isinstance(cmd, click.Group):
        ctx = click.Context(cmd)
        for name in cmd.list_commands(ctx):
            yield from _commands(cmd.get_command(ctx, name), (*path, name))
    else:
        yield " ".join(path), cmd


COMMANDS = dict(_commands(main))


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_option_has_help_and_shared_options_agree(name):
    options = [p for p in COMMANDS[name].params if isinstance(p, click.Option) and not p.hidden]
    assert [o.opts for o in options if not o.help] == []
    for o in options:
        if o.name == "profile":
            assert isinstance(o.type, click.Choice) and list(o.type.choices) == list(PROFILE_NAMES)
            assert o.default == "paper"
        if o.name == "device":
            assert o.default == "auto"


def test_the_commands_a_researcher_starts_with_are_all_there():
    assert {"prism-plan compare", "prism-plan report", "prism-plan list"} <= set(COMMANDS)


@pytest.fixture()
def broken_plugin(tmp_path, monkeypatch):
    site = make_plugin_dist(tmp_path / "site", "broken-dist", "broken_mod", "raise ImportError('needs libfoo')\n",
                            {"prism_plan.planners": {"broken": "broken_mod:Planner"}})
    monkeypatch.syspath_prepend(str(site))
    registry.clear_cache()
    yield
    registry.clear_cache()


def test_list_check_flags_a_plugin_that_fails_to_load(broken_plugin):
    plain = CliRunner().invoke(main, ["list"])  # metadata only: listed, not imported, so not judged
    assert plain.exit_code == 0 and "BROKEN" not in plain.stdout and "broken_mod:Planner" in plain.stdout
    assert "list --check" in plain.stderr
    result = CliRunner().invoke(main, ["list", "--check"])
    assert result.exit_code == 0, result.output
    line = next(line for line in result.stdout.splitlines() if line.strip().startswith("broken"))
    assert "BROKEN" in line and "needs libfoo" in line and "broken-dist" in line
    astar = next(line for line in result.stdout.splitlines() if line.strip().startswith("astar "))
    assert "BROKEN" not in astar
    assert "1 plug-in fails to load: planner 'broken'" in result.stderr


def test_the_default_matrix_skips_a_broken_plugin_and_names_it(broken_plugin, capsys):
    names = _names("--planners", None, "planner")
    err = capsys.readouterr().err
    assert "broken" not in names and "astar" in names
    assert "skipping planner 'broken'" in err and "needs libfoo" in err


def test_a_broken_plugin_named_explicitly_is_an_error(broken_plugin, tmp_path):
    result = CliRunner().invoke(main, ["compare", "--profile", "smoke", "--no-dqn", "--world-models", "memory",
                                       "--planners", "broken", "--out", str(tmp_path / "r")])
    assert result.exit_code == 2 and "needs libfoo" in result.stderr
    assert not (tmp_path / "r").exists()


def test_a_name_listed_twice_runs_once_and_the_header_counts_what_runs(tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(main, ["compare", "--profile", "smoke", "--no-dqn", "--no-report", "--workers", "1",
                                       "--world-models", "memory,memory", "--planners", "astar,astar",
                                       "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "1 conditions x" in result.stderr or "1 condition x" in result.stderr
    assert "--world-models lists memory more than once" in result.stderr
    assert list(json.loads((out / "summary.json").read_text())["conditions"]) == ["memory+astar"]
