"""The reference A* against pyastar2d (C++) and tcod's pathfinder: same maps, one process, conversion included.

Maps: 20 generated 64x64 worlds (randomness 1.0, their start and goal) and a
512x512 rooms map (:func:`prism_plan.core.synthetic.rooms_map`) with 12 random
start/goal pairs in its largest component.  Every implementation gets the tile
codes and does its own conversion inside the timing (ours: costs into its padded
buffer; pyastar2d: a float32 weight grid with inf walls; tcod: an int32 cost
grid with 0 walls and its graph).  Rules, so that every side does the same work:

* ``4``: straight moves, entry costs (paper: 1, slippery 3), Manhattan.
* ``8-unit``: pyastar2d's and tcod's 8-connected rules -- a diagonal costs the
  entry cost like a straight move and may cut corners (Chebyshev heuristic);
  ours runs the same rules through its kernel's benchmark switches.
* ``8-movingai`` (ours only, for reference): MovingAI's rules, sqrt2 diagonals,
  no corner cutting, octile heuristic.  Its ratio to pyastar2d's ``8-unit`` time
  compares different work and is reported, not targeted.

Each query's path cost is recomputed by one function from each side's cells and
must agree between the sides.  Times are the best of interleaved rounds.  Target
(issue 14): ours <= 1.5x pyastar2d at 64x64 and 512x512, 4- and 8-connected.

    python tests/benchmarks/bench_astar_external.py [--rounds 7] [--out FILE.json]
    python -m pytest tests/benchmarks/bench_astar_external.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import time

import numpy as np
import pytest

from planners.astar import AStarPlanner
from prism_plan.core.synthetic import largest_component, rooms_map
from prism_plan.core.tiles import DEFAULT_COSTS, WALL
from prism_plan.core.worlds import generate_world

pyastar2d = pytest.importorskip("pyastar2d")
tcod_path = pytest.importorskip("tcod.path")


class UnitDiagonalAStar(AStarPlanner):
    """Our kernel under pyastar2d's and tcod's 8-connected rules (benchmark only)."""

    _diagonal_length = 1.0
    _corner_cutting = True


def queries(size: int, seed: int = 0) -> list[tuple[np.ndarray, tuple, tuple]]:
    rng = np.random.default_rng(seed)
    if size == 64:
        return [(w.tiles, w.start, w.goal) for w in (generate_world(64, 1.0, rng) for _ in range(20))]
    tiles = rooms_map(size, seed)
    cells = np.argwhere(largest_component(tiles))
    out = []
    for _ in range(12):
        a, b = cells[rng.choice(len(cells), 2, replace=False)]
        out.append((tiles, (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))))
    return out


def cost_of(tiles: np.ndarray, cells, diagonal: float) -> float:
    grid = DEFAULT_COSTS.grid(tiles)
    return float(sum(grid[c] * (diagonal if a[0] != c[0] and a[1] != c[1] else 1.0)
                     for a, c in itertools.pairwise(cells)))


def run_ours(planner):
    def query(tiles, start, goal):
        return planner.plan(tiles, start, goal).cells
    return query


def run_pyastar2d(diagonal: bool):
    def query(tiles, start, goal):
        weights = DEFAULT_COSTS.grid(tiles).astype(np.float32)
        return [tuple(p) for p in pyastar2d.astar_path(weights, start, goal, allow_diagonal=diagonal).tolist()]
    return query


def run_tcod(diagonal: bool):
    def query(tiles, start, goal):
        cost = DEFAULT_COSTS.grid(tiles)
        cost = np.where(tiles == WALL, 0, cost).astype(np.int32)
        graph = tcod_path.SimpleGraph(cost=cost, cardinal=1, diagonal=1 if diagonal else 0)
        finder = tcod_path.Pathfinder(graph)
        finder.add_root(start)
        return [tuple(p) for p in finder.path_to(goal).tolist()]
    return query


RULES = {
    "4": ({"ours": run_ours(AStarPlanner(4)), "pyastar2d": run_pyastar2d(False), "tcod": run_tcod(False)}, 1.0),
    "8-unit": ({"ours": run_ours(UnitDiagonalAStar(8)), "pyastar2d": run_pyastar2d(True),
                "tcod": run_tcod(True)}, 1.0),
    "8-movingai": ({"ours": run_ours(AStarPlanner(8))}, math.sqrt(2)),
}


def measure(size: int, rounds: int = 7) -> list[dict]:
    qs = queries(size)
    rows = []
    for rule, (impls, diagonal) in RULES.items():
        costs = {name: [cost_of(t, fn(t, s, g), diagonal) for t, s, g in qs] for name, fn in impls.items()}
        best = {name: math.inf for name in impls}
        for _ in range(rounds):  # interleaved: load on the machine hits every side alike
            for name, fn in impls.items():
                t0 = time.perf_counter()
                for t, s, g in qs:
                    fn(t, s, g)
                best[name] = min(best[name], (time.perf_counter() - t0) / len(qs))
        row = {"size": size, "rules": rule, "queries": len(qs),
               **{f"{n}_us": best[n] * 1e6 for n in impls},
               "costs_agree": all(np.allclose(costs[n], costs["ours"], rtol=1e-9) for n in impls)}
        for n in impls:
            if n != "ours":
                row[f"ours_over_{n}"] = best["ours"] / best[n]
        rows.append(row)
    pya = {r["rules"]: r["pyastar2d_us"] for r in rows if "pyastar2d_us" in r}
    for r in rows:
        if r["rules"] == "8-movingai":
            r["ours_over_pyastar2d_8unit"] = r["ours_us"] / pya["8-unit"]  # different work, for reference
    return rows


@pytest.mark.benchmark
@pytest.mark.parametrize("size", [64, 512], ids=["64x64", "512x512"])
def test_astar_within_1_5x_of_pyastar2d(size: int) -> None:
    for row in measure(size):
        print(row)
        assert row["costs_agree"]
        if "ours_over_pyastar2d" in row:
            assert row["ours_over_pyastar2d"] <= 1.5


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--out", default=None, help="also write the rows as JSON here")
    args = parser.parse_args()
    rows = [row for size in (64, 512) for row in measure(size, args.rounds)]
    for row in rows:
        print("  ".join(f"{k} {v:.2f}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()))
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
