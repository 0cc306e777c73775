from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core.encoding import encode_input, one_hot
from prism_plan.core.memory import Memory, overlay
from prism_plan.core.sensing import SensorConfig, bresenham, lidar_scan, sense, visible_cells
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL


def test_bresenham_endpoints_and_connectivity():
    for a, b in [((0, 0), (2, 1)), ((3, 3), (1, 0)), ((0, 0), (0, 2)), ((2, 2), (0, 0))]:
        line = bresenham(a, b)
        assert line[0] == a and line[-1] == b
        assert all(max(abs(p[0] - q[0]), abs(p[1] - q[1])) == 1 for p, q in zip(line, line[1:]))


def test_open_field_view_is_the_radius_two_disc():
    tiles = np.zeros((9, 9), dtype=int)
    mask = visible_cells(tiles, (4, 4), 2.0)
    expected = {(r, c) for r in range(9) for c in range(9) if (r - 4) ** 2 + (c - 4) ** 2 <= 4}
    assert {tuple(x) for x in np.argwhere(mask)} == expected
    assert mask.sum() == 13


def test_a_wall_blocks_what_is_behind_it_but_is_itself_seen():
    tiles = np.zeros((5, 5), dtype=int)
    tiles[2, 3] = WALL
    mask = visible_cells(tiles, (2, 2), 2.0)
    assert mask[2, 3] and not mask[2, 4]


def test_line_of_sight_off_sees_through_walls():
    tiles = np.zeros((5, 5), dtype=int)
    tiles[2, 3] = WALL
    assert visible_cells(tiles, (2, 2), 2.0, line_of_sight=False)[2, 4]


def test_visibility_properties_on_generated_worlds(worlds):
    for w in worlds[::5]:
        for pos in [w.start, w.goal]:
            mask = visible_cells(w.tiles, pos, 2.0)
            assert mask[pos]
            # the four neighbours are always visible (nothing lies strictly between)
            for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0)):
                r, c = pos[0] + dr, pos[1] + dc
                if 0 <= r < 10 and 0 <= c < 10:
                    assert mask[r, c]
            # line of sight only ever removes cells from the disc
            assert not (mask & ~visible_cells(w.tiles, pos, 2.0, line_of_sight=False)).any()


def test_memory_overwrites_on_sight_and_never_forgets(worlds):
    w = worlds[0]
    mem = Memory(w.tiles.shape)
    first = sense(w.tiles, w.start)
    mem.update(first)
    seen_first = mem.known.copy()
    assert np.array_equal(seen_first, first.visible) and seen_first.sum() >= 5
    assert np.array_equal(mem.tiles[seen_first], w.tiles[seen_first])
    far = (9 - w.start[0], 9 - w.start[1])
    mem.update(sense(w.tiles, far))
    assert mem.known[seen_first].all()
    assert (mem.tiles[mem.known] == w.tiles[mem.known]).all()


def test_overlay_never_overrides_memory():
    memory = np.full((4, 4), UNKNOWN)
    memory[0, :] = [EMPTY, WALL, SLIPPERY, GOAL]
    hyp = np.full((4, 4), WALL)
    out = overlay(hyp, memory)
    assert list(out[0]) == [EMPTY, WALL, SLIPPERY, GOAL] and (out[1:] == WALL).all()


def test_encoding_is_ten_channels_and_unknown_is_all_zero():
    memory = np.full((10, 10), UNKNOWN)
    memory[0, 0], memory[0, 1], memory[0, 2], memory[0, 3] = EMPTY, WALL, SLIPPERY, GOAL
    x = encode_input(memory, memory)
    assert x.shape == (10, 10, 10)
    assert x[:, 5, 5].sum() == 0
    assert [int(np.argmax(x[:5, 0, c])) for c in range(4)] == [0, 1, 2, 3]
    assert (one_hot(memory)[4] == 0).all()  # the fifth channel stays zero
    assert encode_input(memory, memory, np.zeros((2, 10, 10))).shape == (12, 10, 10)


def test_lidar_rays_stop_at_the_first_non_empty_cell():
    tiles = np.zeros((7, 7), dtype=int)
    tiles[3, 5] = WALL
    scan = lidar_scan(tiles, (3, 3))
    assert scan[0, 3, 4] == 1 and scan[1, 3, 5] == 1 and scan[0, 3, 6] == 0
    assert scan[0, 3, 0] == 1 and scan[1].sum() == 1  # other rays run to the border
    assert sense(tiles, (3, 3), SensorConfig(lidar=True)).lidar.shape == (2, 7, 7)


def test_sensor_noise_needs_a_generator_and_keeps_known_classes():
    tiles = np.zeros((5, 5), dtype=int)
    with pytest.raises(ValueError):
        sense(tiles, (2, 2), SensorConfig(noise_sd=0.5))
    obs = sense(tiles, (2, 2), SensorConfig(noise_sd=2.0), np.random.default_rng(0))
    seen = obs.tiles[obs.visible]
    assert ((seen >= EMPTY) & (seen <= GOAL)).all() and (seen != EMPTY).any()
