"""How an OMPL query stops: a count of work (deterministic, the default) or wall-clock time.

``[ompl] termination = "iterations"`` (the default) stops every solve on counts, so an
episode depends only on its seeds, never on the machine, its load, or a kill and
resume: a loaded machine and an idle one store identical rows.  ``"time"`` keeps the
``*_time_s`` limits (the behaviour before; rows then vary with load).

What is counted:

- **Evaluations of the termination condition** (:class:`Countdown`), for the planners
  that solve on the calling thread (RRTConnect, RRT, KPIECE1, LBKPIECE1, BKPIECE1,
  RRT*, Informed RRT*, BIT*, FMT*).  OMPL evaluates it once or a few times per
  planner iteration, always on the solving thread, so the count is repeatable.
  Feasibility planners stop at their first exact solution, at most
  ``feasibility_iterations`` evaluations; optimizing planners run rounds of
  ``optimizing_iterations`` until a round ends with an exact solution (at most
  ``feasibility_iterations`` in all); FMT* retries with twice the samples, at most
  ``fmt_attempts`` runs.
- **Roadmap milestones** for PRM and PRM*, whose ``solve`` checks for a solution on a
  second thread every millisecond, so that where they stop depends on thread timing.
  :func:`grow_roadmap` never calls their ``solve`` to search: one ``solve`` with an
  already-true condition adds start and goal to the roadmap, then the roadmap grows
  by ``prm_milestones`` milestones at a time (``growRoadmapPtc``, one thread) and is
  searched after each batch (:func:`roadmap_path`), until start and goal connect or
  ``prm_max_milestones`` are reached.  PRM then returns the shortest roadmap path (its
  own objective, path length), PRM* the cheapest under the grid cost, as before.

The default counts were measured to match the work today's time limits gave on 10x10
(``planners/ompl/README.md``).
"""

from __future__ import annotations

from collections.abc import Callable
from heapq import heappop, heappush
from math import hypot, inf

import ompl.base as ob

from planners.ompl_config import TERMINATIONS  # noqa: F401  (re-exported: the accepted values)


class Countdown:
    """A termination condition that becomes true after ``n`` evaluations (and stays true)."""

    def __init__(self, n: int) -> None:
        self.n, self.used = int(n), 0

    def __call__(self) -> bool:
        self.used += 1
        return self.used > self.n

    def condition(self) -> ob.PlannerTerminationCondition:
        return ob.PlannerTerminationCondition(self)


def feasible(ss, iterations: int):
    """Solve until the first exact solution, at most ``iterations`` evaluations."""
    return ss.solve(ob.plannerOrTerminationCondition(
        Countdown(iterations).condition(), ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition())))


def optimizing(ss, per_round: int, total: int):
    """Rounds of ``per_round`` evaluations, each resuming the last, until one ends solved (<= ``total``)."""
    spent = 0
    while True:
        status = ss.solve(Countdown(per_round).condition())
        spent += per_round
        if ss.haveExactSolutionPath() or spent + per_round > total:
            return status


def grow_roadmap(ss, planner, batch: int, cap: int, path: Callable[[], list | None]) -> list | None:
    """PRM/PRM*: start and goal added by one solve that stops at once, then batches of ``batch``
    milestones until ``path()`` finds them connected or the roadmap holds ``cap`` milestones."""
    ss.solve(ob.timedPlannerTerminationCondition(0.0))  # true at once: no solution thread work, no growth
    while True:
        target = planner.milestoneCount() + batch
        evaluations = Countdown(200 * batch)  # sampling that keeps failing still stops

        def done(target: int = target, evaluations: Countdown = evaluations) -> bool:
            return planner.milestoneCount() >= target or evaluations()

        planner.growRoadmapPtc(ob.PlannerTerminationCondition(done))
        found = path()
        if found is not None or planner.milestoneCount() >= cap:
            return found


def roadmap_path(data, weight: Callable[[float, float, float, float], float],
                 heuristic: Callable[[float, float], float]) -> list[tuple[float, float]] | None:
    """A* over a roadmap (``ob.PlannerData``) from its start to any goal vertex; None if disconnected.

    Vertex coordinates are read from OMPL only when reached.
    """
    xy: dict[int, tuple[float, float]] = {}

    def coords(i: int) -> tuple[float, float]:
        p = xy.get(i)
        if p is None:
            st = data.getVertex(i).getState()
            p = xy[i] = (st[0], st[1])
        return p

    if data.numStartVertices() == 0 or data.numGoalVertices() == 0:
        return None
    start = data.getStartIndex(0)
    goals = {data.getGoalIndex(i) for i in range(data.numGoalVertices())}
    dist, parent, done = {start: 0.0}, {start: -1}, set()
    frontier = [(0.0, start)]
    while frontier:
        _, u = heappop(frontier)
        if u in done:
            continue
        if u in goals:
            out = []
            while u != -1:
                out.append(coords(u))
                u = parent[u]
            return out[::-1]
        done.add(u)
        d = dist[u]
        ux, uy = coords(u)
        for v in sorted(data.getEdges(u)):  # sorted: ties broken the same way on every run
            if v in done:
                continue
            vx, vy = coords(v)
            nd = d + weight(ux, uy, vx, vy)
            if nd < dist.get(v, inf):
                dist[v] = nd
                parent[v] = u
                heappush(frontier, (nd + heuristic(vx, vy), v))
    return None


def length(ux: float, uy: float, vx: float, vy: float) -> float:
    """Euclidean edge length (PRM's own objective)."""
    return hypot(vx - ux, vy - uy)
