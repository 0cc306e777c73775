from __future__ import annotations

import random

import numpy as np

from prism_plan.core.exploration import Explorer
from prism_plan.core.tiles import EXPLORATION_ORDER, WALL


def _expected_choice(seed_rng: random.Random, tiles, pos, history):
    """The paper's rule, written out independently: shuffle E,W,S,N; first valid not in history; else first valid."""
    order = list(EXPLORATION_ORDER)
    seed_rng.shuffle(order)
    valid = [(pos[0] + dr, pos[1] + dc) for dr, dc in order
             if 0 <= pos[0] + dr < tiles.shape[0] and 0 <= pos[1] + dc < tiles.shape[1]
             and tiles[pos[0] + dr, pos[1] + dc] != WALL]
    fresh = [c for c in valid if c not in history]
    return (fresh or valid or [None])[0]


def test_exploration_follows_the_paper_rule_step_by_step():
    # A hand-made corridor with a dead end and a loop.
    tiles = np.array([
        [0, 0, 0, 1, 0],
        [0, 1, 0, 1, 0],
        [0, 0, 0, 0, 0],
        [1, 1, 0, 1, 1],
        [0, 0, 0, 1, 0],
    ])
    explorer = Explorer(random.Random(42), history=20)
    oracle_rng = random.Random(42)
    history: list = []
    pos = (4, 0)
    for _ in range(60):
        explorer.record(pos)
        history = (history + [pos])[-20:]
        expected = _expected_choice(oracle_rng, tiles, pos, history)
        got = explorer.choose(tiles, pos)
        assert got == expected
        pos = got


def test_history_is_avoided_until_every_neighbour_was_visited():
    tiles = np.zeros((3, 3), dtype=int)
    explorer = Explorer(random.Random(0))
    explorer.record((1, 1))
    for cell in [(0, 1), (2, 1), (1, 0)]:
        explorer.record(cell)
    assert explorer.choose(tiles, (1, 1)) == (1, 2)  # the only neighbour not in history


def test_revisit_allowed_on_second_pass_and_none_when_walled_in():
    tiles = np.array([[1, 1, 1], [1, 0, 0], [1, 1, 1]])
    explorer = Explorer(random.Random(0))
    explorer.record((1, 2))
    explorer.record((1, 1))
    assert explorer.choose(tiles, (1, 1)) == (1, 2)  # in history, but the only valid one
    sealed = np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]])
    assert explorer.choose(sealed, (1, 1)) is None


def test_history_keeps_only_the_last_twenty_by_default():
    explorer = Explorer(random.Random(0))  # paper: 20 recent positions
    for i in range(25):
        explorer.record((0, i))
    assert list(explorer.history) == [(0, i) for i in range(5, 25)]


def test_a_cell_that_left_the_history_is_fresh_again():
    # On a 1x3 strip, standing in the middle: both ends are in the 20-entry history until the
    # east end, recorded first, is pushed out by one more record.
    tiles = np.zeros((1, 3), dtype=int)
    firsts, seconds = set(), set()
    for seed in range(12):
        explorer = Explorer(random.Random(seed))
        for cell in [(0, 2)] + [(0, 0)] * 18 + [(0, 1)]:
            explorer.record(cell)
        firsts.add(explorer.choose(tiles, (0, 1)))  # both remembered: the shuffle decides
        explorer.record((0, 0))
        seconds.add(explorer.choose(tiles, (0, 1)))  # only the east end is fresh
    assert firsts == {(0, 0), (0, 2)} and seconds == {(0, 2)}


def test_different_seeds_shuffle_differently():
    tiles = np.zeros((3, 3), dtype=int)
    firsts = {Explorer(random.Random(s)).choose(tiles, (1, 1)) for s in range(40)}
    assert firsts == {(0, 1), (2, 1), (1, 0), (1, 2)}
