"""Settings of the belief planners (the ``[belief]`` section).  The paper has none of these."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar


@dataclass(frozen=True)
class BeliefConfig:
    """How ``astar-risk``, ``goal-commit`` and ``hindsight`` read a world model's belief."""

    risk_wall_penalty: float = 1.0
    """astar-risk's lambda: an uncertain cell costs its expected non-wall cost plus lambda * P(wall) / (1 - P(wall)) (not the paper's: it plans on the argmax map)."""
    commit_ratio: float = 0.5
    """goal-commit keeps its goal until that goal's probability falls below this fraction of the best goal's (0 never switches early; 1 always takes the best) (not the paper's)."""
    commit_smoothing: float = 0.5
    """goal-commit's weight of the newest belief in its running goal distribution (1 = the newest alone; below 1 averages a stochastic model's draws over steps) (not the paper's)."""
    hindsight_samples: int = 64
    """Maps hindsight optimises over: the first this many of the world model's samples, or this many drawn from its probabilities when it supplies none (not the paper's)."""

    RANGES: ClassVar[dict[str, tuple[float | None, float | None]]] = {
        "risk_wall_penalty": (0.0, None),
        "commit_ratio": (0.0, 1.0),
        "commit_smoothing": (0.0, 1.0),
        "hindsight_samples": (1, 4096),
    }
    PROFILES: ClassVar[dict[str, dict[str, Any]]] = {
        "smoke": {"hindsight_samples": 8},
    }

    def __post_init__(self) -> None:
        for name, (lo, hi) in self.RANGES.items():
            value = getattr(self, name)
            if (lo is not None and value < lo) or (hi is not None and value > hi):
                raise ValueError(f"belief.{name} = {value!r} is out of range; accepted: "
                                 f"[{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]")


def belief_config(context: Any) -> BeliefConfig:
    """The ``[belief]`` section of a :class:`~prism_plan.contracts.interfaces.PluginContext`'s configuration."""
    return context.config.section("belief")
