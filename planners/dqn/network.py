"""The paper's Q-network and its state encoding.

Network (Compared Methods, DQN with memory): three 3×3 convolutions with
padding 1 (32, 64, 64 filters), each followed by ReLU, flattened to
64·10·10 = 6,400 features, a 512-unit ReLU layer and four outputs, one per
action in :data:`prism_plan.core.tiles.ACTIONS` order (north, south, east, west).

State: the five one-hot channels of :func:`prism_plan.core.encoding.one_hot`
(empty, wall, slippery, goal, and the always-zero unknown channel) of a tile
map — the memory for ``memory``/``gan`` inputs, the current field of view for
``no-memory`` — plus one position channel that is 1 at the agent's cell.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from prism_plan.core.tiles import ACTIONS, KNOWN_TILES, NUM_CHANNELS

#: Input channels: 5 one-hot tile channels + 1 position channel (paper: 6).
IN_CHANNELS = NUM_CHANNELS + 1
NUM_ACTIONS = len(ACTIONS)
INPUTS = ("memory", "no-memory")


class QNetwork(nn.Module):
    """The paper's DQN: conv 32/64/64 (3×3, pad 1, ReLU) -> FC 512 (ReLU) -> 4 Q-values."""

    def __init__(self, size: int = 10, in_channels: int = IN_CHANNELS) -> None:
        super().__init__()
        self.size = size
        self.conv1 = nn.Conv2d(in_channels, 32, 3, padding=1)
        self.conv2 = nn.Conv2d(32, 64, 3, padding=1)
        self.conv3 = nn.Conv2d(64, 64, 3, padding=1)
        self.fc1 = nn.Linear(64 * size * size, 512)
        self.fc2 = nn.Linear(512, NUM_ACTIONS)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = torch.relu(self.conv1(x))
        h = torch.relu(self.conv2(h))
        h = torch.relu(self.conv3(h))
        h = torch.relu(self.fc1(h.flatten(1)))
        return self.fc2(h)


_CODES = torch.tensor(KNOWN_TILES, dtype=torch.int8).view(1, -1, 1, 1)


def encode_states(tiles: torch.Tensor, positions: torch.Tensor) -> torch.Tensor:
    """(B, 6, H, W) float32 states from (B, H, W) tile codes and (B, 2) positions.

    Channels 0-4 equal :func:`prism_plan.core.encoding.one_hot` (unknown cells all
    zero); channel 5 is the position channel.
    """
    tiles = tiles.to(torch.int8)
    b, h, w = tiles.shape
    out = torch.zeros((b, IN_CHANNELS, h, w), dtype=torch.float32)
    out[:, : len(KNOWN_TILES)] = (tiles.unsqueeze(1) == _CODES).to(torch.float32)
    pos = positions.to(torch.int64)
    out[torch.arange(b), IN_CHANNELS - 1, pos[:, 0], pos[:, 1]] = 1.0
    return out


def encode_state(tiles: np.ndarray, position: tuple[int, int]) -> torch.Tensor:
    """One state, (1, 6, H, W)."""
    return encode_states(torch.from_numpy(np.asarray(tiles, dtype=np.int8))[None],
                         torch.tensor([position], dtype=torch.int64))


def parameter_count(net: nn.Module) -> int:
    return sum(p.numel() for p in net.parameters())
