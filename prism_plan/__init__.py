"""prism-plan: a comparative toolkit for navigation under partial observability.

The core simulator (tiles, worlds, sensing, memory, encoding, exploration,
the navigation loop), the plug-in registry, the comparison harness and its
results store.  Planners live in the ``planners`` package, world models in
``worldmodels``; both register through entry points.

``from prism_plan import compare`` is the library's entry (:mod:`prism_plan.api`); beside it
``evaluate_world_models``, ``benchmark``, ``scaling_study`` and ``train``, one per command
(``benchmark`` and ``scaling_study``, because ``prism_plan.bench`` and ``prism_plan.scaling``
are modules).
The names below are imported when first used (PEP 562), so ``import prism_plan``
-- and with it ``prism-plan list`` and every ``--help`` -- stays cheap.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_EXPORTS = {
    "Comparison": "prism_plan.api",
    "compare": "prism_plan.api",
    "train": "prism_plan.api",
    "benchmark": "prism_plan.api_bench",
    "evaluate_world_models": "prism_plan.api_eval",
    "scaling_study": "prism_plan.api_scaling",
    "MapHypothesis": "prism_plan.interfaces",
    "Planner": "prism_plan.interfaces",
    "PluginContext": "prism_plan.interfaces",
    "Policy": "prism_plan.interfaces",
    "View": "prism_plan.interfaces",
    "WorldModel": "prism_plan.interfaces",
    "InvalidPathError": "prism_plan.paths",
    "Path": "prism_plan.paths",
    "validate_path": "prism_plan.paths",
    "World": "prism_plan.worlds",
    "generate_world": "prism_plan.worlds",
}

__all__ = [  # noqa: RUF022  (grouped as _EXPORTS)
    "Comparison", "compare", "train", "benchmark", "evaluate_world_models", "scaling_study",
    "MapHypothesis", "Planner", "PluginContext", "Policy", "View", "WorldModel",
    "InvalidPathError", "Path", "validate_path", "World", "generate_world", "__version__",
]

if TYPE_CHECKING:
    from prism_plan.api import Comparison, compare, train
    from prism_plan.api_bench import benchmark
    from prism_plan.api_eval import evaluate_world_models
    from prism_plan.api_scaling import scaling_study
    from prism_plan.interfaces import (
        MapHypothesis,
        Planner,
        PluginContext,
        Policy,
        View,
        WorldModel,
    )
    from prism_plan.paths import InvalidPathError, Path, validate_path
    from prism_plan.worlds import World, generate_world


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'prism_plan' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value  # once imported, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
