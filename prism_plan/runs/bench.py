"""Planner micro-benchmarks on fully known worlds (``prism-plan bench``).

Two measurements, both on worlds from :func:`prism_plan.core.worlds.generate_world`
at randomness 1.0 (goal anywhere), seeded from ``seed`` so runs repeat:

* :func:`bench_planners`: every planner answers every world once; per planner
  and size the success rate (a path the harness's :func:`validate_path`
  accepts), median and p95 latency over all queries, and the path cost over the
  A* optimum.  Planners are built exactly as ``compare`` builds them
  (:mod:`prism_plan.contracts.registry` + ``from_context``) and seeded once per size.
* :func:`bench_astar`: our A* against ``networkx.astar_path`` (the graph built
  for each query, as a caller without our grid code would) and the
  ``pathfinding`` package's ``AStarFinder`` (its ``Grid`` built per query), on
  the same worlds in one process; costs are cross-checked and the ratios of
  per-query times reported.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from prism_plan.contracts import registry
from prism_plan.contracts.interfaces import PluginContext, build_plugin
from prism_plan.core.paths import InvalidPathError, validate_path
from prism_plan.core.seeds import derive_seed
from prism_plan.core.tiles import DEFAULT_COSTS, WALL, TraversalCosts
from prism_plan.core.worlds import World, generate_world

BENCH_STREAM = "bench"
_FAILED = object()
DEFAULT_SIZES = (10, 32, 64)


def bench_worlds(size: int, count: int, seed: int) -> list[World]:
    """``count`` fully known worlds of side ``size`` at randomness 1.0 (deterministic in ``seed``)."""
    rng = np.random.default_rng(derive_seed(seed, BENCH_STREAM, size))
    return [generate_world(size, 1.0, rng) for _ in range(count)]


def _summary(latencies: Sequence[float], cpu: Sequence[float]) -> dict[str, float]:
    arr = np.asarray(latencies, dtype=float) * 1e3
    cpu_arr = np.asarray(cpu, dtype=float) * 1e3
    return {"median_ms": float(np.median(arr)), "p95_ms": float(np.percentile(arr, 95)),
            "mean_ms": float(arr.mean()), "max_ms": float(arr.max()),
            # CPU time of the whole process (all threads): what a query costs on an idle machine.
            "cpu_median_ms": float(np.median(cpu_arr)), "cpu_mean_ms": float(cpu_arr.mean())}


def bench_planners(names: Sequence[str], sizes: Sequence[int], worlds: dict[int, int], config: Any,
                   seed: int = 0, progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """One record per (planner, size): success, latency and cost ratio to A* (see module doc)."""
    AStarPlanner = registry.load("planner", "astar")

    costs: TraversalCosts = getattr(config, "costs", DEFAULT_COSTS)
    records = []
    for size in sizes:
        ws = bench_worlds(size, worlds[size], seed)
        reference = AStarPlanner()
        optimum = [reference.plan(w.tiles, w.start, w.goal, costs).cost for w in ws]
        for name in names:
            planner = build_plugin(registry.load("planner", name), PluginContext(config, 0))
            if callable(getattr(planner, "seed", None)):
                planner.seed(derive_seed(seed, BENCH_STREAM, name, size))
            latencies, cpu, ratios = [], [], []
            outcomes = {"valid": 0, "no-path": 0, "invalid": 0, "exception": 0}
            for w, best in zip(ws, optimum):
                tiles = w.tiles.copy()
                c0, t0 = time.process_time(), time.perf_counter()
                try:
                    answer = planner.plan(tiles, w.start, w.goal, costs)
                except Exception:  # noqa: BLE001 - a benchmark records failures, like the harness
                    answer = _FAILED
                latencies.append(time.perf_counter() - t0)
                cpu.append(time.process_time() - c0)
                if answer is _FAILED:
                    outcomes["exception"] += 1
                    continue
                if answer is None:
                    outcomes["no-path"] += 1
                    continue
                try:
                    path = validate_path(answer, w.tiles, w.start, w.goal, costs)
                except InvalidPathError:
                    outcomes["invalid"] += 1
                    continue
                outcomes["valid"] += 1
                ratios.append(path.cost / best)
            close = getattr(planner, "close", None)
            if callable(close):
                close()
            record = {"planner": name, "size": size, "worlds": len(ws),
                      "success": outcomes["valid"] / len(ws), **outcomes, **_summary(latencies, cpu),
                      "cost_ratio_mean": float(np.mean(ratios)) if ratios else None,
                      "cost_ratio_max": float(np.max(ratios)) if ratios else None,
                      "optimal_fraction": float(np.mean(np.isclose(ratios, 1.0))) if ratios else None}
            records.append(record)
            if progress:
                progress(f"{name:>22} {size:>3}x{size:<3} success {record['success']:.3f}  "
                         f"median {record['median_ms']:.3f} ms  p95 {record['p95_ms']:.3f} ms  "
                         f"cpu mean {record['cpu_mean_ms']:.3f} ms  "
                         f"cost/A* {record['cost_ratio_mean'] or float('nan'):.3f}")
    return records


# -- A* against networkx and pathfinding -----------------------------------------------------


def _networkx_query(nx: Any, tiles: np.ndarray, start, goal, cost: np.ndarray) -> float:
    """Build the 4-connected graph of free cells and run ``networkx.astar_path`` (entry costs)."""
    h, w = tiles.shape
    graph = nx.DiGraph()
    free = tiles != WALL
    for r in range(h):
        for c in range(w):
            if not free[r, c]:
                continue
            for r2, c2 in ((r - 1, c), (r + 1, c), (r, c + 1), (r, c - 1)):
                if 0 <= r2 < h and 0 <= c2 < w and free[r2, c2]:
                    graph.add_edge((r, c), (r2, c2), weight=float(cost[r2, c2]))
    path = nx.astar_path(graph, start, goal,
                         heuristic=lambda a, b: abs(a[0] - b[0]) + abs(a[1] - b[1]), weight="weight")
    return float(sum(cost[r, c] for r, c in path[1:]))


def _pathfinding_query(modules: tuple, tiles: np.ndarray, start, goal, cost: np.ndarray) -> float:
    """``pathfinding``'s AStarFinder, no diagonals; matrix weight = entry cost, 0 = wall."""
    grid_cls, finder = modules
    matrix = np.where(tiles == WALL, 0, cost).astype(int).tolist()
    grid = grid_cls(matrix=matrix)
    path, _ = finder.find_path(grid.node(start[1], start[0]), grid.node(goal[1], goal[0]), grid)
    cells = [(n.y, n.x) for n in path]
    return float(sum(cost[r, c] for r, c in cells[1:]))


