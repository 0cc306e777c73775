"""MovingAI maps and scenarios: the character mapping, x/y order, the tolerated quirks of real files,
one-line errors naming file and line, and A* (8-connected) reproducing every shipped optimal length."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from planners.astar import AStarPlanner
from prism_plan.core.movingai import MapFormatError, read_map, read_scenarios, write_map
from prism_plan.core.tiles import EMPTY, SLIPPERY, WALL

DATA = Path(__file__).parent / "data" / "movingai"
SCENARIOS = ["corners.scen", "rooms.scen", "crlf.scen"]


def test_characters_map_to_tile_codes() -> None:
    tiles = read_map(DATA / "corners.map")
    assert tiles.shape == (8, 12)
    rows = (DATA / "corners.map").read_text().split("\n")[4:12]
    for ch, code in {".": EMPTY, "G": EMPTY, "@": WALL, "O": WALL, "T": WALL, "W": WALL, "S": SLIPPERY}.items():
        cells = [(r, c) for r, row in enumerate(rows) for c, x in enumerate(row) if x == ch]
        assert cells, f"the test map lacks {ch!r}"
        assert all(tiles[cell] == code for cell in cells), ch
    assert set(np.unique(tiles)) == {EMPTY, WALL, SLIPPERY}


def test_scenarios_read_x_as_column_and_y_as_row() -> None:
    scenarios = read_scenarios(DATA / "rooms.scen")
    first = (DATA / "rooms.scen").read_text().splitlines()[1].split("\t")
    sc = scenarios[0]
    assert (sc.bucket, sc.map, sc.width, sc.height) == (int(first[0]), first[1], 40, 24)
    assert sc.start == (int(first[5]), int(first[4])) and sc.goal == (int(first[7]), int(first[6]))
    assert sc.optimal == float(first[8])
    tiles = read_map(DATA / "rooms.map")
    assert tiles.shape == (24, 40)  # height x width: a swap would not fit the non-square map
    assert all(tiles[s.start] != WALL and tiles[s.goal] != WALL for s in scenarios)


@pytest.mark.parametrize("scen", SCENARIOS, ids=["plain", "folders-and-trailing-text", "crlf-and-backslash"])
def test_tolerated_quirks_of_real_files(scen: str) -> None:
    raw = (DATA / scen).read_bytes()
    scenarios = read_scenarios(DATA / scen)
    assert len(scenarios) == sum(1 for line in raw.splitlines()[1:] if line.count(b"\t") == 8)
    if scen == "crlf.scen":
        assert b"\r\n" in raw and b"\r\n" in (DATA / "crlf.map").read_bytes()
        assert scenarios[0].map == "mazes\\crlf.map"
    if scen == "rooms.scen":
        assert scenarios[0].map == "maps/dao/rooms.map" and b"generated for" in raw


@pytest.mark.parametrize("scen", SCENARIOS, ids=["corners", "rooms", "crlf"])
def test_astar_8_connected_reproduces_every_optimal_length(scen: str) -> None:
    scenarios = read_scenarios(DATA / scen)
    tiles = read_map(DATA / Path(scenarios[0].map.replace("\\", "/")).name)
    planner = AStarPlanner(connectivity=8)
    assert len(scenarios) >= 20
    for sc in scenarios:
        path = planner.plan(tiles, sc.start, sc.goal)
        assert path is not None
        assert abs(path.cost - sc.optimal) <= 1e-4, sc


@pytest.mark.parametrize("start,goal,expected", [
    ((0, 0), (0, 3), 3.0),                      # straight along the top row
    ((0, 0), (2, 1), 3.0),                      # the diagonal (1,0)->(2,1) would cut the tree at (1,1)
    ((0, 6), (2, 8), 4.0 + math.sqrt(2)),       # 1 + sqrt2 to (1,8), then 3 straight into the swamp
    # (1,4) and (0,4) are walls: down, right, right, up; both diagonals would cut (1,4).
    ((1, 3), (1, 5), 4.0),
], ids=["straight", "no-corner-cutting", "slippery-entered-straight", "round-the-wall"])
def test_hand_derived_lengths_on_the_rules_map(start, goal, expected) -> None:
    tiles = read_map(DATA / "corners.map")
    path = AStarPlanner(connectivity=8).plan(tiles, start, goal)
    assert path.cost == pytest.approx(expected, rel=1e-12)


def test_write_then_read_round_trips(tmp_path) -> None:
    tiles = read_map(DATA / "rooms.map")
    write_map(tmp_path / "copy.map", tiles)
    np.testing.assert_array_equal(read_map(tmp_path / "copy.map"), tiles)


MAP_OK = "type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n"


@pytest.mark.parametrize("text,line,message", [
    ("tipe octile\nheight 2\nwidth 3\nmap\n...\n...\n", 1, "expected 'type octile'"),
    ("type octile\nheight two\nwidth 3\nmap\n...\n...\n", 2, "height must be a whole number"),
    ("type octile\nwidth 3\nheight 2\nmap\n...\n...\n", 2, "expected 'height <number>'"),
    ("type octile\nheight 2\nwidth 3\nmaps\n...\n...\n", 4, "expected 'map'"),
    ("type octile\nheight 3\nwidth 3\nmap\n...\n...\n", 7, "says height 3 but the map has 2 rows"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n....\n", 6, "row 1 has 4 characters"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n", 6, "unknown map character 'x' in column 1"),
], ids=["type", "height-word", "header-order", "map-keyword", "too-few-rows", "long-row", "unknown-char"])
def test_bad_maps_name_file_and_line(tmp_path, text, line, message) -> None:
    path = tmp_path / "bad.map"
    path.write_text(text)
    with pytest.raises(MapFormatError) as err:
        read_map(path)
    assert str(err.value).startswith(f"{path}:{line}: ") and message in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("scen,line,message", [
    ("version 2\n0\tok.map\t3\t2\t0\t0\t2\t0\t2\n", 1, "expected 'version 1'"),
    ("version 1\n0\tok.map\t3\t2\t0\t0\t2\t0\n0\tok.map\t3\t2\t0\t0\t2\t0\t2\n", 2, "expected 9 fields"),
    ("version 1\n0\tok.map\t3\t2\t0\t0\t2\tzero\t2\n", 2, "whole numbers"),
    ("version 1\n0\tok.map\t3\t2\t0\t0\t2\t0\t2\n0\tok.map\t3\t2\t0\t0\t3\t0\t3\n", 3,
     "goal (x=3, y=0) is outside the 3x2 map"),
    ("version 1\n0\tok.map\t3\t2\t1\t1\t2\t0\t2\n", 2, "start (x=1, y=1) is on a wall"),
    ("version 1\n0\tok.map\t4\t2\t0\t0\t2\t0\t2\n", 2, "scenario says 4x2"),
    ("version 1\n0\tgone.map\t3\t2\t0\t0\t2\t0\t2\n", 2, "map 'gone.map' not found"),
], ids=["version", "short-line", "non-number", "outside", "on-wall", "dimensions", "missing-map"])
def test_bad_scenarios_name_file_and_line(tmp_path, scen, line, message) -> None:
    (tmp_path / "ok.map").write_text(MAP_OK)
    path = tmp_path / "bad.scen"
    path.write_text(scen)
    with pytest.raises(MapFormatError) as err:
        read_scenarios(path)
    assert str(err.value).startswith(f"{path}:{line}: ") and message in str(err.value)
    assert "\n" not in str(err.value)


def test_rooms_map_is_seeded_and_mostly_connected() -> None:
    from prism_plan.core.synthetic import largest_component, rooms_map

    a, b, c = rooms_map(96, 1), rooms_map(96, 1), rooms_map(96, 2)
    np.testing.assert_array_equal(a, b)
    assert (a != c).any()
    assert set(np.unique(a)) == {EMPTY, WALL, SLIPPERY}
    free = a != WALL
    assert 0.6 < free.mean() < 0.95
    assert largest_component(a).sum() > 0.8 * free.sum()
    with pytest.raises(ValueError, match="size >= 8"):
        rooms_map(4, 0)
