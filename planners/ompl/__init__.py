"""OMPL's sampling-based planners on the grid (``ompl-<name>`` plug-ins).

See :mod:`planners.ompl.adapter` for how a grid query becomes an OMPL problem
and back, and :mod:`planners.ompl.grid` for the path check and repair.
"""

from planners.ompl.adapter import OMPLPlanner
from planners.ompl.planners import (
    ALL,
    BKPIECE1,
    KPIECE1,
    LBKPIECE1,
    PRM,
    RRT,
    BITstar,
    FMTstar,
    InformedRRTstar,
    PRMstar,
    RRTConnect,
    RRTstar,
)

__all__ = [
    "ALL",
    "BKPIECE1",
    "KPIECE1",
    "LBKPIECE1",
    "PRM",
    "RRT",
    "BITstar",
    "FMTstar",
    "InformedRRTstar",
    "OMPLPlanner",
    "PRMstar",
    "RRTConnect",
    "RRTstar",
]