def _time_per_query(fn: Callable[[World], float], ws: Sequence[World], budget_s: float) -> tuple[float, list[float], int]:
    """Seconds per query (best of repeats within ``budget_s``), the costs, queries timed."""
    costs = [fn(w) for w in ws]  # warm-up and cost check
    best, spent, repeats = float("inf"), 0.0, 0
    while repeats < 3 or (spent < budget_s and repeats < 50):
        t0 = time.perf_counter()
        for w in ws:
            fn(w)
        dt = time.perf_counter() - t0
        best, spent, repeats = min(best, dt / len(ws)), spent + dt, repeats + 1
        if spent > budget_s and repeats >= 1:
            break
    return best, costs, repeats * len(ws)


def bench_astar(sizes: Sequence[int], worlds: dict[int, int], seed: int = 0, budget_s: float = 2.0,
                progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """Our A* vs networkx vs pathfinding, per size: microseconds per query and ratios."""
    AStarPlanner = registry.load("planner", "astar")

    impls: dict[str, Callable[[World], float]] = {}
    ours = AStarPlanner()
    grids: dict[int, np.ndarray] = {}

    def cost_grid(w: World) -> np.ndarray:
        key = id(w)
        if key not in grids:
            grids[key] = DEFAULT_COSTS.grid(w.tiles)
        return grids[key]

    impls["ours"] = lambda w: ours.plan(w.tiles, w.start, w.goal).cost
    try:
        import networkx as nx
        impls["networkx"] = lambda w: _networkx_query(nx, w.tiles, w.start, w.goal, cost_grid(w))
    except ImportError:
        pass
    try:
        from pathfinding.core.diagonal_movement import DiagonalMovement
        from pathfinding.core.grid import Grid
        from pathfinding.finder.a_star import AStarFinder
        mods = (Grid, AStarFinder(diagonal_movement=DiagonalMovement.never))
        impls["pathfinding"] = lambda w: _pathfinding_query(mods, w.tiles, w.start, w.goal, cost_grid(w))
    except ImportError:
        pass
    records = []
    for size in sizes:
        ws = bench_worlds(size, worlds[size], seed)
        for w in ws:
            cost_grid(w)  # outside the timing: every implementation gets the same cost grid
        row: dict[str, Any] = {"size": size, "worlds": len(ws)}
        reference = None
        for name, fn in impls.items():
            per_query, costs, timed = _time_per_query(fn, ws, budget_s)
            if reference is None:
                reference = costs
            row[f"{name}_us"] = per_query * 1e6
            row[f"{name}_queries_timed"] = timed
            row[f"{name}_costs_match"] = bool(np.allclose(costs, reference))
        for name in impls:
            if name != "ours":
                row[f"{name}_over_ours"] = row[f"{name}_us"] / row["ours_us"]
        records.append(row)
        if progress:
            progress("A* " + "  ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}"
                                       for k, v in row.items()))
    return records


def format_table(rows: Sequence[dict[str, Any]], columns: Sequence[tuple[str, str, str]]) -> str:
    """A plain-text table: ``columns`` are (key, header, format spec); None prints as ``-``."""
    cells = [[h for _, h, _ in columns]]
    for row in rows:
        cells.append(["-" if row.get(k) is None else format(row[k], spec) for k, _, spec in columns])
    widths = [max(len(line[i]) for line in cells) for i in range(len(columns))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(line, widths)))
             for line in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
