"""Which plug-ins run on which grid sizes: the ``supports_size`` hook and the refusal it makes.

A plug-in tied to one grid size (a network whose layers were sized for the grid it
was trained on) declares it with a classmethod on its entry-point class::

    @classmethod
    def supports_size(cls, config, height, width) -> bool: ...

read before the plug-in is built (building it at the wrong size would fail deep in
its loader).  A plug-in without the hook runs on every size.  The core names no
plug-in: :func:`prism_plan.capabilities.runnable` drops a plug-in selected by
default with a warning and refuses one the user named (compare, scaling);
``eval-worldmodel`` refuses with :func:`refusal`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from prism_plan import registry
from prism_plan.errors import UserError
from prism_plan.interfaces import hook

if TYPE_CHECKING:
    from prism_plan.config import Config

#: The registry kind of each condition part, and how a message names it.
_ROLES = {"worldmodel": "world model", "planner": "planner", "policy": "policy"}


class GridSizeError(UserError):
    """A plug-in the user named cannot run on the configured grid size."""


def supports(kind: str, name: str, config: Config, height: int, width: int) -> bool:
    """Whether plug-in ``name`` of registry ``kind`` runs on ``height`` x ``width`` grids."""
    check = hook(registry.load(kind, name), "supports_size")
    return True if check is None else bool(check(config, height, width))


def describe(parts: Sequence[tuple[str, str]]) -> str:
    """``world model 'gan', policy 'dqn-memory'``."""
    return ", ".join(f"{_ROLES.get(kind, kind)} {name!r}" for kind, name in parts)


def refusal(parts: Sequence[tuple[str, str]], height: int, width: int) -> str:
    """The one line that refuses ``parts`` on a ``height`` x ``width`` grid."""
    verb, they, them = ("does", "it is", "it") if len(parts) == 1 else ("do", "they are", "them")
    return (f"{describe(parts)} {verb} not run on {height}x{width} grids (world.size = {height}): {they} "
            "tied to another grid size (the supports_size hook says no, e.g. a network sized for the grid "
            f"it was trained on); leave {them} out, or give {them} checkpoints made for this size")
