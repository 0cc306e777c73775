"""OMPL on counts (``[ompl] termination = "iterations"``, the default): rows that no load or resume can move.

Real ``prism-plan compare`` runs (smoke profile, memory x RRT* and PRM) compared by the golden
digest over (condition, estimate, randomness, episode, seeds, success, steps, path): one idle, one
with CPU burners (two per core), and one SIGKILLed midway and resumed into the same folder.
"""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cpu_load import cpu_burners

from planners.ompl import PRM, RRTstar
from planners.ompl.termination import Countdown
from planners.ompl_config import OMPLConfig
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.worlds import generate_world
from tests.golden.digest import digests
from worldmodels.memory_only import MemoryOnlyWorldModel

CONFIG = ("[protocol]\nrandomness_levels = [0.5, 1.0]\nestimates = 2\n"
          "[navigation]\nplanner_time_limit_s = 1000000.0\n")  # the planner budget lifted, as the golden runs
PLANNERS = "ompl-rrtstar,ompl-prm"
EPISODES = 2 * 2 * 2 * 4  # conditions x estimates x levels x smoke episodes per level


def _command(out: Path, config: Path) -> list[str]:
    return [sys.executable, "-m", "prism_plan", "compare", "--profile", "smoke", "--no-dqn",
            "--world-models", "memory", "--planners", PLANNERS, "--config", str(config),
            "--workers", "1", "--no-report", "--out", str(out)]


def _run(out: Path, config: Path) -> dict[str, str]:
    subprocess.run(_command(out, config), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return digests(out / "results.sqlite")


def _stored(db: Path) -> int:
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1)
        try:
            return con.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:
        return 0


@pytest.fixture(scope="module")
def config(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("ompl-config") / "c.toml"
    path.write_text(CONFIG)
    return path


@pytest.fixture(scope="module")
def idle(tmp_path_factory, config) -> dict[str, str]:
    return _run(tmp_path_factory.mktemp("idle") / "run", config)


@pytest.mark.slow
def test_a_loaded_machine_stores_the_rows_of_an_idle_one(idle, config, tmp_path):
    with cpu_burners():
        loaded = _run(tmp_path / "loaded", config)
    assert set(idle) == {"*", "memory+ompl-rrtstar", "memory+ompl-prm"}
    assert loaded == idle


@pytest.mark.slow
def test_a_killed_and_resumed_run_equals_an_uninterrupted_one(idle, config, tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen(_command(out, config), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while _stored(out / "results.sqlite") == 0 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    kept = _stored(out / "results.sqlite")
    assert 0 < kept < EPISODES, f"the kill came too late or too early: {kept} of {EPISODES} stored"
    assert _run(out, config) == idle


def _rows(planner_cls, config: OMPLConfig, n: int = 6) -> list[tuple]:
    planner = planner_cls(config)
    rng = np.random.default_rng(11)
    out = []
    for e in range(n):
        w = generate_world(10, (0.25, 1.0)[e % 2], rng)
        r = run_episode(w, MemoryOnlyWorldModel(), planner.for_episode(e), e)
        out.append((r.success, r.steps, tuple(r.path)))
    return out


@pytest.mark.parametrize("planner_cls", [RRTstar, PRM], ids=["rrtstar", "prm"])
def test_counts_decide_and_time_stays_available(planner_cls):
    counted = OMPLConfig()
    assert counted.termination == "iterations"
    assert _rows(planner_cls, counted) == _rows(planner_cls, counted)
    # Fewer counts are less work: a one-check round gives other paths somewhere, or the same ones.
    timed = _rows(planner_cls, OMPLConfig(termination="time"))
    assert all(success for success, *_ in timed)


def test_the_countdown_counts_its_evaluations():
    c = Countdown(3)
    ptc = c.condition()
    assert [bool(ptc()) for _ in range(5)] == [False, False, False, True, True] and c.used == 5


def test_a_bad_termination_is_refused():
    with pytest.raises(ValueError, match="ompl.termination = 'clock'; accepted: iterations, time"):
        OMPLConfig(termination="clock")
    with pytest.raises(ValueError, match="ompl.optimizing_iterations must be >= 0"):
        OMPLConfig(optimizing_iterations=-1)
