"""An example episode's end state, recomputed from what the store holds: no planner is called.

The report draws an episode's memory and world-model hypothesis at its end.  The
database keeps the path; :func:`retrace` walks that path on the regenerated
world and re-runs what the agent did at every cell except deciding: sensing
(with the episode's own noise generator), the world model (with the episode's
own model generator) and backtrack resampling.  Those draw exactly as in the
episode, because they depend on the cells visited and not on how the moves were
chosen, so the end state equals the episode's own (tested against a replay).

A replay that called the planner again had no time budget (so that the pictures
did not depend on the machine's load), and a planner that never returns hung
the report forever; a planner may also be gone or changed since the run.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from prism_plan.runs.config import Config
from prism_plan.core.dynamics import legal_move
from prism_plan.runs.harness import Condition, build
from prism_plan.runs import worlds as world_source
from prism_plan.episodes.navigation import Episode
from prism_plan.core.seeds import agent_seed
from prism_plan.core.worlds import World


@dataclass(frozen=True)
class Retraced:
    """The regenerated world and the end state along the stored path (None where unavailable)."""

    world: World
    memory: np.ndarray | None
    hypothesis: np.ndarray | None
    note: str = ""


def path_fits(world: World, path: Sequence[Sequence[int]], connectivity: int) -> bool:
    """Whether ``path`` starts at the world's start and each step stays put (a bump) or is one legal move."""
    if not path or tuple(path[0]) != tuple(world.start):
        return False
    for (r0, c0), (r1, c1) in itertools.pairwise(path):
        dr, dc = abs(r1 - r0), abs(c1 - c0)
        if (dr, dc) == (0, 0):
            continue
        if max(dr, dc) > 1 or (connectivity == 4 and dr + dc > 1) or \
                not legal_move(world.tiles, (r0, c0), (r1, c1)):
            return False
    return True


def _sense_and_predict(episode: Episode) -> None:
    """One step's sensing, prediction and backtrack resampling, in the episode loop's order."""
    episode.observe()
    episode.interpret(episode._predict_one())
    for _ in range(episode.nav.backtrack_resamples):
        if not episode.wants_resample() or episode.offer(episode._predict_one()):
            break


def retrace(config: Config, condition: Condition, estimate: int, randomness: float, episode: int,
            path: Sequence[Sequence[int]]) -> Retraced:
    """The end state of a stored episode, recomputed along its stored ``path`` (see the module doc)."""
    world = world_source.world_source(config).world(randomness, episode)
    if not path_fits(world, path, config.world.connectivity):
        return Retraced(world, None, None, "the stored path does not fit the regenerated world (the world's "
                        "generator or map changed since the run), so memory and hypothesis are not shown; "
                        "stored path drawn")
    wm_estimate = estimate if condition.world_model_estimate is None else condition.world_model_estimate
    world_model = build("worldmodel", condition.world_model, config, wm_estimate)
    seed = agent_seed(config.protocol.seed, condition.id, estimate, randomness, episode)
    # No decision module: the stored path says where the agent went.
    state = Episode(world, world_model, None, seed, kind=condition.kind,
                    navigation=replace(config.navigation, record_maps=True), sensors=config.sensors,
                    costs=config.costs, connectivity=config.world.connectivity)
    for cell in path[1:]:
        if state.done:
            break
        _sense_and_predict(state)
        state._move((int(cell[0]), int(cell[1])))
    if state.done:
        return Retraced(world, state.result.last_memory, state.result.last_hypothesis)
    # Ended without a move (no free neighbour to explore): the last cell was sensed and
    # interpreted once more before the episode stopped.
    _sense_and_predict(state)
    return Retraced(world, state.memory.tiles.copy(), state.combined)

