"""The closed loop of an episode: sense -> world model -> overlay -> plan or explore -> move.

Navigation with Planning, steps 1-5.  If the overlaid map holds exactly one goal
cell and the planner returns a valid path, the agent takes that path's first
move; otherwise (no goal, several goals, no path, an invalid path, a planner
exception or overrun) it takes one exploration step.  A learned policy instead
picks the move itself from the overlaid map.  Success means standing on the
goal within the step cap.

Episodes advance one step at a time (:class:`Episode`), so that many can run
in lockstep (:func:`run_episodes`): every live episode senses, then the world
model is called once for all of them (``predict_batch`` where it exists), then
each plans or, for a policy, one ``act_batch`` call picks every move.  Each
episode draws only from its own generators, so its result does not depend on
which episodes share its batch.  :func:`run_episode` is one episode alone.
"""

from __future__ import annotations

import random
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from prism_plan.core import dynamics
from prism_plan.episodes import budget
from prism_plan.errors import PluginRaised
from prism_plan.episodes import lockstep, outcomes
from prism_plan.core.changes import ChangeTracker
from prism_plan.core.exploration import Explorer
from prism_plan.contracts.interfaces import MapHypothesis, View, hook
from prism_plan.core.connectivity import bfs_moves
from prism_plan.core.memory import Memory, goal_cells, overlay, overlay_belief
from prism_plan.core.paths import InvalidPathError, check_path
from prism_plan.core.sensing import SensorConfig, sense
from prism_plan.core.settings import NavigationConfig, resolve_max_steps
from prism_plan.core.tiles import GOAL, WALL, Cell, TraversalCosts
from prism_plan.episodes.watchdog import TimeLimitExceeded, time_limit
from prism_plan.core.worlds import World

__all__ = ["Episode", "EpisodeResult", "NavigationConfig", "PluginFailure", "bfs_distance", "run_episode",
           "run_episodes"]


#: Maps of at most this many cells keep each cell's noise-free view for revisits (see Episode.observe).
VIEW_CACHE_CELLS = 64 * 64


class PluginFailure(PluginRaised):
    """A world model or policy raised during an episode; names the plug-in (not a user mistake)."""

    def __init__(self, role: str, plugin: Any, exc: BaseException) -> None:
        self.role = role
        self.plugin = getattr(plugin, "name", None) or type(plugin).__name__
        self.original = exc
        super().__init__(f"{role} {self.plugin!r} raised {type(exc).__name__}: {exc}")

    def named(self, name: str) -> str:
        """The message with the plug-in called ``name``: the name it was registered under, which a
        subclass's inherited ``name`` attribute (``memory`` of a memory-only subclass) is not."""
        return f"{self.role} {name!r} raised {type(self.original).__name__}: {self.original}"


@dataclass
class EpisodeResult:
    """Everything one episode produced; one row of the results database."""

    success: bool
    steps: int
    path: list[Cell]
    shortest: int
    planned_steps: int = 0
    fallback_steps: int = 0
    policy_steps: int = 0
    planner_calls: int = 0
    planner_failures: int = 0
    failure_reasons: dict[str, int] = field(default_factory=dict)
    resamples_adopted: int = 0
    bumps: int = 0
    terminated: str = ""
    plan_time_s: float = 0.0
    model_time_s: float = 0.0
    last_hypothesis: np.ndarray | None = None
    last_memory: np.ndarray | None = None
    max_steps: int | None = None
    """This episode's step cap when the world sets its own (a MovingAI scenario's), else None."""

    def steps_all(self, cap: int) -> int:
        """Steps as the paper's all-episode mean counts them (failures: the cap)."""
        return self.steps if self.success else cap

    @property
    def excess(self) -> int | None:
        """Executed moves beyond the BFS shortest path (successes only)."""
        return self.steps - self.shortest if self.success else None

    def count(self, reason: str) -> None:
        self.failure_reasons[reason] = self.failure_reasons.get(reason, 0) + 1


