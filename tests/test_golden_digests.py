"""Rows are sacred: the golden runs give the digests recorded before the third wave's redesign.

Each run is a real ``prism-plan compare`` (smoke profile, planner budget lifted, no OMPL) into a
temporary folder; the digest covers (condition, estimate, randomness, episode, world_seed,
agent_seed, success, steps, path) of every stored episode (``tests/golden/digest.py``).
"""

from __future__ import annotations

import json

import pytest

from tests.golden.digest import HERE, RUNS, run

EXPECTED = json.loads((HERE / "digests.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RUNS))
def test_golden_run_gives_the_recorded_digests(name: str, tmp_path) -> None:
    got = run(name, tmp_path / name)
    moved = sorted(c for c in EXPECTED[name] if c != "*" and got.get(c) != EXPECTED[name][c])
    assert not moved, f"rows moved in {name!r}: {moved}"
    assert set(got) == set(EXPECTED[name]), "the golden run's conditions changed"
    assert got["*"] == EXPECTED[name]["*"]


def test_digest_changes_when_one_step_changes(tmp_path) -> None:
    """The digest sees a one-step change in one row (the guard could fail)."""
    import shutil
    import sqlite3

    from tests.golden.digest import digests

    src = tmp_path / "a.sqlite"
    con = sqlite3.connect(src)
    con.execute("CREATE TABLE episodes (condition TEXT, estimate INT, randomness REAL, episode INT, "
                "world_seed INT, agent_seed INT, success INT, steps INT, path TEXT)")
    con.executemany("INSERT INTO episodes VALUES (?,?,?,?,?,?,?,?,?)",
                    [("m+a", 0, 0.0, e, e, e + 1, 1, 5 + e, "[[0, 0], [0, 1]]") for e in range(3)])
    con.commit()
    con.close()
    before = digests(src)
    dst = tmp_path / "b.sqlite"
    shutil.copy(src, dst)
    con = sqlite3.connect(dst)
    con.execute("UPDATE episodes SET steps = steps + 1 WHERE episode = 2")
    con.commit()
    con.close()
    after = digests(dst)
    assert before["*"] != after["*"] and before["m+a"] != after["m+a"]
