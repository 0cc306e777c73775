"""``check_world_source``: the contract every world source keeps, checked on real worlds.

A third party that registers a source in the entry-point group ``prism_plan.worlds``
calls ``check_world_source(MySource, cfg)`` in its own tests; the toolkit runs it over
every registered source (``tests/test_world_sources_contract.py``).  The checks are
the ones episodes and reports rely on:

* **Determinism**: a second source built from the same settings, and a pickled and
  restored copy (units of work travel to worker processes), draw the same world for
  every (level, episode) under the same seed.
* **Worlds**: tiles of the stated shape, read-only (every condition and estimate
  shares them), exactly one goal tile, on the goal cell; start and goal distinct,
  inside the grid, not on a wall and joined by a path (BFS under the run's
  connectivity); a world's own step cap within :meth:`largest_cap`.
* **Declarations**: ``shape`` two positive whole numbers, ``largest_cap`` at least 1,
  ``levels`` the protocol's, ``episode_count`` within ``episodes_per_level``,
  ``level_labels`` (if any) keyed by the levels, ``goal_known`` a bool.
* **Splits**: the ``tune`` worlds share no (tiles, start, goal) with the ``test``
  worlds.  A source may refuse ``tune`` outright with a :class:`~prism_plan.errors.UserError`
  (a scenario file has no second set of queries); it may never play the test worlds
  on ``tune``.

This module joins :mod:`prism_plan.testing` when the branches meet.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from typing import Any

import numpy as np

from prism_plan.core.connectivity import bfs_moves
from prism_plan.core.sources import WorldSource
from prism_plan.core.tiles import GOAL, WALL
from prism_plan.core.worlds import World, WorldConfig
from prism_plan.errors import UserError

__all__ = ["SourceReport", "check_world_source"]


@dataclass(frozen=True)
class SourceReport:
    """What :func:`check_world_source` checked: worlds per split, and why ``tune`` was refused (if it was)."""

    kind: str
    test_worlds: int
    tune_worlds: int
    tune_refused: str | None


def _fail(cls: type, what: str) -> None:
    raise AssertionError(f"world source {cls.__name__}: {what}")


def _key(world: World) -> tuple:
    return (np.asarray(world.tiles).tobytes(), tuple(np.asarray(world.tiles).shape), tuple(world.start),
            tuple(world.goal))


def _same(a: World, b: World) -> bool:
    return _key(a) == _key(b)


def _check_world(cls: type, source: WorldSource, world: Any, where: str, connectivity: int) -> None:
    if not isinstance(world, World):
        _fail(cls, f"{where}: world() returned {type(world).__name__}, not a World")
    tiles = np.asarray(world.tiles)
    if tuple(tiles.shape) != tuple(source.shape):
        _fail(cls, f"{where}: tiles are {tiles.shape}, the source states shape {source.shape}")
    if world.tiles.flags.writeable:
        _fail(cls, f"{where}: tiles are writeable; every condition shares them, so they must be read-only")
    h, w = tiles.shape
    for name, (r, c) in (("start", world.start), ("goal", world.goal)):
        if not (0 <= r < h and 0 <= c < w):
            _fail(cls, f"{where}: {name} {(r, c)} lies outside the {h}x{w} grid")
        if tiles[r, c] == WALL:
            _fail(cls, f"{where}: {name} {(r, c)} is on a wall")
    if tuple(world.start) == tuple(world.goal):
        _fail(cls, f"{where}: start and goal are the same cell {tuple(world.start)}")
    if tiles[world.goal] != GOAL or int((tiles == GOAL).sum()) != 1:
        _fail(cls, f"{where}: the goal cell must hold the only goal tile")
    if bfs_moves(tiles, world.start, world.goal, connectivity, WALL) <= 0:
        _fail(cls, f"{where}: no {connectivity}-connected path joins start {world.start} and goal {world.goal}")
    cap = getattr(world, "max_steps", None)
    if cap is not None and not 1 <= int(cap) <= source.largest_cap():
        _fail(cls, f"{where}: its step cap {cap} is outside 1..largest_cap() = {source.largest_cap()}")


def _check_declarations(cls: type, source: WorldSource, levels: tuple[float, ...], episodes: int) -> None:
    shape = source.shape
    if not (isinstance(shape, tuple) and len(shape) == 2 and all(isinstance(n, int) and n > 0 for n in shape)):
        _fail(cls, f"shape must be (height, width) of positive ints, got {shape!r}")
    if not isinstance(source.largest_cap(), int) or source.largest_cap() < 1:
        _fail(cls, f"largest_cap() must be a positive int, got {source.largest_cap()!r}")
    if tuple(source.levels) != levels:
        _fail(cls, f"levels {source.levels} are not the protocol's {levels}")
    for level in levels:
        n = source.episode_count(level)
        if not isinstance(n, int) or not 0 <= n <= episodes:
            _fail(cls, f"episode_count({level}) = {n!r} is outside 0..episodes_per_level = {episodes}")
    labels = source.level_labels()
    if labels is not None and not set(labels) <= set(levels):
        _fail(cls, f"level_labels() has keys {sorted(labels)} beyond the levels {levels}")
    if not isinstance(source.goal_known, bool):
        _fail(cls, f"goal_known must be a bool, got {source.goal_known!r}")


def _worlds(cls: type, source: WorldSource, connectivity: int, split: str) -> list[World]:
    again = type(source)(source.cfg, source.seed, source.levels, source.episodes_per_level, 0, split)
    restored = pickle.loads(pickle.dumps(source))
    out = []
    for level in source.levels:
        for episode in range(source.episode_count(level)):
            where = f"{split} level {level} episode {episode}"
            world = source.world(level, episode)
            _check_world(cls, source, world, where, connectivity)
            if not _same(world, again.world(level, episode)):
                _fail(cls, f"{where}: a second source with the same settings drew another world")
            if not _same(world, restored.world(level, episode)):
                _fail(cls, f"{where}: a pickled and restored source drew another world")
            out.append(world)
    return out


def check_world_source(cls: type[WorldSource], cfg: WorldConfig, *, seed: int = 1,
                       levels: tuple[float, ...] = (0.0, 0.5, 1.0), episodes_per_level: int = 3) -> SourceReport:
    """Check ``cls`` against the world-source contract (module doc); raises ``AssertionError`` naming the breach.

    ``cfg`` is the ``[world]`` section the source reads (its ``source`` need not name
    ``cls``); ``seed``, ``levels`` and ``episodes_per_level`` are the protocol's.  Every
    world of both splits is drawn, so keep the grid small.
    """
    if not (isinstance(cls, type) and issubclass(cls, WorldSource)):
        raise TypeError(f"{cls!r} is not a WorldSource subclass")
    levels = tuple(float(v) for v in levels)
    source = cls(cfg, seed, levels, episodes_per_level, 0, "test")
    _check_declarations(cls, source, levels, episodes_per_level)
    test = _worlds(cls, source, cfg.connectivity, "test")
    if not test:
        _fail(cls, "draws no worlds at all")
    try:
        tune_source = cls(cfg, seed, levels, episodes_per_level, 0, "tune")
    except UserError as exc:
        return SourceReport(cls.kind, len(test), 0, str(exc))
    _check_declarations(cls, tune_source, levels, episodes_per_level)
    tune = _worlds(cls, tune_source, cfg.connectivity, "tune")
    shared = {_key(w) for w in test} & {_key(w) for w in tune}
    if shared:
        _fail(cls, f"{len(shared)} world(s) of the tune split are also test worlds")
    return SourceReport(cls.kind, len(test), len(tune), None)