def bfs_distance(tiles: np.ndarray, start: Cell, goal: Cell) -> int:
    """Unweighted 4-connected shortest-path length on the true world (-1: unreachable)."""
    h, w = tiles.shape
    dist = {start: 0}
    frontier = [start]
    while frontier:
        nxt = []
        for r, c in frontier:
            if (r, c) == goal:
                return dist[(r, c)]
            for nr, nc in ((r - 1, c), (r + 1, c), (r, c + 1), (r, c - 1)):
                if 0 <= nr < h and 0 <= nc < w and tiles[nr, nc] != WALL and (nr, nc) not in dist:
                    dist[(nr, nc)] = dist[(r, c)] + 1
                    nxt.append((nr, nc))
        frontier = nxt
    return -1


def _goal_set(tiles: np.ndarray) -> frozenset[Cell]:
    return frozenset(goal_cells(tiles))


def _infer_kind(decision: Any) -> str:
    return "policy" if hasattr(decision, "act") and not hasattr(decision, "plan") else "planner"


def _per_episode(plugin: Any, seed: int) -> Any:
    """The plug-in object one episode uses: its own (``for_episode``) or the shared one, seeded."""
    for_episode = hook(plugin, "for_episode")
    if for_episode is not None:
        return for_episode(seed)
    seed_hook = hook(plugin, "seed")
    if seed_hook is not None:
        seed_hook(seed)
    return plugin


