"""Which plug-ins run on which grid sizes: the ``supports_size`` hook and the refusal it makes.

A plug-in tied to one grid size (a network whose layers were sized for the grid it
was trained on) declares it with a classmethod on its entry-point class::

    @classmethod
    def supports_size(cls, config, height, width) -> bool: ...

read before the plug-in is built (building it at the wrong size would fail deep in
its loader).  A plug-in without the hook runs on every size.  The core names no
plug-in: :func:`keep_supported` drops a plug-in that was selected by default with a
warning, and refuses one the user named with one line naming every such plug-in.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from typing import TYPE_CHECKING, Any

from prism_plan import registry
from prism_plan.errors import UserError
from prism_plan.interfaces import hook

if TYPE_CHECKING:
    from prism_plan.config import Config
    from prism_plan.harness import Condition

#: The registry kind of each condition part, and how a message names it.
_ROLES = {"worldmodel": "world model", "planner": "planner", "policy": "policy"}


class GridSizeError(UserError):
    """A plug-in the user named cannot run on the configured grid size."""


def grid_shape(config: Config) -> tuple[int, int]:
    """The (height, width) of the configured generated worlds."""
    return config.world.size, config.world.size


def supports(kind: str, name: str, config: Config, height: int, width: int) -> bool:
    """Whether plug-in ``name`` of registry ``kind`` runs on ``height`` x ``width`` grids."""
    check = hook(registry.load(kind, name), "supports_size")
    return True if check is None else bool(check(config, height, width))


def condition_parts(condition: Condition) -> list[tuple[str, str]]:
    """The (kind, name) plug-ins a condition runs: its world model and its planner or policy."""
    return [("worldmodel", condition.world_model), (condition.kind, condition.decision)]


def unsupported(conditions: Sequence[Condition], config: Config, height: int,
                width: int) -> list[tuple[str, str]]:
    """Every (kind, name) among the conditions' plug-ins that cannot run on the grid, in order, once."""
    seen: dict[tuple[str, str], bool] = {}
    for condition in conditions:
        for part in condition_parts(condition):
            if part not in seen:
                seen[part] = supports(*part, config, height, width)
    return [part for part, ok in seen.items() if not ok]


def describe(parts: Sequence[tuple[str, str]]) -> str:
    """``world model 'gan', policy 'dqn-memory'``."""
    return ", ".join(f"{_ROLES.get(kind, kind)} {name!r}" for kind, name in parts)


def refusal(parts: Sequence[tuple[str, str]], height: int, width: int) -> str:
    """The one line that refuses ``parts`` on a ``height`` x ``width`` grid."""
    verb, they, them = ("does", "it is", "it") if len(parts) == 1 else ("do", "they are", "them")
    return (f"{describe(parts)} {verb} not run on {height}x{width} grids (world.size = {height}): {they} "
            "tied to another grid size (the supports_size hook says no, e.g. a network sized for the grid "
            f"it was trained on); leave {them} out, or give {them} checkpoints made for this size")


def keep_supported(conditions: Sequence[Condition], config: Config, explicit: Collection[tuple[str, str]],
                   warn: Callable[[str], Any], height: int | None = None,
                   width: int | None = None) -> list[Condition]:
    """The conditions whose plug-ins all run on the grid.

    A plug-in in ``explicit`` ((kind, name) pairs the user named; a named policy
    counts for its world model too) that cannot run is refused with
    :class:`GridSizeError`; one selected by default is dropped with one ``warn``
    line.
    """
    if height is None or width is None:
        height, width = grid_shape(config)
    bad = unsupported(conditions, config, height, width)
    if not bad:
        return list(conditions)
    named = set(explicit)
    for condition in conditions:
        if condition.kind == "policy" and ("policy", condition.decision) in named:
            named.add(("worldmodel", condition.world_model))
    refused = [part for part in bad if part in named]
    if refused:
        raise GridSizeError(refusal(refused, height, width))
    warn(f"warning: skipping {describe(bad)}: not runnable on {height}x{width} grids (world.size = {height}; "
         "their supports_size hook says no); name them to see why")
    bad_set = set(bad)
    kept = [c for c in conditions if not bad_set.intersection(condition_parts(c))]
    if not kept:
        raise GridSizeError(f"no condition runs on {height}x{width} grids: {refusal(bad, height, width)}")
    return kept
