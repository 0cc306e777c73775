"""prism-plan: a comparative toolkit for navigation under partial observability.

The core simulator (tiles, worlds, sensing, memory, encoding, exploration,
the navigation loop), the plug-in registry, the comparison harness and its
results store.  Planners live in the ``planners`` package, world models in
``worldmodels``; both register through entry points.
"""

from __future__ import annotations

from prism_plan.contracts.interfaces import MapHypothesis, Planner, PluginContext, Policy, View, WorldModel
from prism_plan.core.paths import InvalidPathError, Path, validate_path
from prism_plan.core.worlds import World, generate_world

__version__ = "0.1.0"

__all__ = [
    "InvalidPathError",
    "MapHypothesis",
    "Path",
    "Planner",
    "PluginContext",
    "Policy",
    "View",
    "World",
    "WorldModel",
    "__version__",
    "generate_world",
    "validate_path",
]
