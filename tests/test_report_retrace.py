"""The report's example episodes are drawn from what the store holds: the stored path, with sensing
and the world model recomputed along it (prism_plan.reporting.retrace).  No planner is called, so a
planner that never returns cannot hang the report; the end state equals the episode's own."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from plugin_dist import make_plugin_dist
from test_user_mistakes import prism

from prism_plan.runs.config import load_config
from prism_plan.runs.harness import build_conditions, replay
from prism_plan.reporting.retrace import retrace

CONDITIONS = {c.id: c for c in build_conditions(["memory", "gan", "no-memory"], ["astar"], ["dqn-gan"])}


@pytest.mark.parametrize("name, noise", [("memory+astar", 0.0), ("gan+astar", 0.0), ("no-memory+astar", 0.0),
                                         ("dqn-gan", 0.0), ("gan+astar", 0.3), ("memory+astar", 0.3)],
                         ids=lambda v: str(v))
def test_the_retraced_end_state_equals_the_episodes_own(name, noise):
    """Oracle: a replay with the planner (its recorded end state) against the retrace of its path."""
    config = load_config("smoke")
    config = replace(config, sensors=replace(config.sensors, noise_sd=noise),
                     navigation=replace(config.navigation, planner_time_limit_s=1e6))
    condition, compared = CONDITIONS[name], 0
    for randomness in (0.0, 1.0):
        for episode in range(2):
            _, result = replay(config, condition, 1, randomness, episode)
            got = retrace(config, condition, 1, randomness, episode, [list(p) for p in result.path])
            assert not got.note
            assert np.array_equal(got.memory, result.last_memory), (randomness, episode)
            assert np.array_equal(got.hypothesis, result.last_hypothesis), (randomness, episode)
            compared += 1
    assert compared == 4


def test_a_path_that_does_not_fit_the_world_is_drawn_without_memory():
    config = load_config("smoke")
    condition = CONDITIONS["memory+astar"]
    _, result = replay(config, condition, 0, 1.0, 0)
    path = [list(p) for p in result.path]
    jump = [path[0], [path[0][0] + 2, path[0][1]]]  # two cells in one step
    got = retrace(config, condition, 0, 1.0, 0, jump)
    assert got.memory is None and got.hypothesis is None and "does not fit" in got.note


#: Hangs for an hour on the first call of every episode (the watchdog stops it in compare).
SLEEPER_CODE = """
import time

from planners.astar import AStarPlanner


class FirstCallSleeps(AStarPlanner):
    def seed(self, seed):
        self.first = True

    def plan(self, tiles, start, goal, costs=None):
        if getattr(self, "first", True):
            self.first = False
            time.sleep(3600)
        return super().plan(tiles, start, goal, costs)
"""


def test_a_planner_that_never_returns_does_not_hang_the_report(tmp_path):
    site = make_plugin_dist(tmp_path / "site", "sleepy-planners", "sleepy_planners", SLEEPER_CODE,
                            {"prism_plan.planners": {"sleeps": "sleepy_planners:FirstCallSleeps"}})
    # 0.05 CPU s: the wall-clock hang guard (20x) stops each first call after 1 s.
    (tmp_path / "c.toml").write_text("[navigation]\nplanner_time_limit_s = 0.05\n[protocol]\n"
                                     "randomness_levels = [0.0, 1.0]\nestimates = 1\nepisodes_per_level = 2\n")
    out = tmp_path / "run"
    res = prism(["compare", "--profile", "smoke", "--no-dqn", "--world-models", "memory", "--planners", "sleeps",
                 "--config", str(tmp_path / "c.toml"), "--workers", "1", "--out", str(out)], tmp_path, site,
                timeout=150)
    assert res.returncode == 0, res.stderr
    assert "report:" in res.stderr and (out / "index.html").is_file()
    assert list((out / "figures").glob("episodes-*.png"))
    page = (out / "index.html").read_text(encoding="utf-8")
    assert "not replayed" not in page and "not shown" not in page  # memory and hypothesis drawn
    res = prism(["report", str(out)], tmp_path, site, timeout=150)
    assert res.returncode == 0, res.stderr
