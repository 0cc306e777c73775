"""Which plug-ins run on which grid sizes: the ``supports_size`` hook.

A plug-in tied to one grid size (a network whose layers were sized for the grid it
was trained on) declares it with a classmethod on its entry-point class::

    @classmethod
    def supports_size(cls, config, height, width) -> bool: ...

read before the plug-in is built (building it at the wrong size would fail deep in
its loader).  A plug-in without the hook runs on every size.  The core names no
plug-in: :func:`prism_plan.runs.capabilities.runnable` drops a plug-in selected by
default with a warning and refuses one the user named (compare, scaling,
eval-worldmodel through :func:`prism_plan.runs.capabilities.refusal`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from prism_plan.contracts import registry
from prism_plan.contracts.interfaces import hook
from prism_plan.contracts.sealing import seal

if TYPE_CHECKING:
    from prism_plan.runs.config import Config


def supports(kind: str, name: str, config: Config, height: int, width: int) -> bool:
    """Whether plug-in ``name`` of registry ``kind`` runs on ``height`` x ``width`` grids."""
    check = hook(registry.load(kind, name), "supports_size")
    return True if check is None else bool(check(seal(config), height, width))  # no protocol seed
