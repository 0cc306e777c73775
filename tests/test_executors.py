"""Executors: local, processes and Ray give the same rows; dead drivers and dead workers are handled."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import pytest
from plugin_dist import make_plugin_dist

from prism_plan.contracts import registry
from prism_plan.runs.config import load_config
from prism_plan.errors import UserError
from prism_plan.runs.executors import LocalExecutor, open_executor
from prism_plan.runs.harness import execute
from prism_plan.runs.harness import WorkUnit, build_conditions
from prism_plan.runs.store import ResultsStore

TIMING = {"wall_time_s", "plan_time_s", "model_time_s"}

#: A planner that is slow on purpose (so a unit is still running when something is killed)
#: and logs "pid agent-seed" at every episode start (so a test sees which process ran what).
SLOW_CODE = """
import os
import time

from planners.astar import AStarPlanner


class SlowAStar(AStarPlanner):
    def seed(self, seed):
        with open(os.environ["PRISM_TEST_EPISODE_LOG"], "a") as f:
            f.write(f"{os.getpid()} {seed}\\n")

    def plan(self, tiles, start, goal, costs=None):
        time.sleep(float(os.environ.get("PRISM_TEST_PLAN_SLEEP", "0.01")))
        return super().plan(tiles, start, goal, costs)
"""


@pytest.fixture(scope="module")
def slow_planner(tmp_path_factory) -> Path:
    """The slow planner installed on a path that this process, its children and Ray workers see."""
    root = tmp_path_factory.mktemp("slow")
    site = make_plugin_dist(root / "site", "slow-planners", "slow_planners", SLOW_CODE,
                            {"prism_plan.planners": {"slow-astar": "slow_planners:SlowAStar"}})
    log = root / "episodes.log"
    log.touch()
    patch = pytest.MonkeyPatch()
    patch.syspath_prepend(str(site))
    patch.setenv("PYTHONPATH", os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]))
    patch.setenv("PRISM_TEST_EPISODE_LOG", str(log))
    registry.clear_cache()
    yield log
    patch.undo()
    registry.clear_cache()


@pytest.fixture(scope="module")
def ray_cluster(slow_planner) -> str:
    """A local Ray instance with 2 CPUs, started the way ``--executor ray`` starts one; its address."""
    ray = pytest.importorskip("ray")
    from prism_plan.runs.executors import RayExecutor

    pool = RayExecutor(2)
    assert ray.cluster_resources()["CPU"] == 2
    yield ray.get_runtime_context().gcs_address
    pool.shutdown()


def _units(config, planner: str = "slow-astar", world_model: str = "memory") -> list[WorkUnit]:
    (condition,) = build_conditions([world_model], [planner], [])
    proto = config.protocol
    return [WorkUnit(condition, e, float(level), tuple(range(i, min(i + proto.chunk_size, proto.episodes_per_level))))
            for e in range(proto.estimates) for level in proto.randomness_levels
            for i in range(0, proto.episodes_per_level, proto.chunk_size)]


def _collect(units, config, **kwargs) -> tuple[list[dict], Counter]:
    rows, deliveries = [], Counter()

    def on_rows(unit, unit_rows):
        deliveries[unit] += 1
        rows.extend(unit_rows)

    execute(units, config, 2, on_rows, **kwargs)
    return sorted(rows, key=lambda r: (r["condition"], r["estimate"], r["randomness"], r["episode"])), deliveries


def _plain(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


def _descendants(root: int) -> list[tuple[int, str]]:
    """(pid, command line) of every live descendant of ``root``."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                ppid = int(Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry))
    out, stack = [], [root]
    while stack:
        for pid in children.get(stack.pop(), []):
            stack.append(pid)
            try:
                out.append((pid, Path(f"/proc/{pid}/cmdline").read_text().replace("\0", " ").strip()))
            except OSError:
                pass
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_local_executor_runs_at_once_and_keeps_exceptions():
    ex = LocalExecutor()
    assert ex.submit(pow, 2, 10).result() == 1024
    fut = ex.submit(int, "x")
    assert fut.done() and isinstance(fut.exception(), ValueError)


@pytest.mark.parametrize(("name", "address", "message"), [
    ("threads", None, "unknown executor 'threads'; accepted: processes, local, ray"),
    ("local", "auto", "--ray-address needs --executor ray"),
], ids=["unknown-executor", "address-without-ray"])
def test_bad_executor_choices_say_what_is_accepted(name, address, message):
    with pytest.raises(UserError, match=message), open_executor(name, 2, address):
        pass


def test_without_ray_the_error_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(UserError, match=r'pip install -e "\.\[ray\]"'), open_executor("ray", 2):
        pass