class Episode:
    """One episode's state, advanced a step at a time.

    ``seed`` drives every random choice the agent makes: the exploration
    shuffle uses ``random.Random(seed)`` (the paper's seeded Python RNG); the
    world model and sensor noise draw from NumPy generators spawned from it.
    """

    def __init__(self, world: World, world_model: Any, decision: Any, seed: int, *, kind: str,
                 navigation: NavigationConfig, sensors: SensorConfig, costs: TraversalCosts,
                 connectivity: int = 4) -> None:
        self.world, self.kind = world, kind
        if navigation.max_steps <= 0:  # auto: the size-scaled cap (load_config resolves it for runs)
            navigation = replace(navigation, max_steps=resolve_max_steps(navigation.max_steps, *world.tiles.shape))
        self.nav, self.sensors, self.costs = navigation, sensors, costs
        # [world] connectivity: planned paths, exploration, moves and the shortest path follow it
        self.connectivity = connectivity
        self.max_steps = getattr(world, "max_steps", None) or navigation.max_steps  # a scenario's own cap
        self.world_model = _per_episode(world_model, seed)
        self.decision = _per_episode(decision, seed)
        self.model_rng, self.noise_rng = (np.random.default_rng(s)
                                          for s in np.random.SeedSequence(seed).spawn(2))
        self.explorer = Explorer(random.Random(seed), history=navigation.history, connectivity=connectivity)
        self.memory = Memory(world.tiles.shape)
        if getattr(world, "goal_known", False):  # a MovingAI query: the goal cell is given, the terrain is not
            self.memory.tiles[world.goal] = GOAL
        self._sensed: dict[Cell, Any] = {}
        # Views are kept per cell only on small maps: a full-size view per visited cell of a 512x512
        # map would hold gigabytes (the views are the same either way).
        self._cache_views = self.sensors.noise_sd == 0.0 and world.tiles.size <= VIEW_CACHE_CELLS
        self._memory_view: np.ndarray | None = None
        self.pos = world.start
        self.visits: list[Cell] = [self.pos]
        self._visited: set[Cell] = {self.pos}
        self._revisit = False  # the current cell was stood on before this step
        self.result = EpisodeResult(success=False, steps=0, path=[self.pos],
                                    shortest=bfs_moves(world.tiles, world.start, world.goal, connectivity, WALL),
                                    max_steps=getattr(world, "max_steps", None))
        self.stochastic = bool(hook(world_model, "stochastic", False))
        # A memory-less ablation may declare that only the current view is evidence.
        self.observation_only = hook(world_model, "overlay_source", "memory") == "observation"
        self.uses_belief = kind == "planner" and bool(hook(decision, "uses_belief", False))
        # Change hints (prism_plan.core.changes) for a planner that accepts them; exact only when the
        # world model's hypothesis moves only where the evidence moves.
        self.changes: ChangeTracker | None = None
        if kind == "planner" and hook(decision, "accepts_changes", False):
            exact = bool(hook(world_model, "hypothesis_follows_evidence", False)) and not self.stochastic
            self.changes = ChangeTracker(world.tiles.shape, sensors.radius, exact=exact,
                                         observation_only=self.observation_only)
        self.combined: np.ndarray | None = None
        # The combined map's goal cells as (count, first cell in row-major order), set by the
        # lockstep engine's batched overlay; None: found from the map (the sequential engine).
        self._goal_summary: tuple[int, Cell | None] | None = None
        self._goal_mask: np.ndarray | None = None
        self._index = 0  # the episode's row in the lockstep engine's stack of true worlds
        self.done = self.result.steps >= self.max_steps
        if self.done:
            self._finish()

    # -- one step, in three parts: observe, interpret, move ------------------------------
    def observe(self) -> View:
        """Sense at the current cell, update memory, and return what the agent knows."""
        if self.changes is not None:
            self.changes.sensed(self.pos)
        obs = self._sensed.get(self.pos) if self._cache_views else None
        if obs is None:
            obs = sense(self.world.tiles, self.pos, self.sensors, self.noise_rng)
            if self.sensors.noise_sd == 0.0:
                # Without noise a cell's view of the (fixed) world never changes: a revisit reuses
                # it, and memory (overwrite on sight) already holds it.
                for array in (obs.tiles, obs.visible, obs.lidar):
                    if array is not None:
                        array.flags.writeable = False
                if self._cache_views:
                    self._sensed[self.pos] = obs
            self.memory.update(obs)
            self._memory_view = None
        if self._memory_view is None:  # the view's memory: a read-only copy, new when memory changed
            self._memory_view = self.memory.tiles.copy()
            self._memory_view.flags.writeable = False
        self._evidence = obs.tiles if self.observation_only else self._memory_view
        self.view = View(memory=self._memory_view, observation=obs.tiles, visible=obs.visible,
                         lidar=obs.lidar, position=self.pos, visits=tuple(self.visits),
                         step=self.result.steps)
        return self.view

    def interpret(self, hypothesis: MapHypothesis) -> np.ndarray:
        """Overlay the evidence on the world model's hypothesis (resampling aside)."""
        t0 = time.perf_counter()
        self.hypothesis = hypothesis
        self.combined = overlay(hypothesis.tiles, self._evidence)
        self._goal_summary = self._goal_mask = None  # the batched overlay's, of an earlier step
        self._goals = _goal_set(self.combined) if self.wants_resample() else None
        self.explorer.record(self.pos)
        self.result.model_time_s += time.perf_counter() - t0
        return self.combined

    def wants_resample(self) -> bool:
        """Backtrack resampling: a stochastic model is redrawn when the agent revisits a cell.

        It serves planning ("adopted for that time step's planning"): a learned
        policy acts on the first draw.
        """
        return (self.stochastic and self.kind == "planner" and self.nav.backtrack_resamples > 0
                and self._revisit)

    def offer(self, draw: MapHypothesis) -> bool:
        """One resample draw: adopted when its goal cells differ; returns whether to stop drawing."""
        t0 = time.perf_counter()
        alternative = overlay(draw.tiles, self._evidence)
        adopted = _goal_set(alternative) != self._goals
        if adopted:
            self.combined, self.hypothesis = alternative, draw
            self._goal_summary = None
            self.result.resamples_adopted += 1
        self.result.model_time_s += time.perf_counter() - t0
        return adopted

    def _adopt(self, draw: MapHypothesis, combined: np.ndarray, goal_mask: np.ndarray,
               summary: tuple[int, Cell | None]) -> None:
        """The batched twin of an adopted :meth:`offer` (the goal mask and summary computed for it)."""
        self.combined, self.hypothesis = combined, draw
        self._goal_mask, self._goal_summary = goal_mask, summary
        self.result.resamples_adopted += 1

    def _predict_one(self) -> MapHypothesis:
        try:
            return self.world_model.predict(self.view, self.model_rng)
        except Exception as exc:
            raise PluginFailure("world model", self.world_model, exc) from exc

    def plan_and_move(self) -> None:
        """A planner's step: plan on the overlaid map and take the first move, or explore."""
        combined = self.combined
        assert combined is not None, "interpret() comes before plan_and_move()"
        nxt: Cell | None = None
        summary = self._goal_summary
        if summary is None:
            goals = goal_cells(combined)
            summary = (len(goals), goals[0] if goals else None)
        count, first_goal = summary
        if self.uses_belief or count == 1:
            goal = first_goal if count == 1 else None
            nxt = self._planned_move(combined, goal)
            if nxt is not None and self._blocked(nxt):
                if self.sensors.noise_sd > 0.0:
                    # A wall the noisy map called free: the agent walks into it (a bump, the step
                    # counts), as the explorer's move does.  Falling back for free would use the
                    # true world the agent never knew (issue 21).
                    self.result.planned_steps += 1
                    self.result.bumps += 1
                    self._move(self.pos)
                    return
                self.result.count(outcomes.Key.MOVE_INTO_WALL)
                nxt = None  # "the planned movement cannot be executed"
        if nxt is None:
            nxt = self.explorer.choose(combined, self.pos)
            if nxt is None:
                self.result.terminated = outcomes.NO_VALID_NEIGHBOUR
                self._finish()
                return
            self.result.fallback_steps += 1
            if self._blocked(nxt):  # a wall the (noisy) map called free: a bump, the step counts
                self.result.bumps += 1
                nxt = self.pos
        else:
            self.result.planned_steps += 1
        self._move(nxt)

    def apply_action(self, action: int) -> None:
        """A policy's step: the environment's one step (:func:`prism_plan.core.dynamics.step`)."""
        outcome = dynamics.step(self.world.tiles, self.pos, int(action), self.connectivity)
        self.result.policy_steps += 1
        self.result.bumps += outcome.bumped  # a bump: the agent stays, the step counts
        self._move(outcome.next_pos)

    def _move(self, nxt: Cell) -> None:
        self.pos = nxt
        self.result.steps += 1
        self.result.path.append(nxt)
        self.visits.append(nxt)
        self._revisit = nxt in self._visited
        self._visited.add(nxt)
        if nxt == self.world.goal:
            self.result.success = True
            self._finish()
        elif self.result.steps >= self.max_steps:
            self._finish()

    def _blocked(self, nxt: Cell) -> bool:
        """The move to ``nxt`` is impossible on the true world: a wall, or (8-connected) a cut corner."""
        if self.connectivity == 4:
            return self.world.tiles[nxt] == WALL
        return not dynamics.legal_move(self.world.tiles, self.pos, nxt)

    def _finish(self) -> None:
        self.done = True
        if not self.result.success and not self.result.terminated:
            self.result.terminated = outcomes.STEP_CAP
        if self.nav.record_maps:
            self.result.last_hypothesis = self.combined
            self.result.last_memory = self.memory.tiles.copy()

    def _planned_move(self, tiles: np.ndarray, goal: Cell | None) -> Cell | None:
        """The first move of the planner's path, or None after recording why not."""
        result, pos = self.result, self.pos
        result.planner_calls += 1
        frozen = tiles.view()
        frozen.flags.writeable = False  # planners are pure: a write raises and counts as a failure
        kwargs = {}
        if self.uses_belief:
            kwargs["belief"] = overlay_belief(self.hypothesis, tiles, self._evidence)
        reason = None
        t0, cpu0 = time.perf_counter(), budget.thread_cpu()
        if self.changes is not None:  # timed with the call: the hint is planning work
            kwargs["changed"] = self.changes.take()
        limit = self.nav.planner_time_limit_s  # CPU seconds; the wall-clock alarm only guards hangs
        try:
            with time_limit(budget.hang_limit_s(limit)):
                answer = self.decision.plan(frozen, pos, goal, self.costs, **kwargs)
        except TimeLimitExceeded:
            answer, reason = None, outcomes.Key.OVER_BUDGET
        except Exception as exc:  # a broken plug-in must not end the run
            answer, reason = None, f"{outcomes.Key.EXCEPTION}:{type(exc).__name__}"
        elapsed, cpu = time.perf_counter() - t0, budget.thread_cpu() - cpu0
        if reason is not None and self.changes is not None:
            self.changes.forget()  # its state may be half-updated: the next hint is None
        result.plan_time_s += elapsed
        if reason is None and budget.over(cpu, limit):
            reason = outcomes.Key.OVER_BUDGET
        if reason is None and answer is None:
            reason = outcomes.Key.NO_PATH
        cells = None
        if reason is None:
            try:
                # A belief planner chooses where it heads: any end cell is accepted.
                end = goal if goal is not None and not self.uses_belief else None
                cells = check_path(answer, tiles, pos, end, self.connectivity)
            except InvalidPathError:
                reason = outcomes.Key.INVALID_PATH
        if reason is not None:
            if outcomes.reason_kind(reason) in outcomes.FAILURE_KEYS:
                result.planner_failures += 1
            result.count(reason)
            return None
        return cells[1] if len(cells) > 1 else None


