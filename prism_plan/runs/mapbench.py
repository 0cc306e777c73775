"""Fully known planning over a map's scenarios (``prism-plan bench --maps``).

Every planner answers every scenario of a MovingAI map on the fully known
map.  Per planner: the outcome counts (valid, no path, invalid, exception, as
the harness names them), time per query (median, p95; ``plan()`` alone), the
valid paths' cost over the scenario's optimal length (mean, max), and a flag
on every scenario whose valid cost disagrees with the optimal length by more
than :data:`TOLERANCE` -- or that got no valid path although one exists.

Planners come from the registry and are built as ``compare`` builds them.  At
``connectivity`` 8 a planner whose class lists 8 in ``connectivities`` is built
with ``connectivity=8``; any other plans as it always does (its 4-connected
paths are valid 8-connected paths, and their cost ratio shows what the
diagonals would save).  A planner with ``for_episode`` gets a fresh instance per
scenario (each query is an episode of its own), one with ``seed`` is seeded per
scenario; a ``warm_up`` method is called once before timing.

Without a ``.scen`` file, :func:`random_scenarios` draws start/goal pairs in
the map's largest component and takes A*'s cost as the optimal length.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from prism_plan.contracts import registry
from prism_plan.contracts.interfaces import PluginContext, build_plugin, hook
from prism_plan.core.connectivity import check_connectivity
from prism_plan.core.movingai import (
    MapFormatError,
    Scenario,
    check_scenario,
    numbered_scenarios,
    read_map,
)
from prism_plan.core.synthetic import largest_component
from prism_plan.core.paths import InvalidPathError, validate_path
from prism_plan.core.seeds import derive_seed
from prism_plan.core.tiles import DEFAULT_COSTS, TraversalCosts

#: Largest difference between a path's cost and the scenario's optimal length that still agrees.
TOLERANCE = 1e-4
BENCH_STREAM = "bench-maps"


def find_scenarios(map_path: Path) -> Path | None:
    """The scenario file MovingAI ships beside a map (``NAME.map.scen``, else ``NAME.scen``), if any."""
    for candidate in (map_path.with_name(map_path.name + ".scen"), map_path.with_suffix(".scen")):
        if candidate.is_file():
            return candidate
    return None


def load_scenarios(map_path: Path, scen_path: Path, tiles: np.ndarray) -> list[Scenario]:
    """The scenarios of ``scen_path`` checked against the given map (the map name in the file is not used)."""
    numbered = numbered_scenarios(scen_path)
    if not numbered:
        raise MapFormatError(f"{scen_path}: no scenario lines")
    for number, sc in numbered:
        check_scenario(scen_path, number, sc, tiles, str(map_path))
    return [sc for _, sc in numbered]


def random_scenarios(tiles: np.ndarray, count: int, seed: int, connectivity: int,
                     costs: TraversalCosts) -> list[Scenario]:
    """``count`` start/goal pairs in the largest component; optimal = A*'s cost (registry's ``astar``)."""
    rng = np.random.default_rng(derive_seed(seed, BENCH_STREAM, "scenarios"))
    cells = np.argwhere(largest_component(tiles))
    if len(cells) < 2:
        raise MapFormatError("the map has fewer than two connected free cells: no scenario can be drawn")
    astar = registry.load("planner", "astar")(connectivity=connectivity)
    out = []
    for _ in range(count):
        a, b = cells[rng.choice(len(cells), 2, replace=False)]
        start, goal = (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))
        cost = astar.plan(tiles, start, goal, costs).cost
        out.append(Scenario(int(cost // 4), "(drawn)", tiles.shape[1], tiles.shape[0], start, goal, cost))
    return out


def build_planner(name: str, config: Any, connectivity: int) -> tuple[Any, int]:
    """The planner ``name`` as ``compare`` builds it, at ``connectivity`` where it supports it."""
    obj = registry.load("planner", name)
    if connectivity != 4 and connectivity in hook(obj, "connectivities"):
        return obj(connectivity=connectivity), connectivity
    return build_plugin(obj, PluginContext(config, 0)), 4


def bench_scenarios(tiles: np.ndarray, scenarios: Sequence[Scenario], names: Sequence[str], config: Any,
                    connectivity: int = 4, seed: int = 0,
                    progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """One record per planner (see the module doc); each has a ``scenarios`` list of per-query rows."""
    connectivity = check_connectivity(connectivity)
    costs: TraversalCosts = getattr(config, "costs", DEFAULT_COSTS)
    records = []
    for name in names:
        planner, used = build_planner(name, config, connectivity)
        warm = hook(planner, "warm_up")
        if callable(warm):
            warm()
        outcomes = {"valid": 0, "no-path": 0, "invalid": 0, "exception": 0}
        latencies, rows = [], []
        for index, sc in enumerate(scenarios):
            query_seed = derive_seed(seed, BENCH_STREAM, name, index)
            episode = planner
            if hook(planner, "for_episode") is not None:
                episode = planner.for_episode(query_seed)
            elif hook(planner, "seed") is not None:
                planner.seed(query_seed)
            t0 = time.perf_counter()
            try:
                answer, outcome = episode.plan(tiles.copy(), sc.start, sc.goal, costs), None
            except Exception:  # noqa: BLE001 - a benchmark records failures, like the harness
                answer, outcome = None, "exception"
            latencies.append(time.perf_counter() - t0)
            cost = None
            if outcome is None and answer is None:
                outcome = "no-path"
            elif outcome is None:
                try:
                    cost = validate_path(answer, tiles, sc.start, sc.goal, costs, connectivity).cost
                    outcome = "valid"
                except InvalidPathError:
                    outcome = "invalid"
            outcomes[outcome] += 1
            flagged = cost is None or abs(cost - sc.optimal) > TOLERANCE
            rows.append({"index": index, "bucket": sc.bucket, "start": list(sc.start), "goal": list(sc.goal),
                         "optimal": sc.optimal, "cost": cost, "outcome": outcome, "flagged": flagged,
                         "ms": latencies[-1] * 1e3})
        close = getattr(planner, "close", None)
        if callable(close):
            close()
        ms = np.asarray(latencies) * 1e3
        ratios = [r["cost"] / r["optimal"] for r in rows if r["cost"] is not None and r["optimal"] > 0]
        record = {"planner": name, "connectivity": used, "queries": len(rows), **outcomes,
                  "median_ms": float(np.median(ms)), "p95_ms": float(np.percentile(ms, 95)),
                  "cost_ratio_mean": float(np.mean(ratios)) if ratios else None,
                  "cost_ratio_max": float(np.max(ratios)) if ratios else None,
                  "flagged": sum(r["flagged"] for r in rows), "scenarios": rows}
        records.append(record)
        if progress:
            progress(f"{name:>22}  {record['valid']}/{len(rows)} valid  median {record['median_ms']:.3f} ms  "
                     f"flagged {record['flagged']}")
    return records


def scenario_meta(map_path: Path, scen_path: Path | None, scenarios: Sequence[Scenario],
                  connectivity: int, costs: TraversalCosts) -> dict[str, Any]:
    """What the JSON and the page say about the input (file names, not the machine's absolute paths)."""
    return {"map": map_path.name, "scen": scen_path.name if scen_path else None,
            "optimal_from": "scenario file" if scen_path else "A* (no scenario file)",
            "scenarios": len(scenarios), "connectivity": connectivity, "tolerance": TOLERANCE,
            "costs": asdict(costs)}


def read_inputs(map_path: Path, scen_path: Path | None, count: int, seed: int, connectivity: int,
                costs: TraversalCosts) -> tuple[np.ndarray, Path | None, list[Scenario]]:
    """The map, the scenario file used (given, found beside the map, or none) and its scenarios."""
    tiles = read_map(map_path)
    scen_path = scen_path or find_scenarios(map_path)
    if scen_path is None:
        return tiles, None, random_scenarios(tiles, count, seed, connectivity, costs)
    return tiles, scen_path, load_scenarios(map_path, Path(scen_path), tiles)