def test_processes_pool_workers_exit_when_the_driver_is_killed(slow_planner, tmp_path):
    cfg = tmp_path / "long.toml"
    cfg.write_text("[protocol]\nepisodes_per_level = 40\nestimates = 1\nchunk_size = 40\n")
    cmd = [sys.executable, "-m", "prism_plan", "compare", "--no-dqn", "--no-report", "--world-models", "memory",
           "--planners", "slow-astar", "--config", str(cfg), "--executor", "processes", "--workers", "2",
           "--out", str(tmp_path / "run")]
    driver = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        workers: list[int] = []
        # Wait until both pool workers are inside a unit (each unit lasts seconds).
        while time.time() < deadline and driver.poll() is None:
            started = {int(line.split()[0]) for line in slow_planner.read_text().splitlines()}
            workers = [pid for pid, cmdline in _descendants(driver.pid) if "spawn_main" in cmdline]
            if len(started & set(workers)) >= 2:
                break
            time.sleep(0.05)
        assert driver.poll() is None and len(workers) >= 2, "the pool never got busy"
    finally:
        driver.kill()
        driver.wait()
    gone_by = time.time() + 5
    while time.time() < gone_by and any(_alive(p) for p in workers):
        time.sleep(0.05)
    left = [p for p in workers if _alive(p)]
    for pid in left:  # do not leave them behind if the assertion fails
        os.kill(pid, signal.SIGKILL)
    assert left == [], "pool workers outlived their driver mid-unit"


def test_ray_worker_killed_mid_unit_is_retried_once_with_the_same_rows(slow_planner, ray_cluster):
    config = load_config("smoke")
    units = _units(config)
    slow_planner.write_text("")
    local_rows, local_deliveries = _collect(units, config, executor="local")
    local_starts = len(slow_planner.read_text().splitlines())
    slow_planner.write_text("")
    # Ray is running (the fixture's instance): execute uses it and leaves it running.
    killed: list[int] = []

    def kill_one_busy_worker() -> None:
        deadline = time.time() + 120
        while time.time() < deadline and not killed:
            started = {int(line.split()[0]) for line in slow_planner.read_text().splitlines()}
            for pid, cmdline in _descendants(os.getpid()):
                if cmdline.startswith("ray::_ray_call") and pid in started:
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
            time.sleep(0.02)

    killer = threading.Thread(target=kill_one_busy_worker, daemon=True)
    killer.start()
    ray_rows, ray_deliveries = _collect(units, config, executor="ray")
    killer.join()
    starts = slow_planner.read_text().splitlines()
    assert killed, "no busy Ray worker was found to kill"
    assert any(line.split()[0] == str(killed[0]) for line in starts)
    assert len(starts) > local_starts == 40  # the killed unit's episodes started again elsewhere
    assert set(ray_deliveries.values()) == {1} and set(ray_deliveries) == set(units)  # each unit once
    assert set(local_deliveries.values()) == {1}
    assert _plain(ray_rows) == _plain(local_rows)


def _compare(out: Path, *args: str) -> list[str]:
    return [sys.executable, "-m", "prism_plan", "compare", "--no-dqn", "--no-report",
            "--world-models", "memory,centre-prior", "--planners", "astar", "--out", str(out), *args]


def _db_rows(path: Path) -> list[tuple]:
    db = sqlite3.connect(path)
    db.row_factory = sqlite3.Row
    data = [tuple((k, r[k]) for k in r.keys() if k not in TIMING)
            for r in db.execute("SELECT * FROM episodes ORDER BY condition, estimate, randomness, episode")]
    db.close()
    return data


def _stored(path: Path) -> int:
    try:
        db = sqlite3.connect(path, timeout=1)
        n = db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
        db.close()
        return n
    except sqlite3.Error:
        return 0


def test_ray_compare_killed_and_resumed_equals_a_local_run(tmp_path, ray_cluster):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[protocol]\nepisodes_per_level = 20\nestimates = 2\nchunk_size = 2\n")
    config = load_config("paper", cfg)
    units = [u for wm in ("memory", "centre-prior") for u in _units(config, "astar", wm)]
    local_rows, _ = _collect(units, config, executor="local")
    local = ResultsStore(tmp_path / "local.sqlite")
    local.write_episodes(dict(r) for r in local_rows)
    local.close()
    total = len(local_rows)

    out = tmp_path / "ray"
    args = ["--config", str(cfg), "--executor", "ray", "--ray-address", ray_cluster]
    driver = subprocess.Popen(_compare(out, *args), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 180
    while time.time() < deadline and driver.poll() is None and _stored(out / "results.sqlite") == 0:
        time.sleep(0.02)
    if driver.poll() is not None:
        pytest.fail("the Ray run ended before it could be killed; make it longer")
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    partial = _stored(out / "results.sqlite")
    assert 0 < partial < total

    res = subprocess.run(_compare(out, *args), capture_output=True, text=True, timeout=240, check=False)
    assert res.returncode == 0, res.stderr
    assert f"{partial} episodes already stored" in res.stderr and "executor ray" in res.stderr
    assert _db_rows(out / "results.sqlite") == _db_rows(tmp_path / "local.sqlite")
