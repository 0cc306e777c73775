"""Plug-ins that fail, seen through the real command line (``python -m prism_plan``) with a
throwaway installed distribution (tests/plugin_dist.py): what the user is told, and what still runs."""

from __future__ import annotations

import json

import pytest
from plugin_dist import make_plugin_dist
from test_user_mistakes import error_lines, prism

#: A world model that inherits the memory-only model (and its ``name = "memory"``) and raises at step 2.
SUBCLASS_CODE = """
from worldmodels.memory_only import MemoryOnlyWorldModel

class Fragile(MemoryOnlyWorldModel):
    '''Memory-only, but raises at the agent's second step.'''
    def predict(self, view, rng):
        if view.step == 2:
            raise ValueError("fragile on purpose")
        return super().predict(view, rng)
"""


@pytest.mark.parametrize("engine", ["lockstep", "sequential"])
def test_a_raising_world_model_is_named_as_registered_not_by_its_parent_class(engine, tmp_path):
    site = make_plugin_dist(tmp_path / "site", "fragile-models", "fragile_models", SUBCLASS_CODE,
                            {"prism_plan.worldmodels": {"fragile": "fragile_models:Fragile"}})
    res = prism(["compare", "--profile", "smoke", "--no-dqn", "--world-models", "fragile", "--planners", "astar",
                 "--engine", engine, "--workers", "1", "--no-report", "--out", str(tmp_path / "run")],
                tmp_path, site)
    assert res.returncode == 1, res.stderr
    (line,) = error_lines(res.stderr)
    assert "world model 'fragile' raised ValueError: fragile on purpose" in line, line
    assert "'memory'" not in line and "condition fragile+astar" in line


def test_bench_skips_an_installed_plugin_that_fails_to_import_when_nobody_named_it(tmp_path):
    """As compare does: a warning naming it, and the benchmark of every other planner to the end."""
    site = make_plugin_dist(tmp_path / "site", "broken-dist", "broken_mod", "raise ImportError('needs libfoo')\n",
                            {"prism_plan.planners": {"broken": "broken_mod:Planner"}})
    out = tmp_path / "bench"
    res = prism(["bench", "--profile", "quick", "--sizes", "10", "--worlds", "1", "--no-astar", "--out", str(out)],
                tmp_path, site)
    assert res.returncode == 0, res.stderr
    assert "warning: skipping planner 'broken'" in res.stderr and "needs libfoo" in res.stderr
    benched = {r["planner"] for r in json.loads((out / "bench.json").read_text())["planners"]}
    assert "broken" not in benched and {"astar", "dstar-lite"} <= benched
    assert "page:" in res.stdout  # the output ran to its end
    res = prism(["bench", "--sizes", "10", "--worlds", "1", "--no-astar", "--planners", "astar,broken",
                 "--out", str(tmp_path / "named")], tmp_path, site)
    assert res.returncode == 2 and "needs libfoo" in res.stderr  # named, it must load
