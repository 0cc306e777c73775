"""Connectivity in the episode loop: the paper's 4-connected rows unchanged, 8-connected moves legal."""

from __future__ import annotations

import hashlib
import json
import random
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from prism_plan.core import dynamics
from prism_plan.runs.config import load_config
from prism_plan.core.exploration import Explorer
from prism_plan.runs.harness import WorkUnit, planner_condition, policy_condition, run_unit
from prism_plan.core.connectivity import SQRT2, bfs_moves, travelled
from prism_plan.core.movingai import read_map
from prism_plan.runs.worlds import world_source
from prism_plan.core.tiles import WALL

DATA = Path(__file__).parent / "data" / "movingai"
TIMING = ("plan_time_s", "model_time_s", "wall_time_s")

# Digests of the rows (timings left out) of estimate 1, levels 0 / 0.5 / 1, episodes 0-11, recorded
# from main before connectivity reached the loop (commit 5ab1fca).  A change means the paper's
# 4-connected episodes moved.
GOLDEN_ROWS = [
    pytest.param(planner_condition("memory", "astar"), "bc7ba10932b7282b", id="memory+astar"),
    pytest.param(planner_condition("centre-prior", "astar"), "af7254f3a6842042", id="centre-prior+astar"),
    pytest.param(planner_condition("memory", "dstar-lite"), "c985eea794f5eec1", id="memory+dstar-lite"),
    pytest.param(policy_condition("dqn-memory"), "502cf80647ba4eaa", id="dqn-memory"),
]


@pytest.mark.parametrize(("condition", "digest"), GOLDEN_ROWS)
def test_paper_conditions_give_the_rows_recorded_before_connectivity(condition, digest):
    config = load_config("paper")
    rows = []
    for level in (0.0, 0.5, 1.0):
        rows += run_unit(WorkUnit(condition, 1, level, tuple(range(12))), config)
    added = {"path_length"}  # a column added since: every column that existed then must be unchanged
    assert all(r["path_length"] == travelled(r["path"]) for r in rows)
    rows = [{k: v for k, v in r.items() if k not in TIMING and k not in added} for r in rows]
    assert hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest()[:16] == digest


# -- the dynamics step: diagonal actions under the no-corner-cutting rule ---------------------------
OPEN = np.zeros((3, 3), dtype=np.int64)
CORNER = OPEN.copy()
CORNER[0, 1] = WALL  # north of the centre: NE and NW cut its corner


@pytest.mark.parametrize(("tiles", "action", "expected", "bumped"), [
    pytest.param(OPEN, 4, (0, 2), False, id="NE-open"),
    pytest.param(OPEN, 5, (0, 0), False, id="NW-open"),
    pytest.param(OPEN, 6, (2, 2), False, id="SE-open"),
    pytest.param(OPEN, 7, (2, 0), False, id="SW-open"),
    pytest.param(CORNER, 4, (1, 1), True, id="NE-cuts-a-corner"),
    pytest.param(CORNER, 5, (1, 1), True, id="NW-cuts-a-corner"),
    pytest.param(CORNER, 6, (2, 2), False, id="SE-clear"),
    pytest.param(CORNER, 0, (1, 1), True, id="N-into-the-wall"),
])
def test_diagonal_actions_bump_when_they_cut_a_corner(tiles, action, expected, bumped):
    out = dynamics.step(tiles, (1, 1), action, connectivity=8)
    assert (out.next_pos, out.bumped) == (expected, bumped)


def test_diagonal_actions_do_not_exist_on_a_4_connected_grid():
    with pytest.raises(ValueError, match="0..3"):
        dynamics.step(OPEN, (1, 1), 4)
    with pytest.raises(ValueError, match="0..7"):
        dynamics.step(OPEN, (1, 1), 8, connectivity=8)


def test_the_explorer_never_cuts_a_corner_and_uses_diagonals():
    tiles = read_map(DATA / "tempt.map")
    free = [tuple(int(x) for x in c) for c in np.argwhere(tiles != WALL)]
    explorer = Explorer(random.Random(3), history=20, connectivity=8)
    diagonals = 0
    for pos in free:
        for _ in range(4):
            nxt = explorer.choose(tiles, pos)
            if nxt is None:
                continue
            assert _legal(tiles, pos, nxt), (pos, nxt)
            diagonals += nxt[0] != pos[0] and nxt[1] != pos[1]
    assert diagonals > len(free)  # roughly half of the eight directions are diagonal


def test_the_4_connected_explorer_is_the_papers_shuffle():
    tiles = np.zeros((5, 5), dtype=np.int64)
    a, b = Explorer(random.Random(9)), random.Random(9)
    for _ in range(20):
        order = [(0, 1), (0, -1), (1, 0), (-1, 0)]  # E, W, S, N: the paper's list
        b.shuffle(order)
        assert a.choose(tiles, (2, 2)) == (2 + order[0][0], 2 + order[0][1])


@pytest.mark.parametrize(("connectivity", "expected"), [(4, 8), (8, 4)], ids=["4-connected", "8-connected"])
def test_shortest_moves_count_diagonals_as_one_move(connectivity, expected):
    tiles = np.zeros((5, 5), dtype=np.int64)
    assert bfs_moves(tiles, (0, 0), (4, 4), connectivity, WALL) == expected


