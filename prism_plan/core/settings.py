"""The core's leaf settings: episode, protocol and harness parameters (no imports of the loop).

They live apart from :mod:`prism_plan.episodes.navigation` and :mod:`prism_plan.runs.harness`
so that :mod:`prism_plan.runs.config` depends only on leaf modules, never on the
code that reads the configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

PAPER_LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)

ENGINES = ("lockstep", "sequential")
EXECUTORS = ("processes", "local", "ray")


@dataclass(frozen=True)
class NavigationConfig:
    """Episode parameters; defaults are the paper's."""

    max_steps: int = 100
    """Step cap per episode (paper: 100 on 10x10); failures count this many steps; 0 = auto, one step per cell
    (H x W: 100 on 10x10, 1,024 on 32x32), see :func:`auto_step_cap`."""
    history: int = 20
    """Recent-position history of the exploration fallback (paper: 20)."""
    backtrack_resamples: int = 3
    """Fresh world-model draws tried when the agent revisits a cell (paper: up to 3; 0 turns it off)."""
    planner_time_limit_s: float = 2.0
    """CPU seconds (of the calling thread) a planner call may use; a call over it is recorded as a planner failure (over-time-budget) and the agent explores; a call still running after 20 x this on the wall clock is interrupted; inf = no budget (not the paper's, which has none; see prism_plan/episodes/budget.py)."""
    record_maps: bool = False
    """Keep the last overlaid hypothesis in the episode record (for report pictures)."""


#: ``navigation.max_steps`` value that asks for the size-scaled cap of :func:`auto_step_cap`.
AUTO_STEPS = 0


def auto_step_cap(height: int, width: int) -> int:
    """The size-scaled step cap: one step per cell, ``height * width``.

    It gives the paper's 100 on 10x10 and keeps the paper's ratio of cap to cells at
    every size (a cap linear in the side, ``10 * size``, lets memory-only A* fail
    10-25 % of 64x64 episodes only for want of steps: its fallback explores a
    4,096-cell map by a walk).
    """
    return int(height) * int(width)


def resolve_max_steps(max_steps: int, height: int, width: int) -> int:
    """``max_steps`` itself, or :func:`auto_step_cap` when it is :data:`AUTO_STEPS`."""
    return auto_step_cap(height, width) if max_steps == AUTO_STEPS else int(max_steps)


@dataclass(frozen=True)
class ProtocolConfig:
    """The evaluation protocol; defaults are the paper's (Experimental Protocols)."""

    randomness_levels: tuple[float, ...] = PAPER_LEVELS
    """Goal-randomness levels (paper: 0, 0.25, 0.5, 0.75, 1)."""
    episodes_per_level: int = 200
    """Episodes per randomness level and estimate (paper: 200)."""
    estimates: int = 5
    """Estimates per condition: checkpoints for learned models, realizations otherwise (paper: 5)."""
    seed: int = 0
    """Base seed from which every world, agent and training seed is derived."""
    split: str = "test"
    """Which worlds the protocol plays: "test" (the evaluation worlds: the paper's for its generator, a family's test split) or "tune" (a disjoint set, for choosing budgets and architectures without touching the test worlds)."""
    chunk_size: int = 200
    """Episodes per unit of work (and per database commit); the lockstep engine steps a unit's episodes together, so larger units give larger batches (not the paper's; results do not depend on it)."""


@dataclass(frozen=True)
class HarnessConfig:
    """How episodes are run (not the paper's: none of these change an episode's rules)."""

    engine: str = "lockstep"
    """"lockstep": a unit's episodes step together and world models/policies are called once per step for all of them; "sequential": one episode after another."""
    executor: str = "processes"
    """Where units run: "processes" (a local process pool), "local" (this process) or "ray" (a Ray cluster); rows are identical."""

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValueError(f"engine = {self.engine!r} is not known; accepted: {', '.join(ENGINES)}")
        if self.executor not in EXECUTORS:
            raise ValueError(f"executor = {self.executor!r} is not known; accepted: {', '.join(EXECUTORS)}")
