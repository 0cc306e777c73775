"""Where a run's worlds come from: world source objects that draw, size, cap and label them.

A :class:`WorldSource` owns everything about a run's true worlds: how case ``episode`` of
a level is drawn, the grid's shape, each episode's step cap, what the levels mean and
whether the agent knows the goal.  The run resolves its configuration into one source
(:func:`prism_plan.runs.worlds.world_source`); nothing below the run reads the config.

The paper's generator (:class:`GeneratedWorlds`) and MovingAI maps with their scenarios
(:class:`MovingAIWorlds`) are the built-in sources.

``[world] source = "generated"`` (the default) is the paper's protocol: case
``episode`` of randomness level ``r`` is :func:`prism_plan.core.worlds.protocol_world`.

``[world] source = "movingai"`` plays partially observed episodes on one fixed
map (``world.map``) with the starts and goals of a scenario file
(``world.scenarios``); both paths are read relative to the config file that
names them (or are absolute).  The map is the true world; the scenario's goal
cell becomes the goal tile; the agent starts on the scenario's start.

How scenarios fill the protocol's grid of levels x episodes x estimates:

* **Levels are bucket ranges.**  A goal-randomness level means nothing on a
  fixed map, so the ``L = len(protocol.randomness_levels)`` levels stand for
  ``L`` contiguous ranges of the file's distinct buckets (MovingAI buckets grow
  with the optimal length, so higher levels are longer queries): with the
  sorted distinct buckets ``b_0 .. b_{B-1}``, level ``i`` (in ascending level
  order) holds the buckets ``b_j`` with ``floor(i B / L) <= j < floor((i+1) B / L)``.
  The level's value is only its key in the database; reports label it with its
  bucket range.  Fewer distinct buckets than levels is an error.
* **Episodes are scenarios.**  Episode ``e`` of a level is the level's ``e``-th
  scenario in file order; a level plays ``min(protocol.episodes_per_level,
  its scenario count)`` episodes (no scenario is played twice).
* **Estimates** replay the same scenarios with other agent seeds and, for
  learned models, other checkpoints, as on generated worlds.
* **The goal is given** (``world.scenario_goal_known = true``, the default): the
  agent's memory holds the goal cell from the first step, as a MovingAI query
  states its goal; the terrain is unknown until seen.  ``false`` makes the goal
  a tile to find, as on generated worlds.
* **Step cap** per scenario: ``ceil(world.scenario_cap_factor x optimal) +
  world.scenario_cap_extra`` (defaults 4 and 20; ``optimal`` is the file's
  length), in place of ``navigation.max_steps``.

Scenarios whose start is their goal (a genuine DAO file has 1 in 220) are left out;
``compare`` prints a warning that counts them.  Without ``world.scenarios``,
``world.map`` (a map or a folder of maps) plays start/goal pairs drawn as MovingAI
makes them (:mod:`prism_plan.core.drawn_pairs`), seeded by ``protocol.seed`` and the split.

A run folder records the SHA-256 of both files; ``compare`` refuses to add to it
once either file has changed (:func:`check_run_files`).

Units of work on large maps hold fewer episodes (at most ``4,000,000 / cells``
of them, at least 1), so a unit's memory stays bounded; rows do not depend on it.
"""

from __future__ import annotations

import math
import os
from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from prism_plan.errors import UserError
from prism_plan.core.movingai import (
    Scenario,
    check_scenario,
    numbered_scenarios,
    read_map,
    resolve_map,
)
from prism_plan.core.tiles import GOAL
from prism_plan.core import families
from prism_plan.core.settings import resolve_max_steps
from prism_plan.core.worlds import World, WorldConfig, protocol_world

#: Cells a unit of work may hold across its episodes' true worlds (see the module doc).
UNIT_CELLS = 4_000_000


class WorldSourceError(UserError):
    """The map or scenario file of ``[world] source = "movingai"`` is missing or unusable."""


@dataclass(frozen=True)
class ScenarioWorld(World):
    """A true world made from one MovingAI scenario; ``max_steps`` is its own step cap."""

    max_steps: int | None = None
    scenario: Scenario | None = None
    bucket_range: tuple[int, int] = (0, 0)
    goal_known: bool = False
    """The agent's memory holds the goal cell from the start (``world.scenario_goal_known``)."""


@dataclass(frozen=True)
class Level:
    """One protocol level on a fixed map: a range of buckets and its scenarios (indices, file order)."""

    value: float
    buckets: tuple[int, int]
    scenarios: tuple[int, ...]

    @property
    def label(self) -> str:
        lo, hi = self.buckets
        return f"bucket {lo}" if lo == hi else f"buckets {lo}-{hi}"