def _predict_all(world_model: Any, episodes: Sequence[Episode], views: Sequence[View],
                 batch: bool) -> list[MapHypothesis]:
    """One world-model answer per live episode: one batched call where possible."""
    shared = all(e.world_model is world_model for e in episodes)
    predict_batch = hook(world_model, "predict_batch") if batch and shared else None
    if predict_batch is None:
        return [e._predict_one() for e in episodes]
    try:
        hyps = list(predict_batch(list(views), [e.model_rng for e in episodes]))
    except Exception as exc:
        raise PluginFailure("world model", world_model, exc) from exc
    if len(hyps) != len(episodes):
        raise PluginFailure("world model", world_model,
                            ValueError(f"predict_batch returned {len(hyps)} hypotheses for {len(episodes)} views"))
    return hyps


def _timed_predict(world_model: Any, episodes: Sequence[Episode], views: Sequence[View],
                   batch: bool) -> list[MapHypothesis]:
    t0 = time.perf_counter()
    hyps = _predict_all(world_model, episodes, views, batch)
    share = (time.perf_counter() - t0) / len(episodes)
    for e in episodes:
        e.result.model_time_s += share
    return hyps


def _act_all(decision: Any, episodes: Sequence[Episode], batch: bool) -> list[int]:
    shared = all(e.decision is decision for e in episodes)
    act_batch = hook(decision, "act_batch") if batch and shared else None
    try:
        if act_batch is None:
            return [int(e.decision.act(e.combined, e.view)) for e in episodes]
        actions = [int(a) for a in act_batch([e.combined for e in episodes], [e.view for e in episodes])]
    except Exception as exc:
        raise PluginFailure("policy", decision, exc) from exc
    if len(actions) != len(episodes):
        raise PluginFailure("policy", decision,
                            ValueError(f"act_batch returned {len(actions)} actions for {len(episodes)} views"))
    return actions


