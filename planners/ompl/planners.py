"""The OMPL planners registered as ``ompl-<name>`` plug-ins.

Feasibility planners (RRTConnect, RRT, PRM, KPIECE1, LBKPIECE1, BKPIECE1) stop
at their first exact solution; optimizing planners (RRT*, PRM*, BIT*, FMT*,
Informed RRT*) spend ``OMPLConfig.optimizing_time_s`` on the slippery-aware
:class:`~planners.ompl.space.GridCostObjective`.  Parameters not set here are
OMPL's defaults.  ``checks_per_ms`` is the rate at which each planner evaluated its
termination condition per CPU millisecond under the time limits (PRM, PRM*: roadmap
milestones), measured over 40 memory-only episodes on 10x10 (``planners/ompl/README.md``):
with ``termination = "iterations"`` it turns the time limits into counts.
"""

from __future__ import annotations

import ompl.geometric as og

from planners.ompl.adapter import OMPLPlanner


class RRTConnect(OMPLPlanner):
    name = "ompl-rrtconnect"
    planner_class = og.RRTConnect
    checks_per_ms = 150.0


class RRT(OMPLPlanner):
    name = "ompl-rrt"
    planner_class = og.RRT
    checks_per_ms = 150.0  # not measured (not registered): RRTConnect's


class PRM(OMPLPlanner):
    """Probabilistic roadmap; stops when its solution-checking thread sees start and goal connected.

    With ``termination = "time"`` when that happens depends on thread timing (not repeatable by
    seed); on counts the roadmap grows in batches and is searched here instead
    (:func:`planners.ompl.termination.grow_roadmap`).
    """

    name = "ompl-prm"
    planner_class = og.PRM
    checks_per_ms = 75.0  # milestones per CPU ms
    deterministic = False  # its answer depends on thread timing, not only on the seed
    threaded = True

    def _configure(self, planner) -> None:
        planner.setMaxNearestNeighbors(self.config.prm_max_nearest_neighbors)


class KPIECE1(OMPLPlanner):
    name = "ompl-kpiece1"
    planner_class = og.KPIECE1
    checks_per_ms = 200.0


class LBKPIECE1(OMPLPlanner):
    name = "ompl-lbkpiece1"
    planner_class = og.LBKPIECE1
    checks_per_ms = 330.0


class BKPIECE1(OMPLPlanner):
    name = "ompl-bkpiece1"
    planner_class = og.BKPIECE1
    checks_per_ms = 330.0  # not measured (not registered): LBKPIECE1's


class RRTstar(OMPLPlanner):
    name = "ompl-rrtstar"
    planner_class = og.RRTstar
    checks_per_ms = 35.0
    deterministic = False  # its answer depends on rounds of wall-clock time, not only on the seed
    optimizing = True


class InformedRRTstar(OMPLPlanner):
    name = "ompl-informedrrtstar"
    planner_class = og.InformedRRTstar
    checks_per_ms = 35.0  # not measured (not registered): RRT*'s
    deterministic = False  # its answer depends on rounds of wall-clock time, not only on the seed
    optimizing = True


class PRMstar(OMPLPlanner):
    """PRM*: anytime roadmap; the cheapest roadmap path under the grid cost is returned.

    With ``termination = "time"`` solutions are checked on a second thread, so how far the roadmap
    grows depends on timing (not repeatable by seed); on counts it grows in rounds of milestones.
    """

    name = "ompl-prmstar"
    planner_class = og.PRMstar
    checks_per_ms = 16.0  # milestones per CPU ms
    deterministic = False  # its answer depends on wall-clock rounds and a second thread, not only on the seed
    optimizing = True
    threaded = True


class BITstar(OMPLPlanner):
    """Batch Informed Trees; stops early once its solution meets the admissible heuristic."""

    name = "ompl-bitstar"
    planner_class = og.BITstar
    checks_per_ms = 9.0
    deterministic = False  # its answer depends on rounds of wall-clock time, not only on the seed
    optimizing = True

    def _configure(self, planner) -> None:
        planner.setSamplesPerBatch(self.config.bitstar_samples_per_batch)


class FMTstar(OMPLPlanner):
    """FMT*: one batch of samples, marched once (finishes before the budget on small maps)."""

    name = "ompl-fmtstar"
    planner_class = og.FMT
    checks_per_ms = 18.0
    optimizing = True
    anytime = False

    def _configure(self, planner) -> None:
        planner.setNumSamples(self.config.fmt_samples * 2 ** self._attempt)
        planner.setRadiusMultiplier(self.config.fmt_radius_multiplier)


ALL: tuple[type[OMPLPlanner], ...] = (RRTConnect, RRT, PRM, KPIECE1, LBKPIECE1, BKPIECE1,
                                      RRTstar, InformedRRTstar, PRMstar, BITstar, FMTstar)
