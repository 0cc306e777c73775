"""Real MovingAI files: start = goal scenarios are skipped and counted; maps without a .scen draw their own pairs."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import networkx as nx
import pytest

from prism_plan.core import drawn_pairs
from prism_plan.core.connectivity import bfs_moves
from prism_plan.core.movingai import read_map, write_map
from prism_plan.core.tiles import WALL
from prism_plan.runs.config import ConfigError, load_config
from prism_plan.runs.worlds import describe, skipped_note, world_source

DATA = Path(__file__).parent / "data" / "movingai"


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "prism_plan", *args], capture_output=True, text=True, timeout=300,
                          check=False)


def _scen_with_a_loop(tmp_path: Path) -> Path:
    """rooms.scen with one scenario's goal moved onto its start (as den101d.map.scen has one in 220)."""
    lines = (DATA / "rooms.scen").read_text().splitlines()
    parts = lines[5].split("\t")
    parts[6], parts[7], parts[8] = parts[4], parts[5], "0.00000000"
    lines[5] = "\t".join(parts)
    scen = tmp_path / "rooms.scen"
    scen.write_text("\n".join(lines) + "\n")
    (tmp_path / "rooms.map").write_bytes((DATA / "rooms.map").read_bytes())
    return scen


def test_a_scenario_with_start_on_goal_is_skipped_and_counted(tmp_path):
    _scen_with_a_loop(tmp_path)
    cfg = tmp_path / "c.toml"
    cfg.write_text('[world]\nsource = "movingai"\nmap = "rooms.map"\nscenarios = "rooms.scen"\n'
                   "[protocol]\nepisodes_per_level = 200\n")
    config = load_config("paper", cfg)
    small = tmp_path / "small.toml"
    small.write_text(cfg.read_text().replace("episodes_per_level = 200", "episodes_per_level = 1\nestimates = 1"))
    source = world_source(config)
    assert len(source.source.scenarios) == 59 and source.source.skipped == 1
    assert skipped_note(config) == ("warning: world.scenarios: skipped 1 of the 60 scenarios of rooms.scen: "
                                    "start and goal are the same cell")
    assert all(sc.start != sc.goal for sc in source.source.scenarios)
    res = cli("compare", "--config", str(small), "--world-models", "memory", "--planners", "astar", "--no-dqn",
              "--out", str(tmp_path / "run"), "--no-report", "--workers", "1")
    assert res.returncode == 0, res.stderr
    assert "skipped 1 of the 60 scenarios of rooms.scen" in res.stderr


def test_the_untouched_file_skips_nothing():
    config = load_config("paper", overrides={"world": {"source": "movingai", "map": str(DATA / "rooms.map"),
                                                       "scenarios": str(DATA / "rooms.scen")}})
    assert world_source(config).source.skipped == 0 and skipped_note(config) is None


def _drawn(map_path: Path, split: str = "test", seed: int = 1, connectivity: int = 4, **protocol):
    return load_config("paper", overrides={
        "world": {"source": "movingai", "map": str(map_path), "connectivity": connectivity},
        "protocol": {"seed": seed, "split": split, "episodes_per_level": 200, **protocol}})


def _networkx_length(tiles, start, goal, connectivity: int) -> float:
    """Independent MovingAI length: networkx over the free cells, √2 diagonals, no corner cutting."""
    h, w = tiles.shape
    ok = lambda r, c: 0 <= r < h and 0 <= c < w and tiles[r, c] != WALL
    g = nx.Graph()
    steps = [(1, 0), (0, 1)] + ([(1, 1), (1, -1)] if connectivity == 8 else [])
    for r in range(h):
        for c in range(w):
            for dr, dc in steps:
                if ok(r, c) and ok(r + dr, c + dc) and (not (dr and dc) or (ok(r + dr, c) and ok(r, c + dc))):
                    g.add_edge((r, c), (r + dr, c + dc), weight=math.sqrt(2) if dr and dc else 1.0)
    return nx.dijkstra_path_length(g, start, goal)


