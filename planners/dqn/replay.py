"""Uniform experience replay with wrap-around (paper: capacity 10,000).

States are stored compactly as int8 tile maps plus positions and one-hot
encoded only when sampled.
"""

from __future__ import annotations

import numpy as np


class ReplayBuffer:
    """A ring buffer of (state, action, reward, done, next state) transitions."""

    FIELDS = ("tiles", "pos", "action", "reward", "done", "next_tiles", "next_pos")

    def __init__(self, capacity: int, shape: tuple[int, int]) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity!r}")
        self.capacity = int(capacity)
        self.tiles = np.zeros((capacity, *shape), dtype=np.int8)
        self.next_tiles = np.zeros((capacity, *shape), dtype=np.int8)
        self.pos = np.zeros((capacity, 2), dtype=np.int64)
        self.next_pos = np.zeros((capacity, 2), dtype=np.int64)
        self.action = np.zeros(capacity, dtype=np.int64)
        self.reward = np.zeros(capacity, dtype=np.float32)
        self.done = np.zeros(capacity, dtype=np.float32)
        #: Optional cache of max_a Q_target(next state), maintained by the trainer.
        self.next_value = np.zeros(capacity, dtype=np.float32)
        self.next_index = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(self, tiles: np.ndarray, pos: tuple[int, int], action: int, reward: float, done: bool,
            next_tiles: np.ndarray, next_pos: tuple[int, int], next_value: float = 0.0) -> int:
        """Store a transition; returns its slot."""
        i = self.next_index
        self.next_value[i] = next_value
        self.tiles[i] = tiles
        self.pos[i] = pos
        self.action[i] = action
        self.reward[i] = reward
        self.done[i] = float(done)
        self.next_tiles[i] = next_tiles
        self.next_pos[i] = next_pos
        self.next_index = (i + 1) % self.capacity  # wrap around: overwrite the oldest
        self.size = min(self.size + 1, self.capacity)
        return i

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = rng.integers(0, self.size, size=batch_size)
        out = {name: getattr(self, name)[idx] for name in self.FIELDS}
        out["next_value"] = self.next_value[idx]
        return out

    def state_dict(self) -> dict[str, object]:
        out: dict[str, object] = {name: getattr(self, name)[: self.size].copy() for name in self.FIELDS}
        out.update(capacity=self.capacity, next_index=self.next_index, size=self.size)
        return out

    def load_state_dict(self, state: dict[str, object]) -> None:
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"replay buffer capacity {state['capacity']} does not match the "
                             f"configured {self.capacity}")
        size = int(state["size"])
        for name in self.FIELDS:
            getattr(self, name)[:size] = state[name]
        self.size, self.next_index = size, int(state["next_index"])
