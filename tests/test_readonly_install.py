"""A non-editable install into a read-only site-packages works and caches (issue 20, item 6).

Builds a wheel of this checkout, installs it (``--no-deps``) into a fresh venv that sees the
system site (``--system-site-packages``), makes the venv's site-packages read-only (``chmod -R a-w``
and, because root ignores permission bits, a read-only bind mount in a private mount namespace
via ``unshare -m``), then runs a small 32x32 episode with A* twice.  The compiled kernels must
land in the cache directory (``PRISM_PLAN_CACHE_DIR``), the second run must load them, and
nothing may appear under site-packages.  Minutes: run with ``-m install``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EPISODE = """
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import prism_plan, planners
from planners.astar import AStarPlanner
from prism_plan.runs.config import load_config
from prism_plan.contracts.interfaces import PluginContext
from prism_plan.episodes.navigation import run_episode
from prism_plan.core.worlds import generate_world
from worldmodels.memory_only import MemoryOnlyWorldModel
config = load_config("smoke", overrides={"world": {"size": 32}})
planner = AStarPlanner.from_context(PluginContext(config))  # warms the kernels: A* on 32x32 compiles
warm = time.perf_counter() - t0
w = generate_world(32, 0.5, np.random.default_rng(1))
r = run_episode(w, MemoryOnlyWorldModel(), planner, 0)
print(json.dumps({"file": prism_plan.__file__, "warm_s": warm, "steps": r.steps, "success": r.success,
                  "over_budget": r.failure_reasons.get("over-time-budget", 0), "calls": r.planner_calls}))
"""


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.mark.install
@pytest.mark.skipif(shutil.which("unshare") is None or os.geteuid() != 0, reason="needs root and unshare -m")
def test_a_read_only_install_runs_and_caches_outside_site_packages(tmp_path):
    wheels, venv, cache = tmp_path / "wheels", tmp_path / "venv", tmp_path / "cache"
    base = str(Path(sys.base_prefix) / "bin" / "python3")  # a venv's own old setuptools may lack bdist_wheel
    subprocess.run([base, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(wheels), str(ROOT)], check=True)
    subprocess.run([base, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    py = venv / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", *map(str, wheels.glob("*.whl"))],
                   check=True)
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    subprocess.run(["chmod", "-R", "a-w", str(site)], check=True)
    before = _files(site)
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    env["PRISM_PLAN_CACHE_DIR"] = str(cache)
    script = tmp_path / "episode.py"
    script.write_text(EPISODE)
    runs = []
    try:
        for _ in range(2):
            shell = (f"mount --bind {site} {site} && mount -o remount,bind,ro {site} && "
                     f"cd {tmp_path} && {py} {script}")
            out = subprocess.run(["unshare", "-m", "sh", "-c", shell], env=env, check=True,
                                 capture_output=True, text=True)
            runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
            if len(runs) == 1:
                cached = sorted(p.name for p in (cache / "numba").rglob("*.nbi"))
    finally:
        subprocess.run(["chmod", "-R", "u+w", str(site)], check=True)
    first, second = runs
    assert first["file"].startswith(str(site)), first  # the wheel's copy, not the checkout
    assert any(n.startswith("gridsearch.astar") for n in cached), cached
    assert any(n.startswith("dstar") for n in cached) or any(n.startswith("gridpacked") for n in cached)
    assert sorted(p.name for p in (cache / "numba").rglob("*.nbi")) == cached  # the second run only loaded
    assert _files(site) == before  # nothing written under site-packages
    assert first["steps"] == second["steps"] and first["over_budget"] == second["over_budget"] == 0
    assert second["warm_s"] < first["warm_s"]
    print(f"warm-up: first {first['warm_s']:.1f} s (compiles), second {second['warm_s']:.1f} s (cache)")