def test_shortest_moves_respect_the_corner_rule():
    tiles = np.zeros((2, 2), dtype=np.int64)
    tiles[0, 1] = WALL
    assert bfs_moves(tiles, (0, 0), (1, 1), 8, WALL) == 2  # the diagonal cuts (0, 1): around by (1, 0)
    tiles[1, 0] = WALL
    assert bfs_moves(tiles, (0, 0), (1, 1), 8, WALL) == -1


# -- 8-connected episodes on a map built to tempt corner cutting ----------------------------------
def _legal(tiles, a, b) -> bool:
    """Independent oracle: one king move onto a passable cell whose orthogonal corners are passable."""
    (r, c), (nr, nc) = a, b
    if max(abs(nr - r), abs(nc - c)) != 1 or tiles[nr, nc] == WALL:
        return False
    return r == nr or c == nc or (tiles[r, nc] != WALL and tiles[nr, c] != WALL)


def _tempt_config(tmp_path, extra: str = ""):
    cfg = tmp_path / "tempt.toml"
    cfg.write_text(f'[world]\nsource = "movingai"\nmap = "{DATA / "tempt.map"}"\nscenarios = "{DATA / "tempt.scen"}"\n'
                   f'connectivity = 8\n{extra}')
    return load_config("paper", cfg)


@pytest.mark.parametrize("condition", [planner_condition("memory", "astar"), planner_condition("memory", "dstar-lite"),
                                       planner_condition("centre-prior", "astar")], ids=lambda c: c.id)
def test_8_connected_episodes_make_only_legal_moves_on_a_tempting_map(tmp_path, condition):
    # Radius 0: the agent sees only its own cell, so every wall is unknown until bumped into and
    # planned diagonals past unseen wall corners are proposed all the time.
    config = _tempt_config(tmp_path, "[sensors]\nradius = 0.0\n")
    tiles = read_map(DATA / "tempt.map")
    tiles_moved = blocked = diagonal = 0
    for level in config.protocol.randomness_levels:
        episodes = tuple(range(min(3, world_source(config).episode_count(level))))
        for row in run_unit(WorkUnit(condition, 0, float(level), episodes), config):
            path = [tuple(p) for p in row["path"]]
            for a, b in pairwise(path):
                if a != b:  # a bump stays on its cell
                    assert _legal(tiles, a, b), (row["episode"], a, b)
                    tiles_moved += 1
                    diagonal += a[0] != b[0] and a[1] != b[1]
            blocked += row["failure_reasons"].get("move-into-wall", 0) + row["bumps"]
    assert tiles_moved and diagonal and blocked  # the temptation was real and diagonals were taken


def test_8_connected_runs_record_8_connected_shortest_paths(tmp_path):
    config = _tempt_config(tmp_path)
    tiles = read_map(DATA / "tempt.map")
    for row in run_unit(WorkUnit(planner_condition("memory", "astar"), 0, 0.0, (0, 1, 2)), config):
        world = world_source(config).world(0.0, row["episode"])
        assert tuple(row["path"][0]) == world.start
        assert row["shortest"] == bfs_moves(tiles, world.start, world.goal, 8, WALL)


@pytest.mark.parametrize(("cells", "length"), [
    ([(0, 0)], 0.0), ([(0, 0), (0, 1), (1, 2)], 1.0 + SQRT2), ([(0, 0), (0, 0), (1, 0)], 1.0)],
    ids=["no-move", "straight-then-diagonal", "bump-then-straight"])
def test_path_length_weighs_diagonals_by_sqrt2_and_bumps_by_zero(cells, length):
    assert travelled(cells) == pytest.approx(length)


def test_8_connected_rows_record_the_travelled_length(tmp_path):
    config = _tempt_config(tmp_path)
    rows = run_unit(WorkUnit(planner_condition("memory", "astar"), 0, 0.5, (0, 1)), config)
    for row in rows:
        path = row["path"]
        diagonals = sum(a[0] != b[0] and a[1] != b[1] for a, b in pairwise(path))
        straight = sum((a[0] != b[0]) != (a[1] != b[1]) for a, b in pairwise(path))
        assert row["path_length"] == pytest.approx(straight + SQRT2 * diagonals)
        assert row["steps"] == len(path) - 1  # steps stay a count of moves
    assert any(row["path_length"] != row["steps"] for row in rows)


def test_a_version_2_database_gains_the_path_length_column(tmp_path):
    import sqlite3

    from prism_plan.runs.store import ResultsStore

    old = tmp_path / "v2.sqlite"
    with ResultsStore(old):
        pass
    con = sqlite3.connect(old)
    con.execute("ALTER TABLE episodes DROP COLUMN path_length")
    con.execute("PRAGMA user_version = 2")
    con.commit()
    con.close()
    with ResultsStore.open_existing(old) as store:
        rows = run_unit(WorkUnit(planner_condition("memory", "astar"), 0, 0.0, (0,)), load_config("paper"))
        store.write_episodes(rows)
        assert [r["path_length"] for r in store.episodes()] == [rows[0]["path_length"]]
    cols = [r[1] for r in sqlite3.connect(old).execute("PRAGMA table_info(episodes)")]
    assert cols[-1] == "path_length"