@dataclass(frozen=True)
class MapSource:
    """A loaded map, its scenarios and their split into the protocol's levels."""

    map_path: Path
    scen_path: Path
    tiles: np.ndarray
    scenarios: tuple[Scenario, ...]
    levels: dict[float, Level]
    skipped: int = 0
    """Scenarios of the file left out because their start is their goal (real files have a few)."""
    drawn: bool = False

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.tiles.shape[0]), int(self.tiles.shape[1]))

    def tiles_of(self, sc: Scenario) -> np.ndarray:
        """The map a scenario plays (one map per scenario file)."""
        return self.tiles

    def hashes(self) -> dict[str, str]:
        import hashlib

        return {role: hashlib.sha256(path.read_bytes()).hexdigest()
                for role, path in (("map", self.map_path), ("scenarios", self.scen_path))}


def resolve_paths(data: dict[str, Any], base: Path) -> dict[str, Any]:
    """A config file's tables with ``world.map`` and ``world.scenarios`` made absolute against ``base``."""
    world = data.get("world")
    if not isinstance(world, dict):
        return data
    fixed = dict(world)
    for key in ("map", "scenarios"):
        value = fixed.get(key)
        if isinstance(value, str) and value and not os.path.isabs(value):
            fixed[key] = str((base / value).resolve())
    return {**data, "world": fixed}


def step_cap(optimal: float, cfg: WorldConfig) -> int:
    """The step cap of a scenario: ``ceil(scenario_cap_factor x optimal) + scenario_cap_extra``."""
    return math.ceil(cfg.scenario_cap_factor * float(optimal) - 1e-9) + int(cfg.scenario_cap_extra)


