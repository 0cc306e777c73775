"""Our A* against networkx and pathfinding on the same worlds, in one process (issue-2 targets).

Targets on 10x10: <= 10 us per query and >= 10x faster than networkx (graph built per query).

    python tests/benchmarks/bench_planners_astar.py [--worlds 600]
    python -m pytest tests/benchmarks/bench_planners_astar.py -m benchmark -s
"""

from __future__ import annotations

import argparse

import pytest

from prism_plan.runs.bench import bench_astar


@pytest.mark.benchmark
def test_astar_is_at_least_10x_networkx_on_10x10() -> None:
    (row,) = bench_astar([10], {10: 300}, seed=0, budget_s=2.0, progress=print)
    assert row["networkx_costs_match"] and row["pathfinding_costs_match"]
    assert row["networkx_over_ours"] >= 10.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", default="600,30,10", help="worlds for sizes 10, 32, 64")
    args = parser.parse_args()
    counts = [int(x) for x in args.worlds.split(",")]
    bench_astar([10, 32, 64], dict(zip([10, 32, 64], counts)), seed=0, budget_s=3.0, progress=print)


if __name__ == "__main__":
    main()
