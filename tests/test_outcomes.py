"""Planner outcomes: the reason keys the navigation loop really stores map onto one
vocabulary, and the terminal summary and the report show failure rates and flag the
conditions that mostly fell back to exploration."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner
from plugin_dist import make_plugin_dist

from prism_plan.episodes import outcomes
from prism_plan.contracts import registry
from prism_plan.cli import main

BAD_PLANNERS = """
import time
from planners.astar import AStarPlanner

class Raises:
    '''Raises on every call.'''
    def plan(self, tiles, start, goal, costs):
        raise RuntimeError("broken on purpose")

class Teleports:
    '''Returns something that is not a path at all (invalid).'''
    def plan(self, tiles, start, goal, costs):
        return "straight to the goal"

class Gives:
    '''Never finds a path.'''
    def plan(self, tiles, start, goal, costs):
        return None

class SlowOnce(AStarPlanner):
    '''A*, but its first call of every episode overruns the time budget.'''
    def seed(self, seed):
        self.first = True
    def plan(self, tiles, start, goal, costs):
        if getattr(self, "first", True):
            self.first = False
            t = time.thread_time()
            while time.thread_time() - t < 0.06:  # CPU seconds: the budget's clock
                pass
        return super().plan(tiles, start, goal, costs)
"""
PLANNERS = {"raises": "Raises", "teleports": "Teleports", "gives-up": "Gives", "slow-once": "SlowOnce"}
EXPECTED = {  # condition -> (the outcome of its calls, whether it mostly fell back: None = as its moves say)
    "memory+raises": (outcomes.EXCEPTION, True),
    "memory+teleports": (outcomes.INVALID_PATH, True),
    "memory+gives-up": (outcomes.NO_PATH, True),
    "memory+slow-once": (outcomes.OVER_BUDGET, None),
    "memory+astar": (None, None),
}


def flagged_by_moves(run_dir: Path) -> set[str]:
    """The conditions whose exploration fallback made more than half of the moves (the one definition)."""
    conditions = json.loads((run_dir / "summary.json").read_text())["conditions"]
    flagged = {c for c in EXPECTED if conditions[c]["diagnostics"]["fallback_step_share"] > outcomes.MOSTLY_FALLBACK}
    assert flagged >= {c for c, (_, mostly) in EXPECTED.items() if mostly}
    return flagged


@pytest.mark.parametrize(("calls", "no_move", "share", "flagged"), [
    (3277, 0, 0.851, True),     # memory+astar on a quick run: no call failed, yet 85 % of moves explored
    (3277, 2794, 0.853, True),  # memory+astar-risk: calls answered "no path", as many moves explored
    (1000, 900, 0.30, False),   # most calls gave no move, but most moves were planned
    (0, 0, 1.0, True),          # never called its planner: every move explored
], ids=["no-goal-steps", "no-path-calls", "calls-not-moves", "never-called"])
def test_one_definition_of_mostly_fell_back_counts_moves(calls, no_move, share, flagged):
    r = outcomes.rates({"planner_calls": calls, "failure_reasons": {"no-path": no_move},
                        "fallback_step_share": share}, "planner")
    assert r["mostly_fallback"] is flagged
    assert outcomes.describe(r).startswith(f"{100 * share:.1f} % of moves by the exploration fallback")
    assert outcomes.rates({"planner_calls": 0, "fallback_step_share": share}, "policy")["mostly_fallback"] is False


@pytest.fixture(scope="module")
def bad_run(tmp_path_factory) -> tuple[Path, str, str]:
    """A smoke compare of memory x {astar and four misbehaving planners}: (folder, stdout, stderr)."""
    root = tmp_path_factory.mktemp("outcomes")
    site = make_plugin_dist(root / "site", "bad-planners", "bad_planners", BAD_PLANNERS,
                            {"prism_plan.planners": {n: f"bad_planners:{c}" for n, c in PLANNERS.items()}})
    (root / "limit.toml").write_text("[navigation]\nplanner_time_limit_s = 0.05\n"
                                     "[protocol]\nrandomness_levels = [0.5, 1.0]\nestimates = 2\n")
    mp = pytest.MonkeyPatch()
    mp.syspath_prepend(str(site))
    registry.clear_cache()
    try:
        out = root / "run"
        result = CliRunner().invoke(main, [
            "compare", "--profile", "smoke", "--no-dqn", "--world-models", "memory",
            "--planners", "astar," + ",".join(PLANNERS), "--config", str(root / "limit.toml"),
            "--workers", "1", "--out", str(out)])
        assert result.exit_code == 0, result.output + result.stderr
    finally:
        mp.undo()
        registry.clear_cache()
    return out, result.stdout, result.stderr


def test_every_stored_reason_key_has_its_outcome(bad_run):
    conditions = json.loads((bad_run[0] / "summary.json").read_text())["conditions"]
    for cond, (expected, _) in EXPECTED.items():
        d = conditions[cond]["diagnostics"]
        t = outcomes.tally(d["failure_reasons"])
        assert set(t["counts"]) == set(outcomes.OUTCOMES), d["failure_reasons"]  # no unknown key
        if expected is None:
            assert sum(t["counts"][o] for o in outcomes.FAILURES) == 0
        elif expected == outcomes.OVER_BUDGET:
            assert 0 < t["counts"][expected] < d["planner_calls"]
        else:  # a call stalled by the machine's load may read as over budget instead
            assert t["counts"][expected] + t["counts"][outcomes.OVER_BUDGET] == d["planner_calls"] > 0
            assert t["counts"][expected] >= 0.9 * d["planner_calls"]
    assert list(outcomes.tally(conditions["memory+raises"]["diagnostics"]["failure_reasons"])[
        "exception_types"]) == ["RuntimeError"]


def test_the_terminal_summary_shows_failure_rates_and_warns(bad_run):
    _, stdout, stderr = bad_run
    lines = {line.split()[0]: line for line in stdout.splitlines() if line.startswith("memory+")}
    assert re.search(r"100\.0 %\s+100\.0 %$", lines["memory+raises"])
    assert re.search(r"100\.0 %\s+100\.0 %$", lines["memory+teleports"])
    assert re.search(r"0\.0 %\s+100\.0 %$", lines["memory+gives-up"])
    assert re.search(r"0\.0 %\s+0\.0 %$", lines["memory+astar"])
    warned = set(re.findall(r"^warning: (\S+) mostly fell back to exploration", stderr, re.MULTILINE))
    assert warned == flagged_by_moves(bad_run[0])
    assert "exception (RuntimeError)" in stderr
    budget_line = next(line for line in stdout.splitlines() if line.startswith("planner budget:"))
    over = re.fullmatch(r"planner budget: 0\.05 CPU s per call; (\d+) of [\d,]+ calls over it: memory\+slow-once (\d+)",
                        budget_line)
    assert over and over[1] == over[2] and int(over[1]) > 0, budget_line


def test_table_3_and_the_diagnostics_flag_the_same_conditions(bad_run):
    page = (bad_run[0] / "index.html").read_text(encoding="utf-8")
    warning = page[page.index('id="fallback-warning"'):]
    warning = warning[:warning.index("</div>")]
    flagged = set(re.findall(r'<code class="cid">([^<]+)</code>', warning))
    assert flagged == flagged_by_moves(bad_run[0])
    table3 = page[page.index('id="table3-table"'):page.index("</table>", page.index('id="table3-table"'))]
    assert table3.count('class="fallback"') == len(flagged)
    assert "Planner failures (%)" in table3
    diagnostics = page[page.index('id="diagnostics-table"'):]
    assert all(h in diagnostics for h in ("No path", "Invalid path", "Exception", "Over budget", "Blocked move"))
    assert "RuntimeError" in diagnostics


@pytest.mark.parametrize("key, name", [
    ("no-path", outcomes.NO_PATH), ("invalid-path", outcomes.INVALID_PATH),
    ("exception:ValueError", outcomes.EXCEPTION), ("over-time-budget", outcomes.OVER_BUDGET),
    ("move-into-wall", outcomes.BLOCKED_MOVE), ("something-new", "something new"),
], ids=lambda v: str(v))
def test_reason_keys_read_as_outcomes(key, name):
    assert outcomes.outcome(key) == name
