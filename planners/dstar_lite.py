"""D* Lite (Koenig & Likhachev, 2002): incremental replanning within an episode.

The planner searches backward from the goal and keeps its search (g, rhs and
the priority queue) from one call to the next.  Each call it compares the
overlaid map with the previous call's (only inside the block the harness's change
hint names, ``changed=``, when it gives one: see :mod:`prism_plan.core.changes`),
applies the changed cells' entry costs and repairs only the vertices whose
outgoing moves changed (a changed cell and its neighbours), then runs
``ComputeShortestPath`` (the paper's Figure 3 with the key modifier ``km`` for
the moving start, its predecessor updates as in the optimised Figure 4).  A
repairing call is one compiled call (:func:`planners.dstar_kernels.advance`).  Unknown cells
are planned through at their entry cost (the freespace assumption; the paper's
A* does the same).  The path returned follows, from the start, the move that
minimises ``c(s, s') + g(s')``, which the paper shows is a shortest path.

The compiled kernels are in :mod:`planners.dstar_kernels` (exact keys, bounds checks).

Moves, costs and heuristics are A*'s (:mod:`prism_plan.core.connectivity`):
4-connected (the default) or 8-connected with MovingAI's rules, Manhattan or
octile heuristic, so its path costs equal :class:`planners.astar.AStarPlanner`'s.

State is per episode: the harness calls :meth:`DStarLitePlanner.for_episode`
at each episode start and uses the fresh instance it returns.  The planner also
starts over by itself when the search could not be repaired as assumed: a new
goal, a different map shape or costs, a start that jumped more than one move,
or more than :attr:`DStarLitePlanner.rebuild_fraction` of the cells changed at
once (then a fresh search is cheaper than the repair; the answer is the same).

``Path.info`` carries ``expansions`` (vertices expanded in this call),
``episode_expansions`` (since the last start-over), ``changed_cells`` and
``rebuilt`` (whether this call started over).
"""

from __future__ import annotations

from math import inf
from typing import Any

import numpy as np

from planners import gridsearch
from planners.astar import BAD_CODES, _cost_table, _moves, cells_of
from planners.dstar_kernels import (
    BAD_CODE,
    DIAGONAL_Q,
    NO_CONVERGENCE,
    NO_PATH,
    OK,
    REBUILD,
    STUCK,
    WALLED,
    advance,
    compute,
    extract,
    keep_route,
    update_vertex,
)
from prism_plan.core.connectivity import SQRT2, check_connectivity
from prism_plan.core.paths import Path
from prism_plan.core.tiles import DEFAULT_COSTS, Cell, TraversalCosts

_WARM: list[bool] = []