def run_episodes(
    worlds: Sequence[World],
    world_model: Any,
    decision: Any,
    seeds: Sequence[int],
    *,
    kind: str | None = None,
    batch: bool = True,
    navigation: NavigationConfig | None = None,
    sensors: SensorConfig | None = None,
    costs: TraversalCosts | None = None,
    connectivity: int = 4,
) -> list[EpisodeResult]:
    """Run episodes in lockstep; ``batch=False`` calls only the single-episode methods.

    ``kind`` is the condition's kind (``"planner"`` or ``"policy"``); without it,
    an object with ``act`` and no ``plan`` is taken as a policy.  A world model's
    or policy's exception stops the run as a :class:`PluginFailure` naming it;
    a planner's is a recorded planner failure and the agent explores.
    """
    if len(worlds) != len(seeds):
        raise ValueError(f"{len(worlds)} worlds but {len(seeds)} seeds")
    nav = navigation or NavigationConfig()
    sensor_cfg = sensors or SensorConfig()
    costs = costs or TraversalCosts()
    kind = kind or _infer_kind(decision)
    episodes = [Episode(w, world_model, decision, s, kind=kind, navigation=nav, sensors=sensor_cfg, costs=costs,
                        connectivity=connectivity) for w, s in zip(worlds, seeds)]
    live = [e for e in episodes if not e.done]
    worlds_stacked = None
    # Policy moves in one step_batch: 4-connected grids of one shape (else one step() each).
    if batch and kind == "policy" and connectivity == 4 and lockstep.stackable([w.tiles for w in worlds]):
        worlds_stacked = np.stack([w.tiles for w in worlds])
        for i, e in enumerate(episodes):
            e._index = i
    # A step's prediction and backtrack resamples in one call (lockstep.draws_ahead).
    ahead = batch and nav.backtrack_resamples > 0 and lockstep.draws_ahead(world_model)

    def predict(entries: list[Episode], entry_views: list[View]) -> list[MapHypothesis]:
        return _timed_predict(world_model, entries, entry_views, True)

    while live:
        views = [e.observe() for e in live]
        if ahead:
            hypotheses, draws, states = lockstep.predict_ahead(live, views, nav.backtrack_resamples, predict)
            lockstep.interpret_all(live, hypotheses)
            lockstep.resample_ahead(draws, states, nav.backtrack_resamples, predict)
            drawing = []
        else:
            hypotheses = _timed_predict(world_model, live, views, batch)
            if batch:
                lockstep.interpret_all(live, hypotheses)
            else:
                for e, h in zip(live, hypotheses):
                    e.interpret(h)
            drawing = [e for e in live if e.wants_resample()]
        # Backtrack resampling, one batched draw per round for the episodes still drawing;
        # each episode draws from its own generator in the same order as alone.
        for _ in range(nav.backtrack_resamples):
            if not drawing:
                break
            draws = _timed_predict(world_model, drawing, [e.view for e in drawing], batch)
            if batch:
                drawing = lockstep.offer_all(drawing, draws)
            else:
                drawing = [e for e, d in zip(drawing, draws) if not e.offer(d)]
        if kind == "policy":
            actions = _act_all(decision, live, batch)
            if batch:
                lockstep.apply_all(live, actions, worlds_stacked)
            else:
                for e, action in zip(live, actions):
                    e.apply_action(action)
        else:
            for e in live:
                e.plan_and_move()
        live = [e for e in live if not e.done]
    return [e.result for e in episodes]


def run_episode(
    world: World,
    world_model: Any,
    decision: Any,
    seed: int,
    *,
    kind: str | None = None,
    navigation: NavigationConfig | None = None,
    sensors: SensorConfig | None = None,
    costs: TraversalCosts | None = None,
    connectivity: int = 4,
) -> EpisodeResult:
    """Run one episode alone (the sequential engine); ``seed`` drives every random choice."""
    return run_episodes([world], world_model, decision, [seed], kind=kind, batch=False,
                        navigation=navigation, sensors=sensors, costs=costs, connectivity=connectivity)[0]
