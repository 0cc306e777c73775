"""The library: one function per command, raising the project's exceptions where a command exits.

``compare`` runs a comparison into a run folder and returns a :class:`Comparison`;
``evaluate_world_models`` (Table 2), ``benchmark`` (planners on known maps), ``scaling_study``
and ``train`` are the other commands' functions.  The CLI parses options and calls these.
"""

from __future__ import annotations

from prism_plan.api.bench import benchmark
from prism_plan.api.comparisons import Comparison, compare, train
from prism_plan.api.evaluation import evaluate_world_models
from prism_plan.api.scaling import scaling_study

__all__ = ["Comparison", "benchmark", "compare", "evaluate_world_models", "scaling_study", "train"]
