"""OMPL planner settings (the ``[ompl]`` section).  The paper uses only A*: none of these are its values."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

MOTION_CHECKS = ("grid", "discrete")
TERMINATIONS = ("iterations", "time")


@dataclass(frozen=True)
class OMPLConfig:
    """How OMPL's planners are run on the grid."""

    #: The quick profile halves the optimizing planners' rounds (costs stay within a few % of A* on 10x10).
    PROFILES: ClassVar[dict[str, dict[str, Any]]] = {"quick": {"optimizing_time_s": 0.001}}

    termination: str = "iterations"
    """How a query stops: "iterations" (counts of planner work, deterministic: rows never depend on the machine's load or a resume; the time limits below are converted to counts at each planner's measured rate, see planners/ompl/termination.py) or "time" (the wall-clock limits themselves, as before) (not the paper's: it uses only A*)."""
    feasibility_iterations: int = 0
    """termination = "iterations": the cap for feasibility planners (and in all for the optimizing ones' rounds), in termination checks; 0 = feasibility_time_s at the planner's measured rate (not the paper's: it uses only A*)."""
    optimizing_iterations: int = 0
    """termination = "iterations": one round of an optimizing planner, in termination checks (PRM*: milestones); 0 = optimizing_time_s at the planner's measured rate (not the paper's: it uses only A*)."""
    fmt_attempts: int = 5
    """termination = "iterations": FMT* runs at most this many times, each with twice the samples (the time limits allowed 5) (not the paper's: it uses only A*)."""
    feasibility_time_s: float = 1.0
    """Time limit for feasibility planners, which stop at their first exact solution (not the paper's)."""
    optimizing_time_s: float = 0.002
    """Time per solve round for anytime optimizing planners (RRT*, PRM*, BIT*); rounds repeat until a solution exists (not the paper's; 2 ms gives costs within ~1 % of A* on 10x10)."""
    motion_check: str = "grid"
    """Motion validity: "grid" (exact grid traversal, one call per motion) or "discrete" (OMPL's sampled check at motion_resolution) (not the paper's: it uses only A*)."""
    motion_resolution: float = 0.01
    """Sampled motion-check resolution as a fraction of the space extent (used when motion_check = "discrete") (not the paper's: it uses only A*)."""
    reuse_paths: bool = True
    """Return the rest of the previous path, without calling OMPL, while map, goal and costs are unchanged and the agent is on it (not the paper's: it uses only A*)."""
    precheck_reachable: bool = True
    """Answer "no path" at once when a grid flood fill finds start and goal disconnected (sampling planners cannot prove it) (not the paper's: it uses only A*)."""
    fmt_samples: int = 30
    """FMT* samples per query, its budget (OMPL's default 1000 is sized for larger spaces; 30 suits 10x10) (not the paper's: it uses only A*)."""
    fmt_retry_s: float = 0.05
    """FMT* time for its first attempt; a failed attempt is retried with twice the samples and time (not the paper's: it uses only A*)."""
    fmt_radius_multiplier: float = 0.7
    """FMT* neighbourhood size relative to the asymptotically optimal k (OMPL's default 1.1; 0.7 halves the time) (not the paper's: it uses only A*)."""
    prm_max_nearest_neighbors: int = 5
    """PRM's connection attempts per new milestone (OMPL's default 10; 5 halves the time on 10x10) (not the paper's: it uses only A*)."""
    bitstar_samples_per_batch: int = 100
    """BIT* samples per batch (OMPL's default) (not the paper's: it uses only A*)."""
    fresh_planner: bool = True
    """Build a new OMPL planner object for every query instead of clearing the previous one (no state carried between queries; clearing saves no measurable time and changes episodes, see planners/ompl/adapter.py) (not the paper's: it uses only A*)."""
    verbose: bool = False
    """Let OMPL print to the console (not the paper's: it uses only A*)."""

    def __post_init__(self) -> None:
        if self.termination not in TERMINATIONS:
            raise ValueError(f"ompl.termination = {self.termination!r}; accepted: {', '.join(TERMINATIONS)}")
        for name in ("feasibility_iterations", "optimizing_iterations"):
            if getattr(self, name) < 0:
                raise ValueError(f"ompl.{name} must be >= 0 (0: from the time limit), got {getattr(self, name)!r}")
        if self.motion_check not in MOTION_CHECKS:
            raise ValueError(f"ompl.motion_check = {self.motion_check!r}; accepted: {', '.join(MOTION_CHECKS)}")
        for name in ("feasibility_time_s", "optimizing_time_s", "motion_resolution", "fmt_radius_multiplier",
                     "fmt_retry_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ompl.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("fmt_samples", "bitstar_samples_per_batch", "prm_max_nearest_neighbors", "fmt_attempts"):
            if getattr(self, name) < 1:
                raise ValueError(f"ompl.{name} must be >= 1, got {getattr(self, name)!r}")
