"""No peeking: :func:`check_no_peeking` reruns episodes in worlds changed where the agent never looked.

An agent that uses only what it senses decides at step ``t`` from its
observations at steps ``0..t``.  So for a few steps ``t`` of every episode,
every cell it had not seen by then is flipped (wall to empty, anything else to
wall), a goal it had not seen is moved to another unseen cell, and the world's
stored randomness is changed; rerun with the same seeds, the moves up to step
``t + 1`` must be identical (for the last step: the whole trajectory, success
included).  Early steps are the telling ones: an oracle that heads for the
true goal sees it in the end, but at step 0 the goal is unseen and moved.

"Seen" is what the sensor returned: the view's visible cells and, with LiDAR,
every cell a ray passed or hit; the cells next to the agent stay as they are
too (a move or a bump finds them out, whatever the sensor's radius).  A flip may still change what the agent sees
(a wall the Bresenham line to a visible cell crosses without being visible
itself blocks that line once flipped): such flips are undone around every
position whose observation changed, until the observations at steps ``0..t``
equal the original's exactly.  What is left changes nothing the agent could
know, so a changed move is a plug-in reading the truth.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from prism_plan.contracts import registry
from prism_plan.testing.cases import BreadthFirstPlanner, GoalGuessModel, render
from prism_plan.testing.rules import ContractError, build, check_config, plugin_name, with_world
from prism_plan.contracts.interfaces import hook
from prism_plan.episodes.navigation import run_episodes
from prism_plan.episodes.outcomes import NO_VALID_NEIGHBOUR
from prism_plan.core.seeds import derive_seed
from prism_plan.core.sensing import LIDAR_DIRECTIONS, SensorConfig, sense
from prism_plan.core.tiles import EMPTY, GOAL, WALL, Cell
from prism_plan.core.worlds import World, protocol_world

__all__ = ["Counterfactual", "check_no_peeking", "counterfactual", "seen_cells"]


#: For a plug-in not repeatable by seed: the moves compared, and the replays and reruns tried.
EARLY = 3
TRIES = 4
MORE = 12  # further replays and reruns of one prefix before a mismatch counts


@dataclass(frozen=True)
class CappedWorld(World):
    """A counterfactual world whose episode stops after ``max_steps`` moves (the compared prefix)."""

    max_steps: int | None = None


@dataclass(frozen=True)
class Counterfactual:
    world: World
    changed: np.ndarray  # H x W bool: the cells whose tile differs from the original world
    goal_moved: bool


def seen_cells(tiles: np.ndarray, positions: Sequence[Cell], sensors: SensorConfig) -> np.ndarray:
    """Every cell the sensor told the agent anything about at ``positions``."""
    exact = replace(sensors, noise_sd=0.0)  # noise changes values, not which cells are seen
    seen = np.zeros(tiles.shape, dtype=bool)
    for pos in set(positions):
        obs = sense(tiles, pos, exact)
        seen |= obs.visible
        if obs.lidar is not None:
            seen |= obs.lidar.any(axis=0)
    return seen


def _observations_equal(a: np.ndarray, b: np.ndarray, pos: Cell, sensors: SensorConfig) -> bool:
    exact = replace(sensors, noise_sd=0.0)  # noise is drawn the same either way; visibility decides
    oa, ob = sense(a, pos, exact), sense(b, pos, exact)
    return (np.array_equal(oa.tiles, ob.tiles) and np.array_equal(oa.visible, ob.visible)
            and (oa.lidar is None or np.array_equal(oa.lidar, ob.lidar)))


def _reach(pos: Cell, shape: tuple[int, int], sensors: SensorConfig) -> np.ndarray:
    """The cells whose tile can change what the agent senses at ``pos``."""
    h, w = shape
    mask = np.zeros(shape, dtype=bool)
    k = int(np.floor(sensors.radius)) + 1
    r, c = pos
    mask[max(r - k, 0):r + k + 1, max(c - k, 0):c + k + 1] = True
    if sensors.lidar:
        for dr, dc in LIDAR_DIRECTIONS:
            rr, cc = r + dr, c + dc
            while 0 <= rr < h and 0 <= cc < w:
                mask[rr, cc] = True
                rr, cc = rr + dr, cc + dc
    return mask


def counterfactual(world: World, positions: Sequence[Cell], sensors: SensorConfig, rng: np.random.Generator,
                   randomness: float) -> Counterfactual:
    """``world`` with every cell unseen from ``positions`` flipped, an unseen goal moved, ``randomness`` stored."""
    tiles = np.array(world.tiles, copy=True)
    positions = list(dict.fromkeys(map(tuple, positions)))
    unseen = ~seen_cells(tiles, positions, sensors)
    for r, c in positions:  # cells it could move into (or bump against) are what moves find out
        unseen[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2] = False
    flipped = np.where(tiles == WALL, EMPTY, WALL)
    goal = tuple(world.goal)
    new_goal = goal
    if unseen[goal]:
        others = [tuple(map(int, c)) for c in np.argwhere(unseen) if tuple(c) != goal]
        if others:
            new_goal = others[int(rng.integers(len(others)))]
    flipped[goal] = EMPTY if new_goal != goal else GOAL
    flipped[new_goal] = GOAL
    change = unseen.copy()
    change[goal] &= new_goal != goal
    while True:
        candidate = np.where(change, flipped, tiles)
        broken = [p for p in positions if not _observations_equal(tiles, candidate, p, sensors)]
        if not broken:
            break
        for p in broken:
            change &= ~_reach(p, tiles.shape, sensors)
        if new_goal != goal and not (change[goal] and change[new_goal]):  # the goal moves whole or not at all
            change[goal] = change[new_goal] = False
            new_goal = goal
    out = np.where(change, flipped, tiles)
    new = World(tiles=out, start=world.start, goal=new_goal, randomness=float(randomness))
    return Counterfactual(new, out != world.tiles, new_goal != goal)


# -- the check ---------------------------------------------------------------------------------------

def _kind(cls: Any) -> str:
    if hasattr(cls, "act") and not hasattr(cls, "plan"):
        return "policy"
    return "planner" if hasattr(cls, "plan") else "worldmodel"


def _trajectory(r: Any, moves: int | None = None) -> tuple:
    """The whole trajectory, or (``moves`` given) its first ``moves`` moves."""
    if moves is not None:
        return tuple(map(tuple, r.path[:moves + 1]))
    return (r.success, r.steps, tuple(map(tuple, r.path)), r.terminated)


def _decision_cells(r: Any) -> list[Cell]:
    """Where the agent stood at each decision (it decides nothing on its last cell unless stuck there)."""
    path = [tuple(p) for p in r.path]
    return path if r.terminated == NO_VALID_NEIGHBOUR else path[:-1]


def _marks(decisions: int) -> list[int]:
    """The steps ``t`` checked: 0, a third, two thirds, and the last decision."""
    last = decisions - 1
    return sorted({0, last // 3, 2 * last // 3, last}) if decisions else []


def check_no_peeking(cls: Any, *, kind: str | None = None, config: Any = None, name: str | None = None,
                     partner: Any = None, levels: Sequence[float] = (0.0, 0.5, 1.0), episodes: int = 2) -> None:
    """Episodes rerun in counterfactual worlds must move the same; raise ``ContractError`` when not.

    ``kind`` ("planner", "worldmodel", "policy") is inferred from the methods when not given.  A
    planner runs with the memory and a guessed goal as its world model (it plans at every step), a
    world model with a breadth-first planner (or give ``partner``, a built plug-in), a policy with
    the registered world model it names.  The worlds are the protocol's cases of the configuration's
    seed, and the plug-in is rebuilt for the reruns with another ``protocol.seed``: one that
    regenerated the worlds from the seed would be caught too.  For a plug-in that declares
    ``deterministic = False`` only the first :data:`EARLY` moves are compared, and a checked prefix
    passes when a rerun matches a replay (:data:`TRIES` of each, up to :data:`MORE` more on a mismatch):
    a probabilistic check, as the plug-in's answers are.
    """
    kind = kind or _kind(cls)
    who = f"{kind} {name or plugin_name(cls)!r}"
    cfg = with_world(check_config(config), source="generated", map="", scenarios="")
    conn = cfg.world.connectivity
    deterministic = bool(hook(cls, "deterministic"))

    def play(c: Any, worlds: list[World], seeds: list[int]) -> list[Any]:
        if kind == "planner":
            wm, decision = partner or GoalGuessModel(), build(cls, c, who)
        elif kind == "worldmodel":
            wm, decision = build(cls, c, who), partner or BreadthFirstPlanner(conn)
        else:
            wm = partner or build(registry.load("worldmodel", hook(cls, "world_model")), c, who,
                                  hook(cls, "world_model_estimate") or 0)
            decision = build(cls, c, who)
        return run_episodes(worlds, wm, decision, seeds, kind="policy" if kind == "policy" else "planner",
                            navigation=c.navigation, sensors=c.sensors, costs=c.costs, connectivity=conn)

    cases = [(float(lv), e) for lv in levels for e in range(episodes)]
    worlds = [protocol_world(lv, e, cfg.protocol.seed, cfg.world) for lv, e in cases]
    seeds = [derive_seed(cfg.protocol.seed, "no-peeking", lv, e) for lv, e in cases]
    # Not repeatable by seed: only the first EARLY moves are compared, against several replays of
    # each (long trajectories of such a plug-in part by chance).
    played = worlds if deterministic else [CappedWorld(**w.__dict__, max_steps=EARLY) for w in worlds]
    replays = [play(cfg, played, seeds) for _ in range(2 if deterministic else TRIES)]
    first = replays[0]
    for (lv, e), a, b in zip(cases, *replays[:2]):
        if deterministic and _trajectory(a) != _trajectory(b):
            raise ContractError(who, "same-seed", f"the same episode played twice took other paths "
                                f"(level {lv}, case {e}): {a.path} vs {b.path}")
    moved = replace(cfg, protocol=replace(cfg.protocol, seed=cfg.protocol.seed + 1))
    rng = np.random.default_rng(1)
    marks = [_marks(len(_decision_cells(r))) for r in first]
    for j in range(max(map(len, marks), default=0)):
        todo = [i for i, m in enumerate(marks) if j < len(m)]
        plan = []
        for i in todo:
            t, cells = marks[i][j], _decision_cells(first[i])
            whole = deterministic and t == len(cells) - 1
            cf = counterfactual(worlds[i], cells[:t + 1], cfg.sensors, rng, randomness=(cases[i][0] + 0.5) % 1.0)
            w = cf.world if whole else CappedWorld(**{**cf.world.__dict__, "max_steps": t + 1})
            plan.append((i, t, whole, cf, w))
        chosen = [seeds[i] for i, *_x in plan]
        reruns = [play(moved, [w for *_x, w in plan], chosen) for _ in range(1 if deterministic else TRIES)]
        for k, (i, t, whole, cf, w) in enumerate(plan):
            moves = None if whole else t + 1
            seen = {_trajectory(rep[i], moves) for rep in replays}
            got = {_trajectory(r[k], moves) for r in reruns}
            for _ in range(0 if deterministic else MORE):  # a chance mismatch: draw more of both
                if seen & got:
                    break
                seen.add(_trajectory(play(cfg, [played[i]], [seeds[i]])[0], moves))
                got.add(_trajectory(play(moved, [w], [seeds[i]])[0], moves))
            if seen & got:
                continue
            a, b = first[i].path, reruns[0][k].path
            part = next((s for s, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
            lv, e = cases[i]
            w = worlds[i]
            raise ContractError(
                who, "no-peeking",
                f"level {lv}, case {e}: after changing the {int(cf.changed.sum())} cells not seen by step {t}"
                f"{' and moving the unseen goal to ' + str(cf.world.goal) if cf.goal_moved else ''}, the moves part "
                f"at step {part - 1}: {a[:part + 1]} vs {b[:part + 1]}",
                f"the true world:\n{render(w.tiles, w.start, w.goal)}\n"
                f"the counterfactual one:\n{render(cf.world.tiles, cf.world.start, cf.world.goal)}")
