"""The lockstep engine's batched steps: one array operation for all live episodes of a unit.

:func:`prism_plan.navigation.run_episodes` calls these when it runs episodes
together (``batch=True``).  Each does for every episode what the
single-episode method of :class:`~prism_plan.navigation.Episode` does, and
gives the same values: the overlay of the hypothesis on the evidence and the
goal cells (:meth:`Episode.interpret`), the adoption of backtrack resamples
(:meth:`Episode.offer`) and a policy's moves (:meth:`Episode.apply_action`, by
:func:`prism_plan.dynamics.step_batch`).  Maps that are not plain arrays of one
shape and dtype, or larger than :data:`BATCH_CELLS`, fall back to the single-episode
methods.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from prism_plan import dynamics
from prism_plan.interfaces import MapHypothesis
from prism_plan.memory import goal_cells
from prism_plan.tiles import GOAL, UNKNOWN

if TYPE_CHECKING:
    from prism_plan.navigation import Episode

__all__ = ["BATCH_CELLS", "apply_all", "interpret_all", "offer_all", "overlay_all", "stackable"]

#: Maps of more cells than this are overlaid one by one: stacking a unit's 512x512 maps would
#: allocate gigabytes a step for no gain (the per-episode work is large there anyway).
BATCH_CELLS = 64 * 64


def stackable(arrays: Sequence[Any], like: np.ndarray | None = None) -> bool:
    """Whether ``arrays`` are plain 2-D arrays of one dtype and shape (that of ``like`` if given),
    of at most :data:`BATCH_CELLS` cells."""
    first = arrays[0] if like is None else like
    if type(first) is not np.ndarray or first.ndim != 2 or first.size > BATCH_CELLS:
        return False
    return all(type(a) is np.ndarray and a.dtype == first.dtype and a.shape == first.shape for a in arrays)


def overlay_all(hypotheses: Sequence[Any], evidence: Sequence[np.ndarray], with_goals: bool = True):
    """:func:`~prism_plan.memory.overlay` for many maps in one operation, with their goal cells.

    Returns (combined maps (B, H, W), goal masks (B, H, W), one ``(goal count, first goal
    cell)`` per map), the same values as overlaying map by map; None when the maps are not
    plain arrays of one shape and dtype (then the caller overlays one by one).
    ``with_goals=False`` (a policy's step: it reads no goal cells) leaves the last two None.
    """
    if not (stackable(evidence) and stackable(hypotheses, like=evidence[0])):
        return None
    known = np.stack(evidence)
    combined = np.where(known != UNKNOWN, known, np.stack(hypotheses))
    if not with_goals:
        return combined, None, None
    goals = combined == GOAL
    flat = goals.reshape(len(goals), -1)
    width = combined.shape[2]
    summaries = [(n, divmod(f, width) if n else None)
                 for n, f in zip(flat.sum(1).tolist(), flat.argmax(1).tolist())]
    return combined, goals, summaries


def interpret_all(episodes: Sequence[Episode], hypotheses: Sequence[MapHypothesis]) -> None:
    """:meth:`Episode.interpret` for every live episode, the overlay batched."""
    t0 = time.perf_counter()
    planning = episodes[0].kind == "planner"
    batched = overlay_all([h.tiles for h in hypotheses], [e._evidence for e in episodes], with_goals=planning)
    if batched is None:
        for e, h in zip(episodes, hypotheses):
            e.interpret(h)
        return
    combined, goals, summaries = batched
    for i, (e, h) in enumerate(zip(episodes, hypotheses)):
        e.hypothesis, e.combined = h, combined[i]
        if planning:
            e._goal_mask, e._goal_summary = goals[i], summaries[i]
        e.explorer.record(e.pos)
    share = (time.perf_counter() - t0) / len(episodes)
    for e in episodes:
        e.result.model_time_s += share


def offer_all(episodes: Sequence[Episode], draws: Sequence[MapHypothesis]) -> list[Episode]:
    """:meth:`Episode.offer` for every drawing episode, batched; returns those still drawing.

    A draw is adopted when its goal cells differ from the current map's, i.e. when
    the goal masks differ anywhere (the set comparison of :meth:`Episode.offer`).
    """
    t0 = time.perf_counter()
    batched = None
    if all(e._goal_mask is not None for e in episodes):
        batched = overlay_all([d.tiles for d in draws], [e._evidence for e in episodes])
    if batched is None:
        for e in episodes:
            if e._goal_mask is not None:  # interpreted in a batch: the set offer() compares against
                e._goals, e._goal_mask = frozenset(goal_cells(e.combined)), None
        return [e for e, d in zip(episodes, draws) if not e.offer(d)]
    combined, goals, summaries = batched
    current = np.stack([e._goal_mask for e in episodes])
    differ = (goals != current).reshape(len(goals), -1).any(1).tolist()
    still = []
    for i, (e, d) in enumerate(zip(episodes, draws)):
        if differ[i]:
            e._adopt(d, combined[i], goals[i], summaries[i])
        else:
            still.append(e)
    share = (time.perf_counter() - t0) / len(episodes)
    for e in episodes:
        e.result.model_time_s += share
    return still


def apply_all(episodes: Sequence[Episode], actions: Sequence[int], worlds: np.ndarray | None) -> None:
    """:meth:`Episode.apply_action` for every live episode, the moves made by one
    :func:`~prism_plan.dynamics.step_batch` on the stacked true worlds."""
    if worlds is None or not all(type(a) is int and 0 <= a < dynamics.NUM_ACTIONS for a in actions):
        for e, action in zip(episodes, actions):
            e.apply_action(action)  # an action outside 0..3 raises here, as alone
        return
    index = np.array([e._index for e in episodes])
    positions = np.array([e.pos for e in episodes], dtype=np.int64)
    nxt, bumped = dynamics.step_batch(worlds, index, positions, np.array(actions))
    for e, (r, c), bump in zip(episodes, nxt.tolist(), bumped.tolist()):
        e.result.policy_steps += 1
        e.result.bumps += bump  # a bump: the agent stays, the step counts
        e._move((r, c))