def split_levels(scenarios: tuple[Scenario, ...], levels: tuple[float, ...], where: str) -> dict[float, Level]:
    """The protocol levels as contiguous ranges of distinct buckets (see the module doc)."""
    buckets = sorted({sc.bucket for sc in scenarios})
    ordered = sorted(float(v) for v in levels)
    if len(buckets) < len(ordered):
        raise WorldSourceError(f"{where}: {len(buckets)} distinct bucket(s) but {len(ordered)} protocol levels; "
                               f"set [protocol] randomness_levels to at most {len(buckets)} values "
                               "(each level stands for a range of buckets)")
    out: dict[float, Level] = {}
    n, m = len(buckets), len(ordered)
    for i, value in enumerate(ordered):
        mine = buckets[i * n // m:(i + 1) * n // m]
        members = tuple(k for k, sc in enumerate(scenarios) if mine[0] <= sc.bucket <= mine[-1])
        out[value] = Level(value, (mine[0], mine[-1]), members)
    return out


@lru_cache(maxsize=8)
def _load(map_name: str, scen_name: str, levels: tuple[float, ...], stamp: tuple) -> MapSource:
    scen_path = Path(scen_name)
    if not scen_path.is_file():
        raise WorldSourceError(f"world.scenarios: {scen_path} does not exist (a relative path is read from "
                               "the config file's folder)")
    numbered = numbered_scenarios(scen_path)
    if not numbered:
        raise WorldSourceError(f"world.scenarios: {scen_path} holds no scenarios")
    map_path = Path(map_name) if map_name else resolve_map(scen_path, numbered[0][1].map, numbered[0][0])
    if not map_path.is_file():
        raise WorldSourceError(f"world.map: {map_path} does not exist (a relative path is read from the "
                               "config file's folder)")
    tiles = read_map(map_path)
    tiles.flags.writeable = False
    for number, sc in numbered:
        check_scenario(scen_path, number, sc, tiles, str(map_path))
    # A query whose start is its goal asks nothing (a genuine DAO file has 1 in 220): left out, counted.
    scenarios = tuple(sc for _, sc in numbered if sc.start != sc.goal)
    if not scenarios:
        raise WorldSourceError(f"world.scenarios: every scenario of {scen_path} has its start on its goal")
    return MapSource(map_path, scen_path, tiles, scenarios, split_levels(scenarios, levels, str(scen_path)),
                     skipped=len(numbered) - len(scenarios))


def _file_stamp(path: str) -> int | None:
    return os.stat(path).st_mtime_ns if path and os.path.isfile(path) else None


def load_map_source(cfg: WorldConfig, levels: tuple[float, ...]) -> MapSource:
    """The map, scenarios and levels of ``cfg`` (source = "movingai"), cached while the files are unchanged."""
    return _load(cfg.map, cfg.scenarios, tuple(levels), (_file_stamp(cfg.map), _file_stamp(cfg.scenarios)))


@lru_cache(maxsize=8)
def _drawn(map_name: str, seed: int, split: str, connectivity: int, levels: tuple[float, ...], stamp: tuple):
    from prism_plan.core.drawn_pairs import DrawnSource, load_drawn

    path, maps, pairs = load_drawn(map_name, seed, split, connectivity)
    return DrawnSource(path, maps, pairs, split_levels(pairs, levels, f"the pairs drawn on {path}"))


def _map_stamp(path: str) -> tuple:
    """Names and modification times of a map file or a folder's .map files (the drawn pairs' cache key)."""
    if os.path.isdir(path):
        return tuple((e.name, e.stat().st_mtime_ns) for e in sorted(os.scandir(path), key=lambda e: e.name)
                     if e.name.endswith(".map"))
    return (_file_stamp(path),)


def load_drawn_source(cfg: WorldConfig, seed: int, split: str, levels: tuple[float, ...]):
    """Pairs drawn on ``cfg.map`` (a map or a folder of maps without scenarios): :mod:`prism_plan.core.drawn_pairs`."""
    return _drawn(cfg.map, int(seed), split, int(cfg.connectivity), tuple(levels), _map_stamp(cfg.map))


class WorldSource(ABC):
    """Where a run's true worlds come from.

    A source draws case ``episode`` of a protocol level, the same world for every
    condition and estimate; it states the grid's shape, each episode's step cap, what
    its levels mean and whether the agent knows the goal from the start.
    """

    #: ``[world] source`` value that selects this source.
    kind: ClassVar[str] = ""
    #: True when every episode plays one fixed map (the report then describes the map).
    fixed_map: ClassVar[bool] = False

    def __init__(self, cfg: WorldConfig, seed: int, levels: tuple[float, ...], episodes_per_level: int,
                 max_steps: int, split: str = "test") -> None:
        """Every source is built from the same settings (a third-party source too).

        ``cfg`` is the ``[world]`` section, ``seed`` the protocol's base seed, ``levels`` and
        ``episodes_per_level`` the protocol's grid, ``max_steps`` the navigation cap (0: auto,
        one step per cell) and ``split`` the protocol's split: ``test`` (the evaluation worlds)
        or ``tune`` (worlds set aside for choosing budgets and architectures).
        """
        if split not in SPLITS:
            raise WorldSourceError(f"protocol.split = {split!r}; accepted: {', '.join(SPLITS)}")
        self.cfg, self.seed, self.split = cfg, int(seed), split
        self.levels = tuple(float(v) for v in levels)
        self.episodes_per_level = int(episodes_per_level)
        self.max_steps = resolve_max_steps(int(max_steps), *self.shape)

    #: Whether the agent knows the goal cell from the first step (the terrain it must still sense).
    goal_known: bool = False

    @property
    @abstractmethod
    def shape(self) -> tuple[int, int]:
        """(height, width) of every true world."""

    @abstractmethod
    def world(self, level: float, episode: int) -> World:
        """The true world of case ``episode`` of ``level`` (read-only tiles)."""

    def episode_count(self, level: float) -> int:
        """Episodes ``level`` plays."""
        return self.episodes_per_level

    def largest_cap(self) -> int:
        """The largest step cap of the run's episodes."""
        return self.max_steps

    def unit_size(self, chunk_size: int) -> int:
        """Episodes per unit of work (rows never depend on it)."""
        return chunk_size

    def level_labels(self) -> dict[float, str] | None:
        """What each level stands for, where it is not a goal-randomness level; None otherwise."""
        return None

    def describe(self) -> dict[str, Any] | None:
        """What a fixed-map source plays, for the report's opening; None for generated worlds."""
        return None

    def file_hashes(self) -> dict[str, str]:
        """SHA-256 of the files the source reads ({} when it reads none)."""
        return {}


#: Generated worlds a process keeps, counted in cells: every condition and estimate of a run plays
#: the same cases, which a 39-condition paper run would otherwise generate 195 times each.
WORLD_CACHE_CELLS = 4_000_000


def _world_keeper():
    """The process's kept generated worlds, held in a closure (issue 21: no plug-in door).

    A module-level dict of true worlds was a door: any plug-in could import this module and
    read the world it was playing (and every later unit's).  Only :class:`GeneratedWorlds`
    reads the kept worlds; the module exposes how many cells are kept and a way to drop them.
    A plug-in runs in the agent's process, so deliberate introspection (frames, ``gc``) still
    reaches any object; :func:`prism_plan.testing.check_no_peeking` is the behavioural guard.
    """
    kept: dict[tuple, World] = {}
    cells = 0

    def keep(key: tuple, make: Any) -> World:
        nonlocal cells
        world = kept.get(key)
        if world is None:
            world = make()
            world.tiles.flags.writeable = False
            if cells + world.tiles.size > WORLD_CACHE_CELLS:
                kept.clear()
                cells = 0
            kept[key] = world
            cells += world.tiles.size
        return world

    def forget() -> None:
        nonlocal cells
        kept.clear()
        cells = 0

    def held() -> int:
        return cells

    return keep, forget, held


_keep_world, forget_generated_worlds, generated_cells = _world_keeper()


class GeneratedWorlds(WorldSource):
    """The paper's generator: case ``episode`` of level ``r`` is :func:`~prism_plan.core.worlds.protocol_world`.

    Generated worlds are kept (read-only) for the process's later units, up to
    :data:`WORLD_CACHE_CELLS` cells; they are the same worlds either way.
    """

    kind = "generated"

    @property
    def shape(self) -> tuple[int, int]:
        return (self.cfg.size, self.cfg.size)

    @property
    def base_seed(self) -> int:
        """The protocol seed of the worlds played: the given one on ``test``, a disjoint range on ``tune``."""
        return self.seed if self.split == "test" else TUNE_SEED_OFFSET + self.seed

    def world(self, level: float, episode: int) -> World:
        key = (float(level), episode, self.base_seed, self.cfg)
        return _keep_world(key, lambda: protocol_world(level, episode, self.base_seed, self.cfg))


class MovingAIWorlds(WorldSource):
    """One fixed MovingAI map with the starts and goals of a scenario file (see the module doc)."""

    kind = "movingai"
    fixed_map = True

    def __init__(self, cfg: WorldConfig, seed: int, levels: tuple[float, ...], episodes_per_level: int,
                 max_steps: int, split: str = "test") -> None:
        if not cfg.scenarios and not cfg.map:
            raise WorldSourceError('world.source = "movingai" needs world.scenarios = "FILE.scen" or '
                                   'world.map = "FILE.map" or "FOLDER" (pairs drawn in buckets)')
        if split not in SPLITS:
            raise WorldSourceError(f"protocol.split = {split!r}; accepted: {', '.join(SPLITS)}")
        if cfg.scenarios and split != "test":
            raise WorldSourceError(f'protocol.split = "{split}": a scenario file holds one set of queries (the test '
                                   'split); leave world.scenarios empty to draw tune pairs on world.map')
        self.source = (load_map_source(cfg, tuple(float(v) for v in levels)) if cfg.scenarios
                       else load_drawn_source(cfg, seed, split, tuple(float(v) for v in levels)))
        super().__init__(cfg, seed, levels, episodes_per_level, max_steps, split)
        self.goal_known = cfg.scenario_goal_known

    @property
    def shape(self) -> tuple[int, int]:
        return self.source.shape

    def episode_count(self, level: float) -> int:
        return min(self.episodes_per_level, len(self.source.levels[float(level)].scenarios))

    def unit_size(self, chunk_size: int) -> int:
        h, w = self.shape
        return max(1, min(chunk_size, UNIT_CELLS // (h * w)))

    def world(self, level: float, episode: int) -> World:
        lv = self.source.levels[float(level)]
        sc = self.source.scenarios[lv.scenarios[episode]]
        tiles = self.source.tiles_of(sc).copy()
        tiles[sc.goal] = GOAL
        tiles.flags.writeable = False  # shared by every condition and estimate, as generated worlds
        return ScenarioWorld(tiles=tiles, start=sc.start, goal=sc.goal, randomness=float(level),
                             max_steps=step_cap(sc.optimal, self.cfg), scenario=sc, bucket_range=lv.buckets,
                             goal_known=self.cfg.scenario_goal_known)

    def largest_cap(self) -> int:
        src = self.source
        return max(step_cap(src.scenarios[k].optimal, self.cfg)
                   for lv in src.levels.values() for k in lv.scenarios[:self.episodes_per_level])

    def level_labels(self) -> dict[float, str]:
        return {v: lv.label for v, lv in self.source.levels.items()}

    def describe(self) -> dict[str, Any]:
        out = describe_map_settings(self.cfg)
        h, w = self.shape
        out.update(map=self.source.map_path.name, shape=f"{w}×{h}", largest_cap=self.largest_cap(),
                   levels=[{"value": f"{v:.2f}", "label": lv.label, "episodes": self.episode_count(v)}
                           for v, lv in sorted(self.source.levels.items())],
                   skipped=self.source.skipped, scenario_count=len(self.source.scenarios))
        if self.source.drawn:
            from prism_plan.core.drawn_pairs import PER_BUCKET

            names = list(self.source.maps)
            out.update(scenarios="", maps=names, per_bucket=PER_BUCKET, seed=self.seed, split=self.split,
                       map=names[0] if len(names) == 1 else f"{self.source.map_path.name}/ ({len(names)} maps)")
        return out

    def file_hashes(self) -> dict[str, str]:
        return self.source.hashes()


def describe_map_settings(cfg: WorldConfig) -> dict[str, Any]:
    """What a MovingAI configuration says, before (or without) reading its files."""
    return {"map": Path(cfg.map).name if cfg.map else "", "scenarios": Path(cfg.scenarios).name if cfg.scenarios else "",
            "connectivity": cfg.connectivity, "factor": f"{cfg.scenario_cap_factor:g}",
            "extra": cfg.scenario_cap_extra, "goal_known": cfg.scenario_goal_known,
            "levels": [], "shape": None}


@dataclass(frozen=True)
class FamilyWorld(World):
    """A true world drawn from a world family; ``goal_known`` as the source says."""

    goal_known: bool = False
    seed: int = 0
    """The world's seed within its family's split (:func:`prism_plan.core.families.world_rng`)."""


class FamilyWorlds(WorldSource):
    """A world family of :mod:`prism_plan.core.families` at ``[world] size``.

    Case ``episode`` of level ``r`` is the world of seed ``split.start + seed x
    EPISODE_STRIDE + episode`` of the family's ``test`` split (``tune``: its
    ``validation`` split), so no evaluation world is ever a training world: training
    draws from the ``train`` split only.  ``[world] family_goal_known`` gives the agent the
    goal cell from the start (as MovingAI queries do); by default it must find it.
    """

    family: ClassVar[str] = ""

    @property
    def shape(self) -> tuple[int, int]:
        return (self.cfg.size, self.cfg.size)

    @property
    def goal_known(self) -> bool:  # type: ignore[override]
        return self.cfg.family_goal_known

    def seeds(self) -> range:
        """The family split this source plays."""
        return families.family(self.family).splits.of("test" if self.split == "test" else "validation")

    def world_seed(self, episode: int) -> int:
        split = self.seeds()
        index = self.seed * EPISODE_STRIDE + int(episode)
        if not 0 <= index < len(split):
            raise WorldSourceError(f"protocol.seed = {self.seed} with {episode + 1} episodes leaves the "
                                   f"{self.family} family's {len(split)}-world split; use a smaller seed")
        return split[index]

    def world(self, level: float, episode: int) -> World:
        seed = self.world_seed(episode)
        drawn = families.draw(self.family, self.cfg.size, level,
                              families.world_rng(self.family, self.cfg.size, level, seed))
        drawn.tiles.flags.writeable = False
        return FamilyWorld(tiles=drawn.tiles, start=drawn.start, goal=drawn.goal, randomness=float(level),
                           goal_known=self.goal_known, seed=seed)

    def level_labels(self) -> dict[float, str]:
        spec = families.family(self.family)
        return {v: f"{spec.parameter} {families.parameters(self.family, self.cfg.size, v):g}" for v in self.levels
                if any(abs(v - x) < 1e-9 for x in families.LEVELS)}


class RoomsWorlds(FamilyWorlds):
    """Rooms joined by doors (:mod:`prism_plan.core.families`: ``rooms``)."""

    kind = family = "rooms"


class MazeWorlds(FamilyWorlds):
    """Corridors of a width (:mod:`prism_plan.core.families`: ``maze``)."""

    kind = family = "maze"


class RandomWorlds(FamilyWorlds):
    """Uniform obstacles at a density (:mod:`prism_plan.core.families`: ``random``)."""

    kind = family = "random"


class WarehouseWorlds(FamilyWorlds):
    """Shelf blocks and aisles (:mod:`prism_plan.core.families`: ``warehouse``)."""

    kind = family = "warehouse"


class CavesWorlds(FamilyWorlds):
    """Cellular-automaton caverns (:mod:`prism_plan.core.families`: ``caves``)."""

    kind = family = "caves"


#: Episodes a protocol seed reserves in a family split: seed s plays split worlds s*STRIDE + e.
EPISODE_STRIDE = 10_000
#: Protocol splits: ``test`` plays the evaluation worlds, ``tune`` a disjoint set for choosing settings.
SPLITS = ("test", "tune")
#: ``tune`` on the paper's generator plays base seed ``TUNE_SEED_OFFSET + protocol.seed``.
TUNE_SEED_OFFSET = 1_000_003
