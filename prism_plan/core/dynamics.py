"""The environment step, defined once: moves, bumps, rewards, termination and truncation.

Every consumer of the grid dynamics calls this module: the evaluation loop's
learned-policy branch (:func:`prism_plan.episodes.navigation.run_episode`), the DQN
trainer's environment (:mod:`planners.dqn.env`) and the Gymnasium environment
(:mod:`prism_plan.envs`).  A policy is therefore evaluated on exactly the
dynamics it was trained on.

The rules (paper, Compared Methods / DQN Baseline):

- Actions are indices into :data:`prism_plan.core.tiles.ACTIONS` (north, south,
  east, west: the order of the DQN's four outputs).
- A move into a wall or off the grid is a *bump*: the agent stays where it is
  and the step still counts.
- Rewards: -0.1 per ordinary step, +10 for the step that reaches the goal,
  -0.5 for a bump.  The goal and bump rewards *replace* the step reward (the
  paper lists three outcomes, not sums).
- Reaching the goal *terminates* the episode; running out of steps (the cap)
  *truncates* it (Gymnasium's distinction: a truncated episode is not a
  terminal state and a learner may bootstrap from it).

Slippery tiles cost more to a planner but move the agent like empty ones.

On an 8-connected grid (``[world] connectivity = 8``) four diagonal actions
follow the straight ones: 4 north-east, 5 north-west, 6 south-east, 7
south-west (:data:`DIAGONAL_ACTIONS`, the order of
:data:`prism_plan.core.connectivity.DIAGONAL`).  A diagonal obeys MovingAI's
rule: it is a bump unless the target and both orthogonal cells it passes are
in bounds and not walls (no corner cutting).  :func:`legal_move` is that rule
for any one move, and the evaluation loop applies it to planned and
exploration moves on the true world.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from prism_plan.core.connectivity import DIAGONAL, check_connectivity
from prism_plan.core.tiles import ACTIONS, GOAL, WALL, Cell

__all__ = ["DIAGONAL_ACTIONS", "NUM_ACTIONS", "PAPER_REWARDS", "Rewards", "RewardsLike", "StepOutcome",
           "legal_move", "reward", "step", "step_batch", "truncated"]

#: Size of the discrete action space (4-connected, the paper's).
NUM_ACTIONS = len(ACTIONS)
#: Actions 4-7 of an 8-connected grid: north-east, north-west, south-east, south-west.
DIAGONAL_ACTIONS: tuple[Cell, ...] = DIAGONAL


@dataclass(frozen=True)
class StepOutcome:
    """What one move did on the true world."""

    next_pos: Cell
    """Where the agent stands after the step (its old cell after a bump)."""
    bumped: bool
    """The move hit a wall or the grid border; the agent stayed."""
    reached_goal: bool
    """The agent stands on the goal after the step: the episode terminates."""

    @property
    def terminated(self) -> bool:
        """Gymnasium's ``terminated``: the goal was reached."""
        return self.reached_goal


class RewardsLike(Protocol):
    """Anything carrying the three reward values (``Rewards``, ``planners.dqn.config.DQNConfig``)."""

    reward_step: float
    reward_goal: float
    reward_bump: float


@dataclass(frozen=True)
class Rewards:
    """The reward of each step outcome; defaults are the paper's."""

    reward_step: float = -0.1
    """Reward per ordinary step (paper: -0.1)."""
    reward_goal: float = 10.0
    """Reward of the step that reaches the goal, in place of the step reward (paper: +10)."""
    reward_bump: float = -0.5
    """Reward of a wall or border bump, in place of the step reward (paper: -0.5)."""


PAPER_REWARDS = Rewards()


def step(tiles: np.ndarray, pos: Cell, action: int, connectivity: int = 4) -> StepOutcome:
    """Apply ``action`` (an index into ``ACTIONS``, or 4-7 diagonals when 8-connected) at ``pos``.

    ``tiles`` is a true world (no unknown cells, one goal cell); the goal is
    reached when the agent stands on the cell coded ``GOAL``.
    """
    a = _action_index(action, check_connectivity(connectivity))
    dr, dc = ACTIONS[a] if a < NUM_ACTIONS else DIAGONAL_ACTIONS[a - NUM_ACTIONS]
    r, c = int(pos[0]), int(pos[1])
    nxt = (r + dr, c + dc)
    bumped = not legal_move(tiles, (r, c), nxt)
    here = (r, c) if bumped else nxt
    return StepOutcome(next_pos=here, bumped=bumped, reached_goal=int(tiles[here]) == GOAL)


def legal_move(tiles: np.ndarray, pos: Cell, nxt: Cell) -> bool:
    """Whether one straight or diagonal move is possible on ``tiles``: the target in bounds and not a
    wall, and for a diagonal both orthogonal cells it passes not walls (no corner cutting)."""
    h, w = tiles.shape
    r, c = pos
    nr, nc = nxt
    if not (0 <= nr < h and 0 <= nc < w) or tiles[nr, nc] == WALL:
        return False
    return r == nr or c == nc or (tiles[nr, c] != WALL and tiles[r, nc] != WALL)


_DELTAS = np.array(ACTIONS, dtype=np.int64)


def step_batch(worlds: np.ndarray, index: np.ndarray, positions: np.ndarray,
               actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`step` on a 4-connected grid for many agents at once: agent ``i`` stands at
    ``positions[i]`` of world ``worlds[index[i]]`` ((N, H, W) true worlds) and takes ``actions[i]``
    (each 0..3, not checked here: the caller checks).  Returns (next positions (B, 2), bumped (B,)),
    the values :func:`step` gives one by one.
    """
    _, h, w = worlds.shape
    nxt = positions + _DELTAS[actions]
    inside = (nxt[:, 0] >= 0) & (nxt[:, 0] < h) & (nxt[:, 1] >= 0) & (nxt[:, 1] < w)
    rows, cols = np.clip(nxt[:, 0], 0, h - 1), np.clip(nxt[:, 1], 0, w - 1)
    bumped = ~inside | (worlds[index, rows, cols] == WALL)
    return np.where(bumped[:, None], positions, nxt), bumped


def reward(outcome: StepOutcome, rewards: RewardsLike = PAPER_REWARDS) -> float:
    """The reward of one step outcome: goal, else bump, else the step reward."""
    if outcome.reached_goal:
        return float(rewards.reward_goal)
    if outcome.bumped:
        return float(rewards.reward_bump)
    return float(rewards.reward_step)


def truncated(outcome: StepOutcome, steps_taken: int, max_steps: int) -> bool:
    """Gymnasium's ``truncated``: the step cap is reached without reaching the goal.

    ``steps_taken`` counts the step that produced ``outcome``.
    """
    return not outcome.reached_goal and steps_taken >= max_steps


def _action_index(action: object, connectivity: int) -> int:
    # ACTIONS[-1] would silently be "west": reject anything that is not 0..3 (0..7 when 8-connected).
    count = NUM_ACTIONS if connectivity == 4 else NUM_ACTIONS + len(DIAGONAL_ACTIONS)
    names = "north, south, east, west" + ("" if connectivity == 4 else ", north-east, north-west, "
                                          "south-east, south-west")
    try:
        a = int(action)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        raise ValueError(f"action must be an integer 0..{count - 1} ({names}), got {action!r}") from None
    if a != action or not 0 <= a < count:
        raise ValueError(f"action must be an integer 0..{count - 1} ({names}), got {action!r}")
    return a
