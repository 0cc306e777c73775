"""Gymnasium environments of the PRISM task (optional extra: ``pip install -e ".[gym]"``).

Importing this package registers ``prism_plan/Nav-v0`` (:class:`PrismNavEnv`)::

    import gymnasium as gym
    import prism_plan.envs  # registers the ids (Gymnasium 1.x: packages register on import)
    env = gym.make("prism_plan/Nav-v0", observation="memory", render_mode="rgb_array")

or, with no import, ``gym.make("prism_plan.envs:prism_plan/Nav-v0")`` (Gymnasium imports the
module named before the colon).  Gymnasium 1.0 removed the entry-point plug-in loading of
0.2x, so registration on import is the mechanism it offers.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError('prism_plan.envs needs Gymnasium: pip install -e ".[gym]"') from exc

from prism_plan.envs.nav import ACTION_NAMES, OBSERVATIONS, PrismNavEnv, encode_observation

__all__ = ["ACTION_NAMES", "ENV_ID", "OBSERVATIONS", "PrismNavEnv", "encode_observation", "register_envs"]

#: The registered id.
ENV_ID = "prism_plan/Nav-v0"


def register_envs() -> None:
    """Register ``prism_plan/Nav-v0`` with Gymnasium (idempotent)."""
    if ENV_ID not in gymnasium.registry:
        # No TimeLimit wrapper: the step cap is the environment's own truncation (prism_plan.core.dynamics).
        gymnasium.register(id=ENV_ID, entry_point="prism_plan.envs.nav:PrismNavEnv")


register_envs()
