"""A run's configuration resolved into its world source, once, at the top.

Everything below the run gets the :class:`~prism_plan.core.sources.WorldSource` object,
never the whole configuration.  The helpers here are for callers that hold a stored
configuration (reports of an old run folder): they degrade to what the configuration
says when a map file has moved since.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from prism_plan.contracts import registry
from prism_plan.core.sources import WorldSource, WorldSourceError, _file_stamp, describe_map_settings
from prism_plan.errors import UserError

__all__ = ["check_run_files", "compares_to_paper", "describe", "is_fixed_map", "level_labels", "largest_cap",
           "source_class", "world_source"]

_cache: dict[tuple, WorldSource] = {}


def world_source(config: Any) -> WorldSource:
    """The world source of ``config`` (kept per process while its files are unchanged)."""
    world, protocol = config.world, config.protocol
    levels = tuple(float(v) for v in protocol.randomness_levels)
    key = (world, protocol.seed, protocol.split, levels, protocol.episodes_per_level,
           config.navigation.max_steps, _file_stamp(world.map), _file_stamp(world.scenarios))
    source = _cache.get(key)
    if source is None:
        cls = source_class(world.source)
        source = cls(world, protocol.seed, levels, protocol.episodes_per_level, config.navigation.max_steps,
                     protocol.split)
        if not isinstance(source, WorldSource):
            raise registry.PluginError(f"world source {world.source!r} ({cls!r}) is not a WorldSource")
        if len(_cache) > 8:
            _cache.clear()
        _cache[key] = source
    return source


def source_class(name: str) -> type[WorldSource]:
    """The registered world source called ``name`` (``[world] source``); unknown names list the known."""
    return registry.load("world", name)


def compares_to_paper(config: Any) -> bool:
    """Whether the run's worlds are the paper's (generated, 10x10, 4-connected): reports show the paper's numbers only then."""
    world = config.world
    return world.source == "generated" and world.size == 10 and world.connectivity == 4


def level_labels(config: Any) -> dict[float, str] | None:
    """What each level stands for on a fixed map ("buckets 3-5"); None on generated worlds or moved files."""
    if not is_fixed_map(config):
        return None
    try:
        return world_source(config).level_labels()
    except UserError:  # a report of a run whose files have moved: plain level values
        return None


def largest_cap(config: Any) -> int:
    """The largest step cap of a run's episodes (``navigation.max_steps`` where the files have moved)."""
    try:
        return world_source(config).largest_cap()
    except UserError:
        return config.navigation.max_steps


def describe(config: Any) -> dict[str, Any] | None:
    """What a fixed-map run plays, for the report's opening; None on generated worlds."""
    if not is_fixed_map(config):
        return None
    try:
        return world_source(config).describe()
    except UserError:  # the files have moved since the run: what the configuration says
        return describe_map_settings(config.world)


def check_run_files(store: Any, config: Any, out: Any) -> None:
    """Record the source's file hashes in a run folder, or refuse when they changed since."""
    source = world_source(config)
    current = source.file_hashes()
    if not current:
        return
    stored = store.get_meta("world_files")
    if stored is None:
        store.set_meta("world_files", current)
        return
    changed = [role for role in current if stored.get(role) != current[role]]
    if changed:
        map_name = (source.describe() or {}).get("map", "")
        names = ", ".join(f"world.{role} ({Path(getattr(config.world, role)).name or map_name})"
                          for role in changed)
        raise WorldSourceError(f"{out} holds episodes of other contents of {names}: the file changed since; "
                               "choose a new --out")


def is_fixed_map(config: Any) -> bool:
    """Whether ``config``'s source plays one fixed map (read from the configuration alone)."""
    return bool(getattr(source_class(config.world.source), "fixed_map", False))
