"""Sensing against oracles: Bresenham by its defining property, the view and LiDAR cell by cell."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core.sensing import (
    LIDAR_DIRECTIONS,
    SensorConfig,
    bresenham,
    lidar_scan,
    sense,
    visible_cells,
)
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL

TARGETS = [(dr, dc) for dr in range(-4, 5) for dc in range(-4, 5)]


@pytest.mark.parametrize("start", [(0, 0), (3, -2)], ids=["origin", "offset"])
def test_bresenham_is_the_closest_king_move_line(start):
    for dr, dc in TARGETS:
        end = (start[0] + dr, start[1] + dc)
        line = bresenham(start, end)
        assert line[0] == start and line[-1] == end
        major = max(abs(dr), abs(dc))
        assert len(line) == major + 1
        for i, (r, c) in enumerate(line):
            # Along the major axis one cell per step; across it within half a cell of the true line.
            if abs(dc) >= abs(dr):
                assert c - start[1] == i * np.sign(dc)
                assert abs((r - start[0]) - i * dr / max(abs(dc), 1)) <= 0.5
            else:
                assert r - start[0] == i * np.sign(dr)
                assert abs((c - start[1]) - i * dc / abs(dr)) <= 0.5


@pytest.mark.parametrize(("end", "line"), [
    ((1, 2), [(0, 0), (0, 1), (1, 2)]), ((2, 1), [(0, 0), (1, 0), (2, 1)]),
    ((-1, -2), [(0, 0), (0, -1), (-1, -2)]), ((2, -1), [(0, 0), (1, 0), (2, -1)]),
    ((2, 5), [(0, 0), (0, 1), (1, 2), (1, 3), (2, 4), (2, 5)]),
    ((-5, 2), [(0, 0), (-1, 0), (-2, 1), (-3, 1), (-4, 2), (-5, 2)]),
], ids=["1,2", "2,1", "-1,-2", "2,-1", "2,5", "-5,2"])
def test_bresenham_breaks_half_cell_ties_as_recorded(end, line):
    # Ties decide which knight-move cells hide behind a wall; the view below rests on these.
    assert bresenham((0, 0), end) == line


@pytest.mark.parametrize(("radius", "cells"), [(1.0, 5), (1.5, 9), (2.0, 13), (2.5, 21), (3.0, 29)],
                         ids=lambda v: str(v))
def test_open_field_view_has_the_disc_size(radius, cells):
    mask = visible_cells(np.zeros((9, 9), dtype=np.int64), (4, 4), radius)
    assert mask.sum() == cells
    assert {tuple(x) for x in np.argwhere(mask)} == {
        (r, c) for r in range(9) for c in range(9) if (r - 4) ** 2 + (c - 4) ** 2 <= radius ** 2}


def test_defaults_are_the_paper_radius_with_line_of_sight():
    tiles = np.zeros((9, 9), dtype=np.int64)
    tiles[4, 5] = WALL
    obs = sense(tiles, (4, 4))
    assert obs.visible.sum() == 12 and obs.visible[4, 5] and not obs.visible[4, 6]  # 13 minus the hidden one
    assert obs.lidar is None
    np.testing.assert_array_equal(visible_cells(tiles, (4, 4)), obs.visible)


def _view_oracle(tiles: np.ndarray, pos, radius: float) -> np.ndarray:
    h, w = tiles.shape
    out = np.zeros((h, w), dtype=bool)
    for r in range(h):
        for c in range(w):
            if (r - pos[0]) ** 2 + (c - pos[1]) ** 2 <= radius ** 2:
                between = bresenham(pos, (r, c))[1:-1]
                out[r, c] = not any(tiles[b] == WALL for b in between)
    return out


@pytest.mark.parametrize("radius", [2.0, 3.0], ids=["r2", "r3"])
def test_view_matches_a_cell_by_cell_oracle_everywhere(worlds, radius):
    for w in worlds[::25]:
        for r in range(10):
            for c in range(10):
                got = visible_cells(w.tiles, (r, c), radius)
                np.testing.assert_array_equal(got, _view_oracle(w.tiles, (r, c), radius))


def _lidar_oracle(tiles: np.ndarray, pos) -> np.ndarray:
    h, w = tiles.shape
    out = np.zeros((2, h, w), dtype=np.float32)
    for dr, dc in [(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1) if (a, b) != (0, 0)]:
        for k in range(1, max(h, w)):
            r, c = pos[0] + k * dr, pos[1] + k * dc
            if not (0 <= r < h and 0 <= c < w):
                break
            if tiles[r, c] != EMPTY:
                out[1, r, c] = 1.0
                break
            out[0, r, c] = 1.0
    return out


def test_lidar_matches_an_eight_ray_oracle_everywhere(worlds):
    assert sorted(LIDAR_DIRECTIONS) == sorted((a, b) for a in (-1, 0, 1) for b in (-1, 0, 1) if (a, b) != (0, 0))
    hits = 0
    for w in worlds[::30]:
        for r in range(10):
            for c in range(10):
                got = lidar_scan(w.tiles, (r, c))
                np.testing.assert_array_equal(got, _lidar_oracle(w.tiles, (r, c)))
                hits += int(got[1].sum())
    assert hits > 0


def test_lidar_stops_at_slippery_and_goal_cells_too():
    tiles = np.zeros((5, 5), dtype=np.int64)
    tiles[2, 4], tiles[0, 2], tiles[4, 0] = SLIPPERY, GOAL, WALL
    scan = lidar_scan(tiles, (2, 2))
    assert scan[1, 2, 4] == scan[1, 0, 2] == scan[1, 4, 0] == 1.0 and scan[1].sum() == 3
    assert scan[0, 2, 3] == scan[0, 1, 2] == scan[0, 3, 1] == 1.0 and scan[0, 2, 2] == 0.0
    with_lidar = sense(tiles, (2, 2), SensorConfig(lidar=True))
    np.testing.assert_array_equal(with_lidar.lidar, scan)


def test_noise_is_rounded_clipped_and_drawn_from_the_given_generator():
    tiles = np.zeros((7, 7), dtype=np.int64)
    tiles[:, 4:] = GOAL
    cfg = SensorConfig(noise_sd=1.5, line_of_sight=False)
    a = sense(tiles, (3, 3), cfg, np.random.default_rng(5))
    b = sense(tiles, (3, 3), cfg, np.random.default_rng(5))
    c = sense(tiles, (3, 3), cfg, np.random.default_rng(6))
    np.testing.assert_array_equal(a.tiles, b.tiles)
    assert not np.array_equal(a.tiles, c.tiles)
    seen = a.tiles[a.visible]
    assert set(np.unique(seen)) == {EMPTY, WALL, SLIPPERY, GOAL}  # clipped to 0..3, both ends reached
    assert (a.tiles[~a.visible] == UNKNOWN).all()
    # The noise is Gaussian around the true value: rounding a draw gives this exact view.
    noise = np.random.default_rng(5).normal(0.0, 1.5, tiles.shape)
    expected = np.where(a.visible, np.clip(np.rint(tiles + noise), EMPTY, GOAL), UNKNOWN)
    np.testing.assert_array_equal(a.tiles, expected)


def test_tiny_noise_changes_nothing_and_no_noise_needs_no_generator():
    tiles = np.random.default_rng(2).integers(0, 4, size=(6, 6))
    clean = sense(tiles, (2, 3))
    faint = sense(tiles, (2, 3), SensorConfig(noise_sd=1e-3), np.random.default_rng(0))
    np.testing.assert_array_equal(clean.tiles, faint.tiles)
    np.testing.assert_array_equal(clean.tiles, np.where(clean.visible, tiles, UNKNOWN))
