"""prism-plan: a comparative toolkit for navigation under partial observability.

The core simulator (tiles, worlds, sensing, memory, encoding, exploration,
the navigation loop), the plug-in registry, the comparison harness and its
results store.  Planners live in the ``planners`` package, world models in
``worldmodels``; both register through entry points.

``from prism_plan import compare`` is the library's entry (:mod:`prism_plan.api`); beside it
``evaluate_world_models``, ``benchmark``, ``scaling_study`` and ``train``, one per command
(``benchmark`` and ``scaling_study``, because ``prism_plan.runs.bench`` and ``prism_plan.runs.scaling``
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
    "Comparison": "prism_plan.api.comparisons",
    "compare": "prism_plan.api.comparisons",
    "train": "prism_plan.api.comparisons",
    "benchmark": "prism_plan.api.bench",
    "evaluate_world_models": "prism_plan.api.evaluation",
    "scaling_study": "prism_plan.api.scaling",
    "MapHypothesis": "prism_plan.contracts.interfaces",
    "Planner": "prism_plan.contracts.interfaces",
    "PluginContext": "prism_plan.contracts.interfaces",
    "Policy": "prism_plan.contracts.interfaces",
    "View": "prism_plan.contracts.interfaces",
    "WorldModel": "prism_plan.contracts.interfaces",
    "InvalidPathError": "prism_plan.core.paths",
    "Path": "prism_plan.core.paths",
    "validate_path": "prism_plan.core.paths",
    "World": "prism_plan.core.worlds",
    "generate_world": "prism_plan.core.worlds",
}

__all__ = [  # noqa: RUF022  (grouped as _EXPORTS)
    "Comparison", "compare", "train", "benchmark", "evaluate_world_models", "scaling_study",
    "MapHypothesis", "Planner", "PluginContext", "Policy", "View", "WorldModel",
    "InvalidPathError", "Path", "validate_path", "World", "generate_world", "__version__",
]

if TYPE_CHECKING:
    from prism_plan.api.comparisons import Comparison, compare, train
    from prism_plan.api.bench import benchmark
    from prism_plan.api.evaluation import evaluate_world_models
    from prism_plan.api.scaling import scaling_study
    from prism_plan.contracts.interfaces import (
        MapHypothesis,
        Planner,
        PluginContext,
        Policy,
        View,
        WorldModel,
    )
    from prism_plan.core.paths import InvalidPathError, Path, validate_path
    from prism_plan.core.worlds import World, generate_world


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'prism_plan' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value  # once imported, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