class DStarLitePlanner:
    """D* Lite with the freespace assumption; keeps its search between calls of one episode.

    ``connectivity`` 4 (default) or 8 (MovingAI's rules), as for A*.
    """

    name = "dstar-lite"
    connectivities = (4, 8)
    #: The harness may name the block of cells that can have changed since the previous call.
    accepts_changes = True
    #: Start over instead of repairing when more than this fraction of the cells changed at once.
    rebuild_fraction = 0.25

    def __init__(self, connectivity: int = 4) -> None:
        self.connectivity = check_connectivity(connectivity)
        self._kind = gridsearch.MANHATTAN if self.connectivity == 4 else gridsearch.OCTILE
        self._state: dict | None = None

    @classmethod
    def from_context(cls, context: Any) -> DStarLitePlanner:
        """Built for a run (``world.connectivity`` when the configuration has one), kernels warmed."""
        planner = cls(getattr(getattr(context.config, "world", None), "connectivity", 4))
        planner.warm_up()
        return planner

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) the kernels now, outside any timed call (once per process)."""
        if _WARM:
            return
        _WARM.append(True)
        for connectivity in (4, 8):
            for writeable in (True, False):  # the harness hands planners read-only maps: its own signature
                tiles = np.zeros((9, 9), dtype=np.int64)
                frozen = tiles.view()
                frozen.flags.writeable = writeable
                planner = type(self)(connectivity)
                planner.plan(frozen, (0, 0), (8, 8))
                tiles[4, :8] = 1
                planner.plan(frozen, (0, 1), (8, 8))  # one move on: the repair path
                tiles[4, :8] = 0
                planner.plan(frozen, (0, 2), (8, 8), changed=(4, 5, 0, 8))  # a change hint
                planner.plan(frozen.astype(np.int8), (0, 3), (8, 8))

    def for_episode(self, seed: int) -> DStarLitePlanner:
        """A fresh planner for one episode (the search never carries over between episodes)."""
        return type(self)(connectivity=self.connectivity)

    def reset(self) -> None:
        """Forget the search; the next call plans from scratch."""
        self._state = None

    def plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
             costs: TraversalCosts | None = None, changed: tuple[int, int, int, int] | None = None) -> Path | None:
        """The path from ``start`` to ``goal`` on ``tiles``, repairing the previous call's search.

        ``changed`` (the ``accepts_changes`` hook): a block ``(r0, r1, c0, c1)`` of rows
        ``r0:r1`` and columns ``c0:c1`` outside which ``tiles`` equals the previous call's
        tiles; only that block is compared.  None: compare the whole map.
        """
        try:
            return self._plan(tiles, start, goal, costs, changed)
        except IndexError:
            # A defect in the incremental state (see the module docstring): bounds are checked, so it
            # raises instead of corrupting memory, and the search starts over from scratch once.
            self._state = None
            path = self._plan(tiles, start, goal, costs, None)
            if path is not None:
                path.info["recovered"] = True
            return path

    def _plan(self, tiles: np.ndarray, start: Cell, goal: Cell,
              costs: TraversalCosts | None, changed: tuple[int, int, int, int] | None) -> Path | None:
        tiles = np.asarray(tiles)
        h, w = tiles.shape
        costs = costs or DEFAULT_COSTS
        width = w + 2
        s = (start[0] + 1) * width + start[1] + 1
        t = (goal[0] + 1) * width + goal[1] + 1
        st = self._state
        rebuilt = (st is None or st["shape"] != (h, w) or st["goal"] != t
                   or (costs is not st["costs"] and costs != st["costs"])
                   or _h_py(st["start"], s, width, self.connectivity) > SQRT2 + 1e-9)
        if not rebuilt:
            table, (offsets, lengths, side_a, side_b) = st["table"], st["moves"]
            if changed is None:
                block, r0, c0 = _int64(tiles), 0, 0
            else:
                r0, r1, c0, c1 = _block(changed, h, w)
                block = np.ascontiguousarray(tiles[r0:r1, c0:c1], dtype=np.int64)
            km = st["km"] + _h_py(st["start"], s, width, self.connectivity)
            outcome, count, st["heap"], flat, total = advance(
                block, r0, c0, w, self.rebuild_fraction * h * w, st["tiles"], table, st["changed"], t, s, km,
                width, self._kind, st["cost"], st["g"], st["rhs"], st["k1"], st["k2"], st["inopen"], st["heap"],
                st["meta"], offsets, lengths, side_a, side_b, st["route"])
            if outcome != REBUILD:
                return self._answer(outcome, km, s, width, flat, total, count)
        # A fresh search (the first call, a surprise, or too many changed cells at once).
        table = _cost_table(costs)
        offsets, _, _, lengths, side_a, side_b = _moves(width, self.connectivity, SQRT2)
        tiles = _int64(tiles)
        cost = np.full((h + 2) * width, inf)
        if not gridsearch.fill_costs(tiles, table, cost):
            self._state = None
            raise ValueError(BAD_CODES)
        n = cost.shape[0]
        st = self._state = {
            "shape": (h, w), "goal": t, "costs": costs, "start": s, "km": 0.0, "cost": cost,
            "tiles": tiles.astype(np.int8).ravel(), "changed": np.empty(h * w, np.int64),
            "g": np.full(n, inf), "rhs": np.full(n, inf), "k1": np.zeros(n), "k2": np.zeros(n),
            "inopen": np.zeros(n, np.bool_), "heap": np.empty(3 * 1024), "meta": np.zeros(4, np.int64),
            "route": np.empty(n, np.int64), "last": np.empty(n, np.int64), "cells": [], "table": table, "moves": (offsets, lengths, side_a, side_b),
            "episode_expansions": 0,
        }
        if cost[s] == inf or cost[t] == inf:
            self._state = None
            return None
        st["rhs"][t] = 0.0
        st["heap"] = update_vertex(t, t, s, 0.0, width, self._kind, cost, st["g"], st["rhs"], st["k1"],
                                    st["k2"], st["inopen"], st["heap"], st["meta"], offsets, lengths,
                                    side_a, side_b)
        args = (t, s, 0.0, width, self._kind, st["cost"], st["g"], st["rhs"], st["k1"], st["k2"], st["inopen"])
        st["meta"][1] = 0
        st["heap"] = compute(*args, st["heap"], st["meta"], offsets, lengths, side_a, side_b)
        if st["meta"][2]:
            outcome = NO_CONVERGENCE
        elif st["g"][s] == inf:
            outcome, flat, total = NO_PATH, None, inf
        else:
            flat, total = extract(s, t, st["cost"], st["g"], offsets, lengths, side_a, side_b, st["route"])
            outcome = OK if len(flat) else STUCK
        return self._answer(outcome, 0.0, s, width, flat, total, 0, rebuilt=True)

    def _answer(self, outcome: int, km: float, s: int, width: int, flat: Any, total: float, count: int,
                rebuilt: bool = False) -> Path | None:
        """The call's result from its search outcome; keeps the moved start and key modifier on success."""
        st = self._state
        if outcome == BAD_CODE:
            self._state = None
            raise ValueError(BAD_CODES)
        if outcome == WALLED:
            self._state = None  # start or goal became a wall: no path, and the next call starts over
            return None
        if outcome == NO_CONVERGENCE:
            self._state = None  # the next call starts over from scratch
            raise RuntimeError("D* Lite: the search did not converge within its iteration cap; state reset")
        st["km"], st["start"] = km, s
        expansions = int(st["meta"][1])
        st["episode_expansions"] += expansions
        if outcome == NO_PATH:
            return None
        if outcome == STUCK:
            raise RuntimeError("D* Lite: the path extraction got stuck (inconsistent search state)")
        if keep_route(flat, st["last"], st["meta"]):
            cells = st["cells"][1:]  # the last path less its first cell: the same cells
        else:
            cells = cells_of(flat, width)
        st["cells"] = cells
        return Path(cells=list(cells), cost=float(total),
                    info={"expansions": expansions, "episode_expansions": st["episode_expansions"],
                          "changed_cells": int(count), "rebuilt": bool(rebuilt)})


