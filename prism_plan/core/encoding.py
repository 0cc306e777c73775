"""World-model input encoding (Input Encoding): one-hot memory + one-hot view [+ LiDAR].

Each map becomes five channels (empty, wall, slippery, goal, and a fifth that
stays zero because unknown cells are all-zero vectors); memory and the current
observation are concatenated to 10 channels, 12 with the two LiDAR channels.
"""

from __future__ import annotations

import numpy as np

from prism_plan.core.tiles import KNOWN_TILES, NUM_CHANNELS


def one_hot(tiles: np.ndarray) -> np.ndarray:
    """(5, H, W) float32 one-hot of a tile map; unknown (-1) cells are all zero."""
    tiles = np.asarray(tiles)
    out = np.zeros((NUM_CHANNELS, *tiles.shape), dtype=np.float32)
    for channel, code in enumerate(KNOWN_TILES):
        out[channel] = tiles == code
    return out


def encode_input(memory: np.ndarray, observation: np.ndarray,
                 lidar: np.ndarray | None = None) -> np.ndarray:
    """The generator's input tensor: (10, H, W), or (12, H, W) with LiDAR."""
    parts = [one_hot(memory), one_hot(observation)]
    if lidar is not None:
        parts.append(np.asarray(lidar, dtype=np.float32))
    return np.concatenate(parts, axis=0)


def input_channels(lidar: bool) -> int:
    return 2 * NUM_CHANNELS + (2 if lidar else 0)
