"""One OMPL planner behind prism-plan's ``Planner.plan`` contract.

Per planner instance and map shape, one ``SimpleSetup`` (space, validity
checker, motion validator, objective) is built and reused; each query loads the
map into the shared :class:`~planners.ompl.space.GridState`, sets start and goal
at cell centres, builds a fresh planner object (``fresh_planner``; cheap, and no
state leaks between queries) and solves.  The continuous solution is rasterised
to cells and checked/repaired on the grid (:mod:`planners.ompl.grid`): a
returned path never enters a wall or cuts a corner.

Seeds.  Each episode gets its own handle (``for_episode``): its own reused path
and a query counter; before every OMPL query the handle seeds OMPL's
process-global seed generator (``ompl.util.RNG``) from its episode seed and the
query's index, and the query then builds its planner and state sampler, which
draw their seeds from that generator.  A query's randomness so depends only on
its episode and index, not on which episodes' queries ran before it in the
process, and the lockstep engine may interleave OMPL episodes (their world
models batched).  With ``fresh_planner = false`` a planner outlives its queries
and carries RNGs its construction seeded: then there is no ``for_episode``,
the shared instance is seeded once per episode (``seed``) and its episodes run
one at a time.

Why a fresh planner per query rather than ``clear()`` (measured, issue 11):
building one and running ``SimpleSetup.setup()`` costs tens of microseconds,
and a cleared planner measured no faster per OMPL call over whole episodes
(tests/benchmarks/bench_ompl_reuse.py: RRTConnect +2 %, KPIECE1 -38 %,
LBKPIECE1 +9 %, FMT* -2 %, within this machine's noise).  It also cannot keep
episodes identical: ``clear()`` re-allocates the state sampler, whose seed comes
from OMPL's process-global seed generator, but a planner also owns RNGs that
only its construction seeds (KPIECE's goal-bias RNG, the k-centres pivot RNG
of each GNAT nearest-neighbour structure) and the Python bindings cannot
reseed them; even with the seed count matched, 2-3 of 40 RRTConnect, KPIECE1
and LBKPIECE1 episodes differed.

Before calling OMPL, a grid flood fill answers "no path" when start and goal
are disconnected (``precheck_reachable``): a sampling planner cannot prove that
and would spend its whole time cap on such a query.

Path reuse (``OMPLConfig.reuse_paths``): the navigation loop replans at every
step.  When the map, goal and costs are unchanged since the previous call and
the agent stands on the previously returned path, the rest of that path is
returned without calling OMPL.  It is what the plan would be if the planner
had committed to its last answer; switch it off to make every step a fresh
OMPL query.
"""

from __future__ import annotations

import atexit
import time
from math import inf
from typing import ClassVar

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou

from planners.ompl import termination
from planners.ompl.grid import rasterise, reachable, repair
from planners.ompl.space import (
    GridCostObjective,
    GridMotionValidator,
    GridState,
    close_all,
    register_for_cleanup,
    segment_cost,
    validity_checker,
)
from planners.ompl_config import OMPLConfig
from prism_plan.core.paths import Path
from prism_plan.core.tiles import DEFAULT_COSTS, Cell, TraversalCosts

atexit.register(close_all)


