"""User mistakes found on the way (issue 20): each is one line that says what was wrong, exit 2.

Every test runs the real command line (``python -m prism_plan``) in a subprocess.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def prism(args: list[str], cwd: Path, extra_path: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if extra_path is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(extra_path), env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, "-m", "prism_plan", *args], capture_output=True, text=True, cwd=cwd, check=False,
                          env=env, timeout=timeout)


def error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("Error:")]


def _unwritable(tmp_path: Path) -> Path:
    """A folder that this process cannot create: a read-only parent (root ignores modes: sysfs refuses it)."""
    if os.geteuid() == 0:
        if not Path("/sys").is_dir():
            pytest.skip("running as root without /sys: no read-only place to try")
        return Path("/sys/prism-plan-test-out")
    parent = tmp_path / "read-only"
    parent.mkdir()
    parent.chmod(0o555)
    return parent / "run"


@pytest.mark.parametrize("command", [
    ["compare", "--profile", "smoke", "--no-dqn", "--world-models", "memory", "--planners", "astar",
     "--no-report", "--workers", "1"],
    ["bench", "--sizes", "10", "--worlds", "1", "--planners", "astar", "--no-astar"],
], ids=["compare", "bench"])
def test_an_out_folder_that_cannot_be_written_is_a_user_mistake(command, tmp_path):
    out = _unwritable(tmp_path)
    res = prism([*command, "--out", str(out)], tmp_path)
    assert res.returncode == 2, res.stderr
    (line,) = error_lines(res.stderr)
    assert "internal error" not in line and "Traceback" not in res.stderr
    assert str(out) in line and "--out" in line


@pytest.mark.parametrize("content", ["bytes", "header"], ids=["random-bytes", "binary-after-the-header"])
def test_a_malformed_map_quotes_a_short_escaped_excerpt(content, tmp_path):
    """A .map of random bytes: the error names file and line and quotes at most a short, ASCII excerpt."""
    import numpy as np

    noise = np.random.default_rng(20).integers(0, 256, 4096, dtype=np.uint8).tobytes().replace(b"\n", b"")
    path = tmp_path / "noise.map"
    path.write_bytes(noise if content == "bytes" else b"type octile\nheight " + noise)
    res = prism(["bench", "--maps", str(path), "--planners", "astar", "--out", str(tmp_path / "b")], tmp_path)
    assert res.returncode == 2, res.stderr
    (line,) = error_lines(res.stderr)
    assert line.startswith(f"Error: {path}:{1 if content == 'bytes' else 2}: ")
    quoted = line[len(f"Error: {path}:1: "):]
    assert len(quoted) <= 120, quoted
    assert quoted.isascii() and quoted.isprintable(), quoted
