"""Which modules are mutated, and which fast tests judge each one.

Only fast, in-process tests are listed: every mutant runs them once
(``pytest -x``), so a module's list should take seconds, not minutes.  Files
that do not exist (yet) are skipped.
"""

from __future__ import annotations

#: Module -> the test files that should kill its mutants.
TARGETS: dict[str, tuple[str, ...]] = {
    "prism_plan.core.memory": ("tests/test_memory.py", "tests/test_overlay_belief.py", "tests/test_sensing.py"),
    "prism_plan.core.exploration": ("tests/test_exploration.py",),
    "prism_plan.core.worlds": ("tests/test_world_generation.py", "tests/test_worlds.py"),
    "prism_plan.core.sensing": ("tests/test_sensing_oracles.py", "tests/test_sensing.py"),
    "prism_plan.core.encoding": ("tests/test_encoding.py", "tests/test_sensing.py"),
    "prism_plan.metrics.summary": ("tests/test_metrics.py",),
    "prism_plan.core.seeds": ("tests/test_seeds.py",),
    "worldmodels.centre_prior": ("tests/test_centre_prior.py",),
    "planners.astar": ("tests/test_astar_reference.py", "tests/test_astar.py", "tests/test_astar_connectivity.py",
                       "tests/test_astar_shapes.py"),
    "prism_plan.episodes.navigation": ("tests/test_episode_rules.py", "tests/test_episode_failures.py", "tests/test_navigation_loop.py",
                              "tests/test_navigation.py", "tests/test_episode_plugins.py", "tests/test_change_hints.py"),
    "prism_plan.core.changes": ("tests/test_change_hints.py",),
    "prism_plan.episodes.lockstep": ("tests/test_lockstep.py", "tests/test_engines.py"),
    "prism_plan.core.dynamics": ("tests/test_dynamics.py", "tests/test_connectivity_loop.py"),
    "prism_plan.contracts.gridsize": ("tests/test_scaling.py",),
    "prism_plan.runs.capabilities": ("tests/test_capabilities.py", "tests/test_scaling.py"),
}
