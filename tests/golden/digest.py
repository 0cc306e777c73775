"""Golden digests of stored episodes: the rows a refactoring must not move.

A digest is sha256 over the sorted rows (condition, estimate, randomness, episode,
world_seed, agent_seed, success, steps, path) of a run folder's ``results.sqlite``,
one per condition and one for the whole run, so a failure names the conditions
whose rows moved.

``python -m tests.golden.digest`` reruns the three golden runs and prints their
digests as ``digests.json`` holds them (``--write`` rewrites that file: only when a
change is meant to move rows, and the closing note names the episodes and the bug).
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).parent
COLUMNS = ("condition", "estimate", "randomness", "episode", "world_seed", "agent_seed", "success",
           "steps", "path")

#: name -> the compare arguments of each golden run (smoke profile, planner budget lifted, no OMPL:
#: OMPL's planners stop on wall-clock time).
RUNS: dict[str, list[str]] = {
    "smoke": ["--profile", "smoke", "--planners", "astar,dstar-lite,astar-risk,goal-commit,hindsight",
              "--config", str(HERE / "lift.toml")],
    "movingai": ["--profile", "smoke", "--world-models", "memory,centre-prior,unet",
                 "--planners", "astar,dstar-lite,astar-risk", "--no-dqn",
                 "--config", str(HERE / "movingai.toml")],
    "eight": ["--profile", "smoke", "--world-models", "memory,centre-prior,gan,unet",
              "--planners", "astar,dstar-lite", "--no-dqn", "--config", str(HERE / "eight.toml")],
}


def digests(db: Path) -> dict[str, str]:
    """Per condition and ``"*"`` for the whole run: sha256 over its sorted rows."""
    con = sqlite3.connect(db)
    try:
        rows = con.execute(f"SELECT {', '.join(COLUMNS)} FROM episodes").fetchall()
    finally:
        con.close()
    rows.sort(key=lambda r: (r[0], r[1], r[2], r[3]))
    out: dict[str, hashlib._Hash] = {}
    whole = hashlib.sha256()
    for row in rows:
        line = json.dumps([*row[:8], json.loads(row[8])], separators=(",", ":")).encode() + b"\n"
        out.setdefault(row[0], hashlib.sha256()).update(line)
        whole.update(line)
    return {"*": whole.hexdigest(), **{k: h.hexdigest() for k, h in sorted(out.items())}}


def run(name: str, out: Path, workers: int = 2) -> dict[str, str]:
    """Run golden run ``name`` into ``out`` with the installed ``prism-plan`` and digest it."""
    cmd = [sys.executable, "-m", "prism_plan", "compare", *RUNS[name], "--out", str(out),
           "--workers", str(workers), "--no-report"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return digests(out / "results.sqlite")


def main() -> None:
    write = "--write" in sys.argv
    got = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in RUNS:
            got[name] = run(name, Path(tmp) / name)
            print(name, got[name]["*"], file=sys.stderr)
    text = json.dumps(got, indent=1, sort_keys=True) + "\n"
    if write:
        (HERE / "digests.json").write_text(text)
    else:
        print(text)


if __name__ == "__main__":
    main()
