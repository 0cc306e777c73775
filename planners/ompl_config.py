"""OMPL planner settings."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class OMPLConfig:
    """How OMPL's planners are run on the grid."""

    feasibility_time_s: float = 1.0
    """Time limit for feasibility planners, which stop at their first exact solution."""
    optimizing_time_s: float = 0.05
    """Time budget per query for optimizing planners (RRT*, PRM*, BIT*, FMT*), spent whole."""
    motion_resolution: float = 0.01
    """Motion-validity checking resolution as a fraction of the space extent."""
    verbose: bool = False
    """Let OMPL print to the console."""
