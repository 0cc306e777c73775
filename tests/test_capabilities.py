"""What runs where, in process: the size, world-source and connectivity hooks, and the refusal rules."""

from __future__ import annotations

from pathlib import Path

import pytest

from prism_plan.runs.capabilities import refusal, refusals, refused_conditions, runnable
from prism_plan.runs.config import load_config
from prism_plan.errors import UserError
from prism_plan.runs.harness import build_conditions

DATA = Path(__file__).parent / "data" / "movingai"


@pytest.fixture(scope="module")
def rooms8():
    """The 40x24 rooms map, 8-connected: a fixed map that no 10x10 network and no generator model fits."""
    return load_config(overrides={"world": {"source": "movingai", "map": str(DATA / "rooms.map"),
                                            "scenarios": str(DATA / "rooms.scen"), "connectivity": 8}})


@pytest.mark.parametrize("kind,name,reason", [
    ("worldmodel", "gan", "world model 'gan' does not run on 40x24 grids (the map rooms.map)"),
    ("worldmodel", "posterior", "world model 'posterior' runs only on world source(s) generated, not "
                                "[world] source = 'movingai'"),
    ("planner", "goal-commit", "planner 'goal-commit' supports connectivity 4 only, not [world] connectivity = 8"),
    ("policy", "dqn-memory", "policy 'dqn-memory' does not run on 40x24 grids"),
], ids=["size", "source", "connectivity", "policy-size"])
def test_a_plugin_that_cannot_run_on_the_worlds_gets_its_reason(rooms8, kind, name, reason):
    assert reason in refusal(kind, name, rooms8)


@pytest.mark.parametrize("kind,name", [("worldmodel", "memory"), ("worldmodel", "centre-prior"),
                                       ("worldmodel", "unet"), ("planner", "astar"), ("planner", "dstar-lite")])
def test_size_agnostic_plugins_with_8_connectivity_run_on_the_map(rooms8, kind, name):
    assert refusal(kind, name, rooms8) is None


def test_on_the_papers_worlds_nothing_is_refused():
    paper = load_config()
    conditions = build_conditions(["gan", "posterior", "memory"], ["astar", "goal-commit"], ["dqn-gan"])
    assert refusals(conditions, paper) == {}
    assert runnable(conditions, paper, {}, pytest.fail) == conditions


def test_default_selections_that_cannot_run_are_skipped_with_one_warning_each(rooms8):
    conditions = build_conditions(["memory", "gan", "posterior"], ["astar", "goal-commit"], ["dqn-memory"])
    refused = refusals(conditions, rooms8)
    assert set(refused) == {("worldmodel", "gan"), ("worldmodel", "posterior"), ("planner", "goal-commit"),
                            ("policy", "dqn-memory")}
    assert {c.id for c in refused_conditions(conditions, refused)} == {c.id for c in conditions} - {"memory+astar"}
    warnings: list[str] = []
    kept = runnable(conditions, rooms8, {}, warnings.append)
    assert [c.id for c in kept] == ["memory+astar"]
    assert len(warnings) == len(refused) and all(w.startswith("warning: skipping ") for w in warnings)


@pytest.mark.parametrize("named,needle", [
    ({"worldmodel": ["gan"]}, "world model 'gan' does not run on 40x24"),
    ({"planner": ["goal-commit"]}, "planner 'goal-commit' supports connectivity 4 only"),
    ({"policy": ["dqn-gan"]}, "policy 'dqn-gan' (it reads the world model 'gan'"),
], ids=["world-model", "planner", "policy-through-its-world-model"])
def test_a_named_plugin_that_cannot_run_is_a_one_line_user_error(rooms8, named, needle):
    conditions = build_conditions(["memory", "gan"], ["astar", "goal-commit"], ["dqn-gan"])
    with pytest.raises(UserError) as err:
        runnable(conditions, rooms8, named, pytest.fail)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_when_nothing_can_run_the_error_lists_every_reason(rooms8):
    with pytest.raises(UserError, match=r"no condition can run on these worlds: .*'gan'.*'posterior'"):
        runnable(build_conditions(["gan", "posterior"], ["astar"], []), rooms8, {}, lambda _: None)