class OMPLPlanner:
    """Base class: subclasses name the OMPL planner class and whether it optimizes."""

    name: ClassVar[str] = "ompl"
    planner_class: ClassVar[type]
    #: Optimizing planners spend ``optimizing_time_s`` improving the cost-aware objective;
    #: feasibility planners stop at their first exact solution (and plan for path length).
    optimizing: ClassVar[bool] = False
    #: PRM and PRM* check for solutions on a second C++ thread that would need the GIL to call a
    #: Python objective while the solving thread holds it (a deadlock).  They keep OMPL's C++
    #: path-length objective; PRM* then extracts the cheapest roadmap path under the grid cost.
    threaded: ClassVar[bool] = False
    #: False for FMT*, which is not anytime: it runs once to completion over a fixed
    #: sample set (its budget is ``fmt_samples``), capped by ``feasibility_time_s``.
    anytime: ClassVar[bool] = True
    #: termination = "iterations": termination checks per CPU millisecond that this planner made under
    #: the time limits (measured on 10x10, planners/ompl/README.md); the limits become counts at this rate.
    checks_per_ms: ClassVar[float] = 10.0
    #: The ``deterministic`` hook: the same seed gives the same answers.  False for planners whose
    #: answer depends on wall-clock rounds (anytime optimizing) or thread timing (PRM).
    deterministic: ClassVar[bool] = True

    def __init__(self, config: OMPLConfig | None = None) -> None:
        self.config = config or OMPLConfig()
        if not self.config.verbose:
            ou.setLogLevel(ou.LOG_NONE)
        self._shape: tuple[int, int] | None = None
        self._setup = None
        self._planner = None
        self._needs_new_planner = True
        self._attempt = 0  # FMT* retry index: samples scale by 2 ** attempt
        self._last: tuple | None = None  # (map key, goal, costs, cells, entry cost per cell)
        self.stats = {"queries": 0, "ompl_calls": 0, "reused": 0, "repaired": 0, "rejected": 0,
                      "unreachable": 0}
        self._query_seed: int | None = None  # set by an episode handle before each query
        if not self.config.fresh_planner:
            self.for_episode = None  # a planner kept across queries: seeded per episode, run alone
        register_for_cleanup(self)

    @classmethod
    def from_context(cls, ctx) -> OMPLPlanner:
        return cls(ctx.config.ompl)

    # -- lifecycle -----------------------------------------------------------------------

    def for_episode(self, seed: int) -> _EpisodeHandle:
        """The planner one episode uses: this one, seeded per query from ``seed`` (see the module docstring)."""
        return _EpisodeHandle(self, seed)

    def seed(self, seed: int) -> None:
        """Seed OMPL's RNG (``ompl.util.RNG``) and rebuild the planner so its samplers reseed."""
        ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)  # OMPL ignores seed 0
        self._needs_new_planner = True
        self._last = None

    def close(self) -> None:
        """Release the OMPL objects (also run at interpreter exit)."""
        self._setup = self._planner = self._si = self._objective = self._validator = None
        self._shape = None
        self._needs_new_planner = True

    #: The OMPL objects of a built setup: they do not pickle, and the next query rebuilds them.
    _OMPL_OBJECTS: ClassVar[tuple[str, ...]] = ("_space", "_si", "_setup", "_planner", "_objective", "_validator",
                                                "_grid", "_start", "_goal")

    def __getstate__(self) -> dict:
        """A picklable copy (worker processes): the OMPL objects are left out and rebuilt at its first query.

        A query's answer depends only on its seed, the map and the settings, so the copy answers the same.
        """
        state = {k: v for k, v in self.__dict__.items() if k not in self._OMPL_OBJECTS}
        state.update(_shape=None, _needs_new_planner=True)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        register_for_cleanup(self)

    def _build(self, h: int, w: int) -> None:
        space = ob.RealVectorStateSpace()
        space.addDimension(0.0, float(w))
        space.addDimension(0.0, float(h))
        space.setup()
        ss = og.SimpleSetup(space)
        self._grid = GridState(h, w)
        ss.setStateValidityChecker(validity_checker(self._grid))
        si = ss.getSpaceInformation()
        if self.config.motion_check == "grid":
            self._validator = GridMotionValidator(si, self._grid)
            si.setMotionValidator(self._validator)
        else:
            si.setStateValidityCheckingResolution(self.config.motion_resolution)
            self._validator = None
        self._objective = GridCostObjective(si, self._grid) if self.optimizing and not self.threaded else None
        if self._objective is not None:
            ss.setOptimizationObjective(self._objective)
        self._space, self._si, self._setup = space, si, ss
        self._start, self._goal = space.allocState(), space.allocState()
        self._shape = (h, w)
        self._needs_new_planner = True

    def _configure(self, planner) -> None:
        """Planner-specific parameters (override in subclasses)."""

    def _new_planner(self) -> None:
        planner = self.planner_class(self._si)
        self._configure(planner)
        self._setup.setPlanner(planner)
        self._setup.setup()
        self._planner = planner
        self._needs_new_planner = False

    # -- planning ------------------------------------------------------------------------

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
             costs: TraversalCosts | None = None) -> Path | None:
        tiles = np.asarray(tiles)
        costs = costs or DEFAULT_COSTS
        start, goal = (int(start[0]), int(start[1])), (int(goal[0]), int(goal[1]))
        self.stats["queries"] += 1
        key = (tiles.shape, tiles.dtype.str, tiles.tobytes())
        if self.config.reuse_paths and self._last is not None:
            last_key, last_goal, last_costs, cells, cell_costs = self._last
            if last_key == key and last_goal == goal and last_costs == costs and start in cells:
                i = cells.index(start)
                self.stats["reused"] += 1
                return Path(cells=cells[i:], cost=float(sum(cell_costs[i + 1:])), info={"reused": True})
        h, w = tiles.shape
        if self._shape != (h, w):
            self._build(h, w)
        grid = costs.grid(tiles)
        cost = grid.ravel().tolist()
        if cost[start[0] * w + start[1]] == inf or cost[goal[0] * w + goal[1]] == inf:
            return None
        gx, gy = goal[1] + 0.5, goal[0] + 0.5
        self._grid.load(cost, (gx, gy), grid)
        if start == goal:
            return Path(cells=[start], cost=0.0)
        if self.config.precheck_reachable and not reachable(self._grid.free, w, h, start, goal):
            # Sampling planners cannot prove that no path exists; they would spend
            # the whole time cap on every such query.
            self.stats["unreachable"] += 1
            return None
        if self._query_seed is not None:  # an episode handle's query (fresh_planner: built below)
            ou.RNG.setSeed(self._query_seed)
        if self._needs_new_planner or self.config.fresh_planner:
            self._new_planner()
        self._setup.clear()  # forget the previous query's tree/roadmap and solution paths
        s, g = self._start, self._goal
        s[0], s[1] = start[1] + 0.5, start[0] + 0.5
        g[0], g[1] = gx, gy
        self._setup.setStartAndGoalStates(s, g)
        self.stats["ompl_calls"] += 1
        if self.threaded and self.config.termination == "iterations":
            status, points = "counted", self._counted_roadmap_path()
            if points is None:
                return None
        else:
            status = self._solve()
            if not self._setup.haveExactSolutionPath():
                return None
            if self.optimizing and self.threaded:
                points = self._cheapest_roadmap_path()
            else:
                points = [(st[0], st[1]) for st in self._setup.getSolutionPath().getStates()]
        raw = rasterise(points, self._grid.free, w, h)
        fixed = repair(raw, cost, w, h)
        if fixed is None or fixed[0][0] != start or fixed[0][-1] != goal:
            self.stats["rejected"] += 1
            return None
        cells, repairs = fixed
        self.stats["repaired"] += bool(repairs)
        cell_costs = [cost[r * w + c] for r, c in cells]
        self._last = (key, goal, costs, cells, cell_costs)
        return Path(cells=cells, cost=float(sum(cell_costs[1:])),
                    info={"status": str(status), "repairs": repairs, "states": len(points)})

    def _cheapest_roadmap_path(self) -> list[tuple[float, float]]:
        """A* over the planner's roadmap, edges weighted by the grid-cost objective.

        The heuristic is the objective's admissible one (L1 distance x the cheapest
        cell cost); see :func:`planners.ompl.termination.roadmap_path`.
        """
        found = self._roadmap_path(optimizing=True)
        # The solve reported an exact solution, so a miss is unreachable unless OMPL's
        # roadmap is directed; fall back to the planner's own path.
        return found or [(st[0], st[1]) for st in self._setup.getSolutionPath().getStates()]

    def _roadmap_path(self, optimizing: bool) -> list[tuple[float, float]] | None:
        """The roadmap's cheapest start-goal path in grid cost (PRM*) or length (PRM); None if disconnected."""
        grid = self._grid
        gx, gy = grid.goal
        data = ob.PlannerData(self._si)
        self._planner.getPlannerData(data)
        if optimizing:
            low = grid.min_cost
            return termination.roadmap_path(data, lambda ux, uy, vx, vy: segment_cost(grid, ux, uy, vx, vy),
                                            lambda x, y: (abs(x - gx) + abs(y - gy)) * low)
        return termination.roadmap_path(data, termination.length, lambda x, y: ((x - gx) ** 2 + (y - gy) ** 2) ** 0.5)

    def _counts(self) -> tuple[int, int]:
        """termination = "iterations": (the cap, one optimizing round), in this planner's counted units."""
        cfg, rate = self.config, self.checks_per_ms
        cap = cfg.feasibility_iterations or max(1, round(rate * cfg.feasibility_time_s * 1000))
        per_round = cfg.optimizing_iterations or max(1, round(rate * cfg.optimizing_time_s * 1000))
        return cap, min(per_round, cap)

    def _counted_roadmap_path(self) -> list[tuple[float, float]] | None:
        """PRM / PRM* on counts (:func:`planners.ompl.termination.grow_roadmap`): the roadmap grows in
        batches (PRM: the milestones of its solution thread's 1 ms check period; PRM*: one round) until
        start and goal connect; PRM answers the shortest roadmap path, PRM* the cheapest in grid cost."""
        cap, per_round = self._counts()
        batch = per_round if self.optimizing else max(1, round(self.checks_per_ms))
        return termination.grow_roadmap(self._setup, self._planner, batch, cap,
                                        lambda: self._roadmap_path(self.optimizing))

    def _solve(self):
        if self.config.termination == "iterations":
            return self._solve_counted()
        return self._solve_timed()

    def _solve_counted(self):
        """The solve on counts (:mod:`planners.ompl.termination`): deterministic, load-independent."""
        cap, per_round = self._counts()
        ss = self._setup
        if self.optimizing and not self.anytime:  # FMT*: fresh runs with twice the samples
            try:
                while True:
                    status = ss.solve(termination.Countdown(cap).condition())
                    if ss.haveExactSolutionPath() or self._attempt + 1 >= self.config.fmt_attempts:
                        return status
                    self._attempt += 1
                    self._new_planner()
                    ss.clear()
            finally:
                if self._attempt:
                    self._attempt = 0
                    self._needs_new_planner = True
        if not self.optimizing:
            return termination.feasible(ss, cap)
        return termination.optimizing(ss, per_round, cap)

    def _solve_timed(self):
        """Feasibility: until the first exact solution, at most ``feasibility_time_s``.

        FMT*: one run over ``fmt_samples`` samples; after ``fmt_retry_s`` without a
        solution, a fresh run with twice the samples and time, and so on, at most
        ``feasibility_time_s`` in all (so larger maps get the samples they need).

        Optimizing: rounds of ``optimizing_time_s``, each resuming the previous tree or
        roadmap, until a round ends with an exact solution or ``feasibility_time_s`` has
        passed; on most queries that is one round, the budget spent whole.
        """
        cfg = self.config
        ss = self._setup
        if self.optimizing and not self.anytime:
            # FMT*: a run that found nothing in fmt_retry_s usually has an unlucky sample
            # set; a fresh planner draws a new one (until feasibility_time_s).
            deadline = time.perf_counter() + cfg.feasibility_time_s
            try:
                while True:
                    left = deadline - time.perf_counter()
                    slice_s = cfg.fmt_retry_s * 2 ** self._attempt
                    status = ss.solve(ob.timedPlannerTerminationCondition(min(slice_s, max(left, 0.0))))
                    if ss.haveExactSolutionPath() or left <= slice_s:
                        return status
                    self._attempt += 1  # twice the samples (and time) on each retry
                    self._new_planner()
                    ss.clear()
            finally:
                if self._attempt:
                    self._attempt = 0
                    self._needs_new_planner = True
        if not self.optimizing:
            return ss.solve(ob.plannerOrTerminationCondition(
                ob.timedPlannerTerminationCondition(cfg.feasibility_time_s),
                ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition())))
        deadline = time.perf_counter() + cfg.feasibility_time_s
        while True:
            left = deadline - time.perf_counter()
            status = ss.solve(ob.timedPlannerTerminationCondition(min(cfg.optimizing_time_s, max(left, 0.0))))
            if ss.haveExactSolutionPath() or left <= cfg.optimizing_time_s:
                return status


class _EpisodeHandle:
    """One episode's use of a shared :class:`OMPLPlanner`: its reused path and its query seeds."""

    def __init__(self, planner: OMPLPlanner, seed: int) -> None:
        self.planner, self.episode_seed, self.queries = planner, int(seed), 0
        self._last: tuple | None = None
        self.name = planner.name

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
             costs: TraversalCosts | None = None) -> Path | None:
        planner = self.planner
        # OMPL ignores seed 0; seeds stay below 2**31 - 1.
        query_seed = (self.episode_seed * 1_000_003 + self.queries) % (2**31 - 2) + 1
        self.queries += 1
        planner._last, planner._query_seed = self._last, query_seed
        try:
            return planner.plan(tiles, start, goal, costs)
        finally:
            self._last, planner._query_seed = planner._last, None
