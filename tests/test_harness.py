"""The compare harness end to end: determinism, worker counts, resume after SIGKILL."""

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

TIMING = {"wall_time_s", "plan_time_s", "model_time_s"}


def compare(out: Path, *args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "prism_plan", "compare", "--no-dqn", "--no-report", "--out", str(out), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def rows(out: Path) -> list[tuple]:
    db = sqlite3.connect(out / "results.sqlite")
    db.row_factory = sqlite3.Row
    data = [tuple((k, r[k]) for k in r.keys() if k not in TIMING)
            for r in db.execute("SELECT * FROM episodes ORDER BY condition, estimate, randomness, episode")]
    db.close()
    return data


SMALL = ["--world-models", "memory,centre-prior", "--planners", "astar", "--profile", "smoke"]


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "run"
    res = compare(out, *SMALL, "--workers", "1")
    assert res.returncode == 0, res.stderr
    return out


def test_run_folder_has_database_config_and_summary(reference_run):
    assert {p.name for p in reference_run.iterdir()} >= {"results.sqlite", "config.toml", "summary.json", "run.json"}
    summary = json.loads((reference_run / "summary.json").read_text())
    cond = summary["conditions"]["memory+astar"]
    assert set(cond["by_randomness"]) == {"0.0", "0.25", "0.5", "0.75", "1.0"}
    assert len(cond["estimates"]) == 2  # the smoke profile's estimates
    for m in ("success_rate", "steps_all", "steps_success", "excess_path"):
        assert set(cond["overall"][m]) >= {"mean", "sd"}
    assert len(rows(reference_run)) == 2 * 2 * 5 * 4


def test_two_worker_run_equals_one_worker_run(reference_run, tmp_path):
    res = compare(tmp_path / "w2", *SMALL, "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert rows(tmp_path / "w2") == rows(reference_run)


def test_conditions_run_alone_give_the_same_episodes(reference_run, tmp_path):
    res = compare(tmp_path / "alone", "--world-models", "memory", "--planners", "astar", "--profile", "smoke")
    assert res.returncode == 0, res.stderr
    mine = rows(tmp_path / "alone")
    assert mine == [r for r in rows(reference_run) if dict(r)["condition"] == "memory+astar"]


def test_rerun_of_a_finished_folder_adds_nothing(reference_run):
    before = rows(reference_run)
    res = compare(reference_run, *SMALL, "--workers", "1")
    assert res.returncode == 0, res.stderr
    assert rows(reference_run) == before


def test_resume_after_sigkill_equals_an_uninterrupted_run(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[protocol]\nepisodes_per_level = 60\nestimates = 3\nchunk_size = 3\n")
    args = ["--world-models", "memory,centre-prior", "--planners", "astar", "--config", str(cfg), "--workers", "1"]
    full = tmp_path / "full"
    assert compare(full, *args).returncode == 0
    total = len(rows(full))

    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "prism_plan", "compare", "--no-dqn", "--no-report", "--out", str(killed), *args]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    db_path = killed / "results.sqlite"
    deadline = time.time() + 120
    stored = 0
    while time.time() < deadline and proc.poll() is None:
        if db_path.exists():
            try:
                db = sqlite3.connect(db_path, timeout=1)
                stored = db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
                db.close()
            except sqlite3.Error:
                stored = 0
            if stored >= total // 4:
                break
        time.sleep(0.02)
    if proc.poll() is not None:
        pytest.fail("the run finished before it could be killed; make it longer")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = len(rows(killed))
    assert 0 < partial < total
    res = compare(killed, *args)
    assert res.returncode == 0, res.stderr
    assert rows(killed) == rows(full)
    s_full = json.loads((full / "summary.json").read_text())["conditions"]
    s_killed = json.loads((killed / "summary.json").read_text())["conditions"]
    for cond in s_full:
        assert s_full[cond]["overall"] == s_killed[cond]["overall"]


def test_a_different_configuration_is_refused_in_the_same_folder(reference_run):
    res = compare(reference_run, *SMALL, "--seed", "7")
    assert res.returncode == 2 and "another configuration" in res.stderr and "protocol.seed" in res.stderr


def test_episodes_from_other_checkpoints_are_refused_or_rerun(tmp_path):
    """Swapping a checkpoint under a run folder never mixes old and new episodes silently."""
    import shutil

    from worldmodels.gan.checkpoints import SHIPPED_DIR

    ckpts = tmp_path / "ckpts"
    ckpts.mkdir()
    for seed in (1, 2):
        for ext in ("safetensors", "json"):
            shutil.copy(SHIPPED_DIR / f"seed-{seed}.{ext}", ckpts / f"seed-{seed}.{ext}")
    cfg = tmp_path / "gan.toml"
    cfg.write_text(f'[gan]\ncheckpoint_dir = "{ckpts}"\n')
    out = tmp_path / "run"
    args = ["--world-models", "gan", "--planners", "astar", "--profile", "smoke", "--workers", "1",
            "--config", str(cfg)]
    assert compare(out, *args).returncode == 0
    before = rows(out)
    first = json.loads((out / "summary.json").read_text())["provenance"]["gan+astar"]
    assert first["0"]["world_model"]["checkpoint"].endswith("/seed-1.safetensors")
    assert first["0"]["world_model"]["family"] == "GAN generator"
    assert first["0"]["world_model"]["sha256"] != first["1"]["world_model"]["sha256"]

    # Retrain checkpoint 1 (here: replace it by checkpoint 2's weights).
    for ext in ("safetensors", "json"):
        shutil.copy(ckpts / f"seed-2.{ext}", ckpts / f"seed-1.{ext}")
    res = compare(out, *args)
    assert res.returncode == 2
    assert "gan+astar estimate 0 (20 episodes)" in res.stderr and "--rerun-stale" in res.stderr
    assert "estimate 1" not in res.stderr
    assert "Traceback" not in res.stderr
    assert rows(out) == before  # refused: nothing changed
    rep = subprocess.run([sys.executable, "-m", "prism_plan", "report", str(out)], capture_output=True, text=True,
                         timeout=240)
    assert rep.returncode == 0, rep.stderr
    page = (out / "index.html").read_text()
    assert 'id="made-from"' in page and "no longer match" in page

    res = compare(out, *args, "--rerun-stale")
    assert res.returncode == 0, res.stderr
    assert "discarded 20 episodes" in res.stderr
    after = rows(out)
    assert len(after) == len(before)
    est = [dict(r)["estimate"] for r in before]
    old0 = [r for r, e in zip(before, est) if e == 0]
    new0 = [r for r in after if dict(r)["estimate"] == 0]
    assert [r for r, e in zip(before, est) if e == 1] == [r for r in after if dict(r)["estimate"] == 1]
    assert new0 != old0  # estimate 0 was rerun with the other weights
    prov = json.loads((out / "summary.json").read_text())["provenance"]["gan+astar"]
    assert prov["0"]["world_model"]["sha256"] == prov["1"]["world_model"]["sha256"]
    assert compare(out, *args).returncode == 0  # consistent again: a plain rerun is accepted


def test_wall_time_counts_overlapping_sessions_once(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from prism_plan.runs.folder import covered_seconds, update_run_info

    assert covered_seconds([[0, 10], [5, 15], [20, 25], [21, 22]]) == 20
    assert covered_seconds([]) == 0

    def add(previous):
        return previous | {"sessions": previous.get("sessions", 0) + 1}

    with ThreadPoolExecutor(8) as pool:  # sessions finishing together: none is lost
        list(pool.map(lambda _: update_run_info(tmp_path, add), range(32)))
    assert json.loads((tmp_path / "run.json").read_text())["sessions"] == 32


def test_run_json_records_each_session(reference_run):
    info = json.loads((reference_run / "run.json").read_text())
    assert len(info["intervals"]) == info["sessions"] >= 1
    assert info["wall_time_s"] <= info["finished"] - info["started"] + 1e-6


def test_the_database_has_a_schema_version_and_an_old_one_is_migrated(tmp_path):
    import sqlite3

    from prism_plan.runs.store import SCHEMA_VERSION, ResultsStore

    old = tmp_path / "old.sqlite"
    with ResultsStore(old):
        pass
    con = sqlite3.connect(old)
    con.execute("PRAGMA user_version = 0")  # as prism-plan wrote it before the schema was versioned
    con.commit()
    con.close()
    with ResultsStore.open_existing(old):
        pass
    assert sqlite3.connect(old).execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION == 3
    newer = tmp_path / "newer.sqlite"
    con = sqlite3.connect(newer)
    con.execute("PRAGMA user_version = 99")
    con.commit()
    con.close()
    with pytest.raises(ValueError, match="newer prism-plan .schema 99"):
        ResultsStore.open_existing(newer)
    foreign = tmp_path / "foreign.sqlite"
    con = sqlite3.connect(foreign)
    con.execute("CREATE TABLE episodes (condition TEXT, steps INTEGER)")
    con.commit()
    con.close()
    with pytest.raises(ValueError, match="without the columns estimate, randomness"):
        ResultsStore.open_existing(foreign)
