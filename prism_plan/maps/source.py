"""Where a run's worlds come from: the paper's generator, or a MovingAI map and its scenarios.

``[world] source = "generated"`` (the default) is the paper's protocol: case
``episode`` of randomness level ``r`` is :func:`prism_plan.worlds.protocol_world`.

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

A run folder records the SHA-256 of both files; ``compare`` refuses to add to it
once either file has changed (:func:`check_run_files`).

Units of work on large maps hold fewer episodes (at most ``4,000,000 / cells``
of them, at least 1), so a unit's memory stays bounded; rows do not depend on it.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from prism_plan.errors import UserError
from prism_plan.maps.movingai import (
    Scenario,
    check_scenario,
    numbered_scenarios,
    read_map,
    resolve_map,
)
from prism_plan.tiles import GOAL
from prism_plan.worlds import World, WorldConfig, protocol_world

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

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.tiles.shape[0]), int(self.tiles.shape[1]))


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
        if sc.start == sc.goal:
            raise WorldSourceError(f"{scen_path}:{number}: start and goal are the same cell")
    scenarios = tuple(sc for _, sc in numbered)
    return MapSource(map_path, scen_path, tiles, scenarios, split_levels(scenarios, levels, str(scen_path)))


def load(config: Any) -> MapSource:
    """The map source of a configuration with ``world.source = "movingai"`` (cached while the files are unchanged)."""
    cfg = config.world
    stamp = tuple(os.stat(p).st_mtime_ns if p and os.path.isfile(p) else None for p in (cfg.map, cfg.scenarios))
    return _load(cfg.map, cfg.scenarios, tuple(config.protocol.randomness_levels), stamp)


def is_fixed_map(config: Any) -> bool:
    return config.world.source == "movingai"


def episode_count(config: Any, level: float) -> int:
    """Episodes a level plays: ``protocol.episodes_per_level``, or fewer when a map level has fewer scenarios."""
    if not is_fixed_map(config):
        return config.protocol.episodes_per_level
    return min(config.protocol.episodes_per_level, len(load(config).levels[float(level)].scenarios))


def unit_size(config: Any) -> int:
    """Episodes per unit of work: ``protocol.chunk_size``, fewer on large maps (see the module doc)."""
    if not is_fixed_map(config):
        return config.protocol.chunk_size
    h, w = load(config).shape
    return max(1, min(config.protocol.chunk_size, UNIT_CELLS // (h * w)))


#: Generated worlds a process keeps, counted in cells: every condition and estimate of a run plays
#: the same cases, which a 39-condition paper run would otherwise generate 195 times each.
WORLD_CACHE_CELLS = 4_000_000


def _world_keeper():
    """The process's kept generated worlds, held in a closure (issue 21: no plug-in door).

    A module-level dict of true worlds was a door: any plug-in could import this module and
    read the world it was playing (and every later unit's).  Only :func:`episode_world` reads
    the kept worlds; the module exposes how many cells are kept and a way to drop them.  A
    plug-in runs in the agent's process, so deliberate introspection (frames, ``gc``) still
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


def episode_world(config: Any, level: float, episode: int) -> World:
    """The true world of one episode: a generated protocol case, or a scenario on the map.

    Generated worlds are kept (read-only) for the process's later units, up to
    :data:`WORLD_CACHE_CELLS` cells; they are the same worlds either way.
    """
    if not is_fixed_map(config):
        key = (float(level), episode, config.protocol.seed, config.world)
        return _keep_world(key, lambda: protocol_world(level, episode, config.protocol.seed, config.world))
    src = load(config)
    lv = src.levels[float(level)]
    sc = src.scenarios[lv.scenarios[episode]]
    tiles = src.tiles.copy()
    tiles[sc.goal] = GOAL
    return ScenarioWorld(tiles=tiles, start=sc.start, goal=sc.goal, randomness=float(level),
                         max_steps=step_cap(sc.optimal, config.world), scenario=sc, bucket_range=lv.buckets,
                         goal_known=config.world.scenario_goal_known)


def grid_shape(config: Any) -> tuple[int, int]:
    """The shape of every true world of a run."""
    if is_fixed_map(config):
        return load(config).shape
    return (config.world.size, config.world.size)


def level_labels(config: Any) -> dict[float, str] | None:
    """What each level stands for on a fixed map ("buckets 3-5"); None on generated worlds."""
    if not is_fixed_map(config):
        return None
    try:
        return {v: lv.label for v, lv in load(config).levels.items()}
    except UserError:  # a report of a run whose files have moved: plain level values
        return None


def largest_cap(config: Any) -> int:
    """The largest step cap of a run's episodes (``navigation.max_steps`` on generated worlds)."""
    if not is_fixed_map(config):
        return config.navigation.max_steps
    try:
        src = load(config)
    except UserError:
        return config.navigation.max_steps
    return max(step_cap(src.scenarios[k].optimal, config.world)
               for lv in src.levels.values() for k in lv.scenarios[:config.protocol.episodes_per_level])


def compares_to_paper(config: Any) -> bool:
    """Whether the run's worlds are the paper's (generated, 10x10, 4-connected): reports show the paper's numbers only then."""
    world = config.world
    return world.source == "generated" and world.size == 10 and world.connectivity == 4


def describe(config: Any) -> dict[str, Any] | None:
    """What a fixed-map run plays, for the report's opening; None on generated worlds."""
    if not is_fixed_map(config):
        return None
    cfg = config.world
    out: dict[str, Any] = {"map": Path(cfg.map).name if cfg.map else "", "scenarios": Path(cfg.scenarios).name,
                           "connectivity": cfg.connectivity, "factor": f"{cfg.scenario_cap_factor:g}",
                           "extra": cfg.scenario_cap_extra, "goal_known": cfg.scenario_goal_known,
                           "levels": [], "shape": None}
    try:
        src = load(config)
    except UserError:  # the files have moved since the run: what the configuration says
        return out
    h, w = src.shape
    out.update(map=src.map_path.name, shape=f"{w}×{h}", largest_cap=largest_cap(config),
               levels=[{"value": f"{v:.2f}", "label": lv.label, "episodes": episode_count(config, v)}
                       for v, lv in sorted(src.levels.items())])
    return out


def file_hashes(config: Any) -> dict[str, str]:
    """SHA-256 of the map and scenario files a fixed-map run reads ({} on generated worlds)."""
    import hashlib

    if not is_fixed_map(config):
        return {}
    src = load(config)
    return {role: hashlib.sha256(path.read_bytes()).hexdigest()
            for role, path in (("map", src.map_path), ("scenarios", src.scen_path))}


def check_run_files(store: Any, config: Any, out: Any) -> None:
    """Record the map and scenario files' hashes in a run folder, or refuse when they changed since."""
    current = file_hashes(config)
    if not current:
        return
    stored = store.get_meta("world_files")
    if stored is None:
        store.set_meta("world_files", current)
        return
    changed = [role for role in current if stored.get(role) != current[role]]
    if changed:
        names = ", ".join(f"world.{role} ({Path(getattr(config.world, role) or load(config).map_path).name})"
                          for role in changed)
        raise WorldSourceError(f"{out} holds episodes of other contents of {names}: the file changed since; "
                               "choose a new --out")
