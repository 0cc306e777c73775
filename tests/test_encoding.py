"""World-model input encoding: one-hot channels in the tile order, unknown all-zero, LiDAR appended."""

from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core.encoding import encode_input, input_channels, one_hot
from prism_plan.core.tiles import KNOWN_TILES, UNKNOWN


def test_one_hot_matches_an_elementwise_oracle():
    tiles = np.random.default_rng(0).integers(-1, 4, size=(6, 7))
    out = one_hot(tiles)
    assert out.shape == (5, 6, 7) and out.dtype == np.float32
    for r in range(6):
        for c in range(7):
            expected = np.zeros(5, dtype=np.float32)
            if tiles[r, c] != UNKNOWN:
                expected[KNOWN_TILES.index(tiles[r, c])] = 1.0
            np.testing.assert_array_equal(out[:, r, c], expected)


def test_one_hot_accepts_nested_lists():
    np.testing.assert_array_equal(one_hot([[0, -1], [3, 2]]), one_hot(np.array([[0, -1], [3, 2]])))


@pytest.mark.parametrize("lidar", [False, True], ids=["plain", "lidar"])
def test_encode_input_is_memory_then_view_then_lidar(lidar):
    rng = np.random.default_rng(1)
    memory = rng.integers(-1, 4, size=(5, 5))
    view = np.where(rng.random((5, 5)) < 0.5, memory, UNKNOWN)
    scan = rng.random((2, 5, 5)) if lidar else None
    x = encode_input(memory, view, scan)
    assert x.shape == (input_channels(lidar), 5, 5) and x.dtype == np.float32
    np.testing.assert_array_equal(x[:5], one_hot(memory))
    np.testing.assert_array_equal(x[5:10], one_hot(view))
    if lidar:
        np.testing.assert_allclose(x[10:], scan.astype(np.float32))


def test_input_channels_are_ten_and_twelve_with_lidar():
    assert (input_channels(False), input_channels(True)) == (10, 12)
