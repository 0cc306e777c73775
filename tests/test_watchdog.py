"""The planner watchdog's deadline cannot be lost: an alarm that fires inside a weakref callback
(where Python prints "Exception ignored" and drops the exception) is followed by another, so a
planner that then hangs is still stopped at the deadline, not only after it returns."""

from __future__ import annotations

import json
import time
import weakref

import pytest
from plugin_dist import make_plugin_dist
from test_user_mistakes import prism

from prism_plan.episodes.watchdog import TimeLimitExceeded, time_limit


class _Box:
    pass


def _trap_the_alarm(seconds: float) -> None:
    """Drop an object whose weakref callback is still running when the alarm fires."""
    box = _Box()
    ref = weakref.ref(box, lambda _: time.sleep(seconds))
    del box  # the callback runs now, and any exception raised in it is swallowed
    assert ref() is None


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_an_alarm_swallowed_by_a_weakref_callback_is_not_lost():
    t0 = time.perf_counter()
    with pytest.raises(TimeLimitExceeded), time_limit(0.2):
        _trap_the_alarm(0.5)  # the first alarm fires in here, and is lost
        while time.perf_counter() - t0 < 10:  # a planner that hangs afterwards (an interruptible wait)
            time.sleep(0.05)
    assert time.perf_counter() - t0 < 3


def test_no_alarm_outlives_its_block():
    with time_limit(0.05):
        pass
    time.sleep(0.3)  # a stray repeat alarm would raise here


#: A planner whose first call of every episode loses the watchdog's alarm in a weakref callback and
#: then hangs; its later calls are A*'s.
HANGING_CODE = """
import json
import time
import weakref

from planners.astar import AStarPlanner


class _Box:
    pass


class TrapThenHang(AStarPlanner):
    def seed(self, seed):
        self.first = True

    def plan(self, tiles, start, goal, costs=None):
        if getattr(self, "first", True):
            self.first = False
            box = _Box()
            ref = weakref.ref(box, lambda _: time.sleep(3.0))
            del box
            time.sleep(3600)
        return super().plan(tiles, start, goal, costs)
"""


def test_compare_stops_a_hanging_planner_whose_first_alarm_was_lost(tmp_path):
    site = make_plugin_dist(tmp_path / "site", "hanging-planners", "hanging_planners", HANGING_CODE,
                            {"prism_plan.planners": {"trap-then-hang": "hanging_planners:TrapThenHang"}})
    # 0.05 CPU s: the wall-clock hang guard (20x) fires at 1 s, inside the 3 s weakref callback.
    (tmp_path / "c.toml").write_text("[navigation]\nplanner_time_limit_s = 0.05\n[protocol]\n"
                                     "randomness_levels = [0.0]\nestimates = 1\nepisodes_per_level = 2\n")
    out = tmp_path / "run"
    res = prism(["compare", "--profile", "smoke", "--no-dqn", "--world-models", "memory", "--planners",
                 "trap-then-hang", "--config", str(tmp_path / "c.toml"), "--workers", "1", "--no-report",
                 "--out", str(out)], tmp_path, site, timeout=90)
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    reasons = summary["conditions"]["memory+trap-then-hang"]["diagnostics"]["failure_reasons"]
    assert reasons.get("over-time-budget") == 2, reasons  # the first call of each of the 2 episodes
