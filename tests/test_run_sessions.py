"""run.json keeps every session of a run folder: recorded as it starts, updated as it ends,
an interrupted one (Ctrl-C: SIGINT to the command's process group) included."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from plugin_dist import make_plugin_dist

#: A* that takes 20 ms a call, so the run lasts long enough to be interrupted on any machine.
SLOW_CODE = """
import time

from planners.astar import AStarPlanner


class SlowAStar(AStarPlanner):
    def plan(self, tiles, start, goal, costs=None):
        time.sleep(0.02)
        return super().plan(tiles, start, goal, costs)
"""


def _stored(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        con = sqlite3.connect(db, timeout=1)
        try:
            return con.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def test_an_interrupted_and_resumed_run_records_both_sessions(tmp_path):
    site = make_plugin_dist(tmp_path / "site", "slow-planners", "slow_planners", SLOW_CODE,
                            {"prism_plan.planners": {"slow-astar": "slow_planners:SlowAStar"}})
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]))
    cfg = tmp_path / "c.toml"
    cfg.write_text("[protocol]\nepisodes_per_level = 10\nestimates = 2\nchunk_size = 2\n")
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "prism_plan", "compare", "--no-dqn", "--no-report", "--world-models", "memory",
           "--planners", "slow-astar", "--config", str(cfg), "--workers", "1", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    deadline = time.time() + 180
    while time.time() < deadline and proc.poll() is None and _stored(out / "results.sqlite") < 10:
        time.sleep(0.05)
    if proc.poll() is not None:
        pytest.fail("the run finished before it could be interrupted; make it longer")
    running = json.loads((out / "run.json").read_text())  # recorded as it started
    assert running["sessions"] == 1 and len(running["intervals"]) == 1
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "interrupted" in err, err
    first = json.loads((out / "run.json").read_text())
    assert first["sessions"] == 1
    ((a0, a1),) = first["intervals"]
    assert a1 > a0 and first["wall_time_s"] == pytest.approx(a1 - a0)
    partial = _stored(out / "results.sqlite")
    assert 10 <= partial < 100

    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False, env=env)
    assert res.returncode == 0, res.stderr
    info = json.loads((out / "run.json").read_text())
    assert info["sessions"] == 2 and info["intervals"][0] == [a0, a1]
    (b0, b1) = info["intervals"][1]
    assert a1 <= b0 < b1
    assert info["wall_time_s"] == pytest.approx((a1 - a0) + (b1 - b0))
    assert info["started"] == a0 and info["finished"] == b1
