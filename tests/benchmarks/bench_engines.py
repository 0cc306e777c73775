"""Sequential against lockstep episodes: the same units of work, one process, one thread.

Both sides run :func:`prism_plan.runs.harness.run_unit` on the same cases (the
paper protocol's worlds and agent seeds, chunks of ``chunk_size`` episodes)
with the same built plug-ins; only ``[harness] engine`` differs.  Both sides
are timed alternately, unit by unit, so machine load falls on both alike (the
unit's worlds are generated beforehand, as a run's later units find them kept); the
ratio is sequential seconds over lockstep seconds, in wall time and in the
process's CPU time (on a shared machine the CPU ratio is the steadier one).  It also counts the
episodes whose rows differ between the engines (float models may round
differently in batched products).

    python tests/benchmarks/bench_engines.py [--episodes 200] [--conditions gan+astar,dqn-memory]
    python -m pytest tests/benchmarks/bench_engines.py -m benchmark -s
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import pytest

from prism_plan.runs.config import load_config
from prism_plan.runs.harness import WorkUnit, build_conditions, run_unit
from prism_plan.runs.worlds import world_source

DEFAULT = ("memory+astar", "gan+astar", "no-memory+astar", "dqn-memory", "dqn-gan")
TIMING = ("plan_time_s", "model_time_s", "wall_time_s")


def _condition(cid: str):
    if "+" in cid:
        wm, planner = cid.split("+", 1)
        return build_conditions([wm], [planner], [])[0]
    return build_conditions([], [], [cid])[0]


def measure(conditions=DEFAULT, episodes_per_level: int = 200, estimate: int = 0,
            chunk_size: int | None = None) -> list[dict]:
    import torch

    torch.set_num_threads(1)
    base = load_config("paper")
    if chunk_size:
        base = base.with_section("protocol", dataclasses.replace(base.protocol, chunk_size=chunk_size))
    configs = {e: base.with_section("harness", dataclasses.replace(base.harness, engine=e))
               for e in ("sequential", "lockstep")}
    out = []
    for cid in conditions:
        condition = _condition(cid)
        seconds = {"sequential": 0.0, "lockstep": 0.0}
        cpu = {"sequential": 0.0, "lockstep": 0.0}
        rows = {"sequential": [], "lockstep": []}
        for level in base.protocol.randomness_levels:
            for start in range(0, episodes_per_level, base.protocol.chunk_size):
                unit = WorkUnit(condition, estimate, float(level),
                                tuple(range(start, min(start + base.protocol.chunk_size, episodes_per_level))))
                for episode in unit.episodes:  # a run generates each world once per process: both sides
                    world_source(base).world(unit.randomness, episode)  # find it kept (not the first one alone)
                for engine in ("sequential", "lockstep"):  # alternate: load hits both alike
                    t0, c0 = time.perf_counter(), time.process_time()
                    got = run_unit(unit, configs[engine])
                    seconds[engine] += time.perf_counter() - t0
                    cpu[engine] += time.process_time() - c0
                    rows[engine] += [{k: v for k, v in r.items() if k not in TIMING} for r in got]
        differ = sum(a != b for a, b in zip(rows["sequential"], rows["lockstep"]))
        n = len(rows["lockstep"])
        out.append({"condition": cid, "episodes": n, "sequential_s": seconds["sequential"],
                    "lockstep_s": seconds["lockstep"], "ratio": seconds["sequential"] / seconds["lockstep"],
                    "sequential_cpu_s": cpu["sequential"], "lockstep_cpu_s": cpu["lockstep"],
                    "cpu_ratio": cpu["sequential"] / cpu["lockstep"],
                    "episodes_differing": differ,
                    "success_sequential": sum(r["success"] for r in rows["sequential"]) / n,
                    "success_lockstep": sum(r["success"] for r in rows["lockstep"]) / n,
                    "steps_all_sequential": sum(r["steps_all"] for r in rows["sequential"]) / n,
                    "steps_all_lockstep": sum(r["steps_all"] for r in rows["lockstep"]) / n})
    return out


def _print(results: list[dict]) -> None:
    print(f"{'condition':<18} {'episodes':>8} {'sequential s':>13} {'lockstep s':>11} {'ratio':>7} "
          f"{'seq. CPU s':>11} {'lock. CPU s':>12} {'CPU ratio':>10} {'differ':>7}")
    for r in results:
        print(f"{r['condition']:<18} {r['episodes']:>8} {r['sequential_s']:>13.2f} {r['lockstep_s']:>11.2f} "
              f"{r['ratio']:>6.1f}x {r['sequential_cpu_s']:>11.2f} {r['lockstep_cpu_s']:>12.2f} "
              f"{r['cpu_ratio']:>9.1f}x {r['episodes_differing']:>7}")


@pytest.mark.benchmark
def test_lockstep_is_faster_on_learned_conditions():
    results = measure(("gan+astar", "dqn-memory"), episodes_per_level=25)
    _print(results)
    for r in results:
        assert r["ratio"] > 1.0, r


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200, help="Episodes per level (paper: 200).")
    parser.add_argument("--conditions", default=",".join(DEFAULT))
    parser.add_argument("--chunk", type=int, default=None, help="Episodes per unit (default: protocol.chunk_size).")
    parser.add_argument("--json", default=None, help="Also write the results here.")
    args = parser.parse_args()
    results = measure(tuple(args.conditions.split(",")), args.episodes, chunk_size=args.chunk)
    _print(results)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
