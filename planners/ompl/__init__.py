"""OMPL's sampling-based planners on the grid (``ompl-<name>`` plug-ins).

See :mod:`planners.ompl.adapter` for how a grid query becomes an OMPL problem
and back, and :mod:`planners.ompl.grid` for the path check and repair.
"""

from planners.ompl.adapter import OMPLPlanner
from planners.ompl.planners import (
    ALL,
    PRM,
    RRT,
    BITstar,
    BKPIECE1,
    FMTstar,
    InformedRRTstar,
    KPIECE1,
    LBKPIECE1,
    PRMstar,
    RRTConnect,
    RRTstar,
)

__all__ = ["ALL", "OMPLPlanner", "RRTConnect", "RRT", "PRM", "KPIECE1", "LBKPIECE1", "BKPIECE1",
           "RRTstar", "InformedRRTstar", "PRMstar", "BITstar", "FMTstar"]
