"""compare trains missing DQN checkpoints itself, saying how long it will take."""

from __future__ import annotations

import json
import subprocess
import sys


def test_compare_trains_missing_dqn_checkpoints_then_runs_them(tmp_path):
    ckpts = tmp_path / "ckpts"
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[dqn]\ncheckpoint_dir = "{ckpts}"\n[protocol]\nepisodes_per_level = 2\n')
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "prism_plan", "compare", "--profile", "smoke", "--config", str(cfg),
                          "--world-models", "memory", "--planners", "astar", "--policies", "dqn-memory",
                          "--no-report", "--workers", "1", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "2 DQN checkpoint(s) missing" in res.stderr and "takes about" in res.stderr
    assert sorted(p.name for p in ckpts.glob("*.safetensors")) == ["memory-seed-1.safetensors",
                                                                   "memory-seed-2.safetensors"]
    summary = json.loads((out / "summary.json").read_text())["conditions"]
    assert summary["dqn-memory"]["diagnostics"]["episodes"] == 2 * 5 * 2
