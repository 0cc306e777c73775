"""The lockstep engine's batched steps: one array operation for all live episodes of a unit.

:func:`prism_plan.episodes.navigation.run_episodes` calls these when it runs episodes
together (``batch=True``).  Each does for every episode what the
single-episode method of :class:`~prism_plan.episodes.navigation.Episode` does, and
gives the same values: the overlay of the hypothesis on the evidence and the
goal cells (:meth:`Episode.interpret`), the adoption of backtrack resamples
(:meth:`Episode.offer`) and a policy's moves (:meth:`Episode.apply_action`, by
:func:`prism_plan.core.dynamics.step_batch`).  For a stochastic model that draws in list order
(``draws_in_order``), a step's backtrack resamples join the step's one ``predict_batch``
call (:func:`predict_ahead`, :func:`resample_ahead`): 1 call a step instead of up to
4.  Maps that are not plain arrays of one
shape and dtype, or larger than :data:`BATCH_CELLS`, fall back to the single-episode
methods.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from prism_plan.core import dynamics
from prism_plan.contracts.interfaces import MapHypothesis, View, hook
from prism_plan.core.memory import goal_cells
from prism_plan.core.tiles import GOAL, UNKNOWN

if TYPE_CHECKING:
    from collections.abc import Callable

    from prism_plan.episodes.navigation import Episode

    #: Calls the world model's predict_batch for (episodes, views), one entry each (an episode and
    #: its generator may repeat), timing the call and naming the plug-in should it raise.
    Predict = Callable[[list[Episode], list[View]], list[MapHypothesis]]

__all__ = ["BATCH_CELLS", "apply_all", "draws_ahead", "interpret_all", "offer_all", "overlay_all",
           "predict_ahead", "resample_ahead", "stackable"]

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
    """:func:`~prism_plan.core.memory.overlay` for many maps in one operation, with their goal cells.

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
    :func:`~prism_plan.core.dynamics.step_batch` on the stacked true worlds."""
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


def draws_ahead(world_model: Any) -> bool:
    """Whether a step's backtrack resamples may be drawn in the step's one ``predict_batch`` call.

    That needs a stochastic model whose ``predict_batch`` declares ``draws_in_order = True``:
    it consumes each entry's generator in list order, one entry's draws before the next, so a
    generator given k times in a row is left as k ``predict`` calls leave it.
    """
    return (bool(hook(world_model, "stochastic", False)) and bool(hook(world_model, "draws_in_order", False))
            and hook(world_model, "predict_batch") is not None)


def predict_ahead(episodes: Sequence[Episode], views: Sequence[View], resamples: int,
                  predict: Predict) -> tuple[list[MapHypothesis], dict[Episode, list[MapHypothesis]], dict]:
    """Every live episode's hypothesis and, for those that will resample, their ``resamples`` draws,
    from one call.

    Alone, an episode on a revisited cell calls ``predict`` once and then draws up to
    ``resamples`` more from the same generator, stopping at the first adopted draw.  Here
    all of them come from one batch: entry order is the draw order, so the hypotheses are
    the same.  Returns (hypotheses, draws per resampling episode, each such episode's
    generator state before the call, for :func:`resample_ahead` to rewind).
    """
    entries: list[Episode] = []
    entry_views: list[View] = []
    states = {}
    for e, view in zip(episodes, views):
        k = 1
        if e.wants_resample():
            k += resamples
            states[e] = e.model_rng.bit_generator.state
        entries += [e] * k
        entry_views += [view] * k
    out = predict(entries, entry_views)
    hypotheses, draws, i = [], {}, 0
    for e in episodes:
        hypotheses.append(out[i])
        if e in states:
            draws[e] = out[i + 1:i + 1 + resamples]
            i += resamples
        i += 1
    return hypotheses, draws, states


def resample_ahead(draws: dict[Episode, list[MapHypothesis]], states: dict, resamples: int,
                   predict: Predict) -> None:
    """Offer each resampling episode its draws in order (:func:`offer_all`, round by round), then
    leave every generator where drawing alone would have: an episode that adopted draw j < ``resamples``
    would have stopped there, so its generator is set back and advanced by its 1 + j draws again
    (one more call, for the few that adopt early; its hypotheses are the ones already used).
    """
    drawing = list(draws)
    used = {}
    for r in range(resamples):
        if not drawing:
            break
        still = offer_all(drawing, [draws[e][r] for e in drawing])
        kept = set(still)
        for e in drawing:
            if e not in kept:
                used[e] = r + 1
        drawing = still
    replay = [e for e, n in used.items() if n < resamples]
    if not replay:
        return
    entries: list[Episode] = []
    for e in replay:
        e.model_rng.bit_generator.state = states[e]
        entries += [e] * (1 + used[e])
    predict(entries, [e.view for e in entries])