@pytest.mark.parametrize("connectivity", [4, 8])
def test_drawn_pairs_fill_movingai_buckets_with_joined_distinct_cells(connectivity):
    source = world_source(_drawn(DATA / "rooms.map", connectivity=connectivity))
    pairs = source.source.scenarios
    tiles = read_map(DATA / "rooms.map")
    counts: dict[int, int] = {}
    for sc in pairs[::7]:  # a sample against networkx (the whole set is slow there)
        length = _networkx_length(tiles, sc.start, sc.goal, connectivity)
        assert sc.optimal == pytest.approx(length) and sc.bucket == math.floor(length / 4 + 1e-9)
    for sc in pairs:
        counts[sc.bucket] = counts.get(sc.bucket, 0) + 1
        assert sc.start != sc.goal and bfs_moves(tiles, sc.start, sc.goal, connectivity, WALL) > 0
    assert len({(sc.start, sc.goal) for sc in pairs}) == len(pairs)
    full = [b for b, n in counts.items() if n == drawn_pairs.PER_BUCKET]
    assert max(counts.values()) == drawn_pairs.PER_BUCKET and len(full) >= 0.7 * len(counts)
    assert sorted(counts) == list(range(len(counts)))  # every bucket from 0 to the longest
    starts = {sc.start for sc in pairs if sc.bucket == 3}
    assert len(starts) == counts[3]  # a bucket's pairs have distinct starts


def test_drawn_pairs_follow_the_seed_and_the_test_and_tune_splits_are_disjoint():
    key = lambda config: [(sc.start, sc.goal) for sc in world_source(config).source.scenarios]
    test1, again = key(_drawn(DATA / "rooms.map")), key(_drawn(DATA / "rooms.map"))
    assert test1 == again
    assert key(_drawn(DATA / "rooms.map", seed=2)) != test1
    tune = key(_drawn(DATA / "rooms.map", split="tune"))
    assert tune and not set(tune) & set(test1)
    assert not {s for s, _ in tune} & {s for s, _ in test1}  # starts in disjoint halves of the map


def test_a_folder_of_maps_interleaves_its_maps_and_refuses_mixed_shapes(tmp_path):
    tiles = read_map(DATA / "rooms.map")
    write_map(tmp_path / "a.map", tiles)
    write_map(tmp_path / "b.map", tiles[:, ::-1])
    source = world_source(_drawn(tmp_path))
    names = [sc.map for sc in source.source.scenarios]
    assert names[:4] == ["a.map", "b.map", "a.map", "b.map"] and source.shape == (24, 40)
    level = source.levels[0]
    assert {source.world(level, 0).tiles.tobytes(), source.world(level, 1).tiles.tobytes()}.__len__() == 2
    assert describe(_drawn(tmp_path))["maps"] == ["a.map", "b.map"]
    write_map(tmp_path / "c.map", tiles[:20])
    with pytest.raises(Exception, match="must share one shape; a.map is 40x24, c.map is 40x20"):
        world_source(_drawn(tmp_path))


def test_a_map_without_scenarios_runs_and_no_map_at_all_is_one_line(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[world]\nsource = "movingai"\nmap = "{DATA / "rooms.map"}"\n'
                   "[protocol]\nestimates = 1\nepisodes_per_level = 2\n")
    out = tmp_path / "run"
    res = cli("compare", "--config", str(cfg), "--world-models", "memory", "--planners", "astar", "--no-dqn",
              "--out", str(out), "--no-report", "--workers", "1")
    assert res.returncode == 0, res.stderr
    assert "scenarios of pairs drawn on rooms.map" in res.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text('[world]\nsource = "movingai"\n')
    with pytest.raises(ConfigError, match='needs world.scenarios = "FILE.scen", or world.map'):
        load_config("paper", bad)
    missing = tmp_path / "missing.toml"
    missing.write_text('[world]\nsource = "movingai"\nmap = "nowhere"\n')
    res = cli("compare", "--config", str(missing), "--world-models", "memory", "--planners", "astar", "--no-dqn",
              "--out", str(tmp_path / "r2"), "--no-report")
    lines = [line for line in res.stderr.splitlines() if line.startswith("Error:")]
    assert res.returncode == 2 and len(lines) == 1 and "world.map:" in lines[0] and "Traceback" not in res.stderr
