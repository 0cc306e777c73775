"""How long `prism-plan list` (and `compare --help`) take, from a fresh interpreter to the last line.

CPU seconds (user + system of the child process) are the measure: this
machine's cores are shared, so wall time varies with the load of the others,
while the CPU a command burns before it prints is what a user waits for on an
idle machine.  Wall time is printed beside it.  ``list`` reads entry-point
metadata only; before the plug-ins were left unimported it took 2.1 s of CPU
(torch, numba and OMPL loaded to list their names).

    python tests/benchmarks/bench_startup.py [--runs 5]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time

import pytest

#: The issue's bound for `prism-plan list`.
LIST_CPU_S = 0.5


def _command() -> list[str]:
    exe = shutil.which("prism-plan", path=os.path.dirname(sys.executable)) or shutil.which("prism-plan")
    return [exe] if exe else [sys.executable, "-m", "prism_plan"]


def time_command(args: list[str], runs: int = 5) -> dict[str, float]:
    """Median CPU and wall seconds of ``prism-plan ARGS`` over ``runs`` fresh processes."""
    cpu, wall = [], []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([*_command(), *args], check=True, capture_output=True)
        wall.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return {"cpu_s": statistics.median(cpu), "wall_s": statistics.median(wall)}


@pytest.mark.benchmark
def test_list_takes_under_half_a_second_of_cpu() -> None:
    listing = time_command(["list"])
    help_ = time_command(["compare", "--help"])
    print(f"list: {listing['cpu_s']:.3f} s CPU ({listing['wall_s']:.3f} s wall); "
          f"compare --help: {help_['cpu_s']:.3f} s CPU ({help_['wall_s']:.3f} s wall)")
    assert listing["cpu_s"] <= LIST_CPU_S
    assert help_["cpu_s"] <= LIST_CPU_S


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    for cmd in (["list"], ["compare", "--help"], ["--help"], ["list", "--check"]):
        t = time_command(cmd, args.runs)
        print(f"prism-plan {' '.join(cmd):<16} {t['cpu_s']:.3f} s CPU  {t['wall_s']:.3f} s wall  "
              f"(median of {args.runs})")


if __name__ == "__main__":
    main()
