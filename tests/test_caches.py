"""Compiled artefacts go to the user cache directory (prism_plan.caches), kernels warm with a notice."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import time

import platformdirs
import pytest

from prism_plan.runs import prewarm

PROBE = "import planners, numba, os; print(numba.config.CACHE_DIR); print(os.environ['NUMBA_CACHE_DIR'])"


def _cache_dirs(**env: str) -> list[str]:
    base = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PRISM_PLAN_CACHE_DIR")}
    out = subprocess.run([sys.executable, "-c", PROBE], env={**base, **env}, check=True,
                         capture_output=True, text=True)
    return out.stdout.split()


def test_numba_caches_under_the_user_cache_dir():
    expected = os.path.join(platformdirs.user_cache_dir("prism-plan", appauthor=False), "numba")
    assert _cache_dirs() == [expected, expected]


def test_a_cache_dir_the_user_set_is_kept(tmp_path):
    assert _cache_dirs(NUMBA_CACHE_DIR=str(tmp_path / "mine")) == [str(tmp_path / "mine")] * 2
    assert _cache_dirs(PRISM_PLAN_CACHE_DIR=str(tmp_path / "pp")) == [str(tmp_path / "pp" / "numba")] * 2


@pytest.mark.slow
def test_kernels_compile_into_the_cache_dir_not_the_source_tree(tmp_path):
    import planners

    source_cache = os.path.join(os.path.dirname(planners.__file__), "__pycache__")
    before = set(os.listdir(source_cache)) if os.path.isdir(source_cache) else set()
    code = ("import numpy as np; from planners import gridsearch as g; "
            "t = np.zeros((3, 3), np.int64); c = np.zeros(25); "
            "g.fill_costs(t, np.array([1.0, 1.0, 3.0, 1.0, np.inf]), c)")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    subprocess.run([sys.executable, "-c", code], env={**env, "PRISM_PLAN_CACHE_DIR": str(tmp_path)}, check=True)
    written = sorted(p.name for p in (tmp_path / "numba").rglob("*") if p.is_file())
    assert any(n.startswith("gridsearch.fill_costs") and n.endswith(".nbi") for n in written), written
    after = set(os.listdir(source_cache)) if os.path.isdir(source_cache) else set()
    assert not {n for n in after - before if n.endswith((".nbi", ".nbc"))}


def test_a_slow_warm_up_prints_a_progress_line(monkeypatch):
    from prism_plan.runs import harness

    built = []
    monkeypatch.setattr(prewarm, "NOTICE_AFTER_S", 0.05)
    monkeypatch.setattr(harness, "build", lambda kind, name, config, estimate: (time.sleep(0.2), built.append(name)))
    stream = io.StringIO()
    spent = prewarm.warm_planners(["astar", "astar", "dstar-lite"], None, stream=stream)
    assert built == ["astar", "dstar-lite"] and spent >= 0.4
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("compiling planner kernels for astar, dstar-lite (a first run only")
    assert lines[1].startswith("planner kernels ready in ")


def test_a_fast_warm_up_prints_nothing(monkeypatch):
    from prism_plan.runs import harness

    monkeypatch.setattr(harness, "build", lambda *a: None)
    stream = io.StringIO()
    prewarm.warm_planners(["astar"], None, stream=stream)
    assert stream.getvalue() == ""