def _int64(tiles: np.ndarray) -> np.ndarray:
    # values kept: an out-of-range code stays out of range
    return tiles if tiles.dtype == np.int64 else tiles.astype(np.int64)


def _block(changed: Any, h: int, w: int) -> tuple[int, int, int, int]:
    """A change hint ``(r0, r1, c0, c1)`` clipped to the map (row and column slices, ends exclusive)."""
    try:
        r0, r1, c0, c1 = changed
        r0, r1, c0, c1 = int(r0), int(r1), int(c0), int(c1)
    except (TypeError, ValueError):
        raise ValueError(f"changed must be None or a block (r0, r1, c0, c1) of ints, got {changed!r}") from None
    r0, r1, c0, c1 = max(r0, 0), min(r1, h), max(c0, 0), min(c1, w)
    return (r0, r1, c0, c1) if r0 < r1 and c0 < c1 else (0, 0, 0, 0)


def _h_py(a: int, b: int, width: int, connectivity: int) -> float:
    """:func:`_h` in Python (the key modifier's increments)."""
    ar, br = divmod(a, width), divmod(b, width)
    dr, dc = abs(ar[0] - br[0]), abs(ar[1] - br[1])
    if connectivity == 4:
        return float(dr + dc)
    big, small = max(dr, dc), min(dr, dc)
    return (big - small) + small * DIAGONAL_Q
