"""The OMPL planners registered as ``ompl-<name>`` plug-ins.

Feasibility planners (RRTConnect, RRT, PRM, KPIECE1, LBKPIECE1, BKPIECE1) stop
at their first exact solution; optimizing planners (RRT*, PRM*, BIT*, FMT*,
Informed RRT*) spend ``OMPLConfig.optimizing_time_s`` on the slippery-aware
:class:`~planners.ompl.space.GridCostObjective`.  Parameters not set here are
OMPL's defaults.
"""

from __future__ import annotations

import ompl.geometric as og

from planners.ompl.adapter import OMPLPlanner


class RRTConnect(OMPLPlanner):
    name = "ompl-rrtconnect"
    planner_class = og.RRTConnect


class RRT(OMPLPlanner):
    name = "ompl-rrt"
    planner_class = og.RRT


class PRM(OMPLPlanner):
    """Probabilistic roadmap; stops when its solution-checking thread sees start and goal connected.

    When that happens depends on thread timing: not repeatable by seed.
    """

    name = "ompl-prm"
    planner_class = og.PRM
    deterministic = False  # its answer depends on thread timing, not only on the seed
    threaded = True

    def _configure(self, planner) -> None:
        planner.setMaxNearestNeighbors(self.config.prm_max_nearest_neighbors)


class KPIECE1(OMPLPlanner):
    name = "ompl-kpiece1"
    planner_class = og.KPIECE1


class LBKPIECE1(OMPLPlanner):
    name = "ompl-lbkpiece1"
    planner_class = og.LBKPIECE1


class BKPIECE1(OMPLPlanner):
    name = "ompl-bkpiece1"
    planner_class = og.BKPIECE1


class RRTstar(OMPLPlanner):
    name = "ompl-rrtstar"
    planner_class = og.RRTstar
    deterministic = False  # its answer depends on rounds of wall-clock time, not only on the seed
    optimizing = True


class InformedRRTstar(OMPLPlanner):
    name = "ompl-informedrrtstar"
    planner_class = og.InformedRRTstar
    deterministic = False  # its answer depends on rounds of wall-clock time, not only on the seed
    optimizing = True


class PRMstar(OMPLPlanner):
    """PRM*: anytime roadmap; the cheapest roadmap path under the grid cost is returned.

    Solutions are checked on a second thread, so how far the roadmap grows depends on
    timing: not repeatable by seed.
    """

    name = "ompl-prmstar"
    planner_class = og.PRMstar
    deterministic = False  # its answer depends on wall-clock rounds and a second thread, not only on the seed
    optimizing = True
    threaded = True


class BITstar(OMPLPlanner):
    """Batch Informed Trees; stops early once its solution meets the admissible heuristic."""

    name = "ompl-bitstar"
    planner_class = og.BITstar
    deterministic = False  # its answer depends on rounds of wall-clock time, not only on the seed
    optimizing = True

    def _configure(self, planner) -> None:
        planner.setSamplesPerBatch(self.config.bitstar_samples_per_batch)


class FMTstar(OMPLPlanner):
    """FMT*: one batch of samples, marched once (finishes before the budget on small maps)."""

    name = "ompl-fmtstar"
    planner_class = og.FMT
    optimizing = True
    anytime = False

    def _configure(self, planner) -> None:
        planner.setNumSamples(self.config.fmt_samples * 2 ** self._attempt)
        planner.setRadiusMultiplier(self.config.fmt_radius_multiplier)


ALL: tuple[type[OMPLPlanner], ...] = (RRTConnect, RRT, PRM, KPIECE1, LBKPIECE1, BKPIECE1,
                                      RRTstar, InformedRRTstar, PRMstar, BITstar, FMTstar)
