"""Pictures and statistics of the world families (reports/families/): one PNG per family, five levels at 32 x 32.

    python tests/benchmarks/families_report.py [--worlds 200] [--out reports/families]

Statistics are over the first ``--worlds`` worlds of each family's test split per level: wall
density, mean BFS start-goal moves, and the mean detour (BFS moves / Manhattan distance).
Prints the markdown table that reports/families/README.md holds.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap

from prism_plan.core.families import FAMILIES, LEVELS, parameters, split_world
from prism_plan.core.connectivity import bfs_moves
from prism_plan.core.tiles import WALL

SIZE = 32


def picture(name: str, out: Path) -> Path:
    fig, axes = plt.subplots(1, len(LEVELS), figsize=(10, 2.5))
    cmap = ListedColormap(["#f4f1ea", "#2b2b2b"])
    for ax, level in zip(axes, LEVELS):
        world = split_world(name, SIZE, level, "test", 0)
        ax.imshow(world.tiles == WALL, cmap=cmap, vmin=0, vmax=1, interpolation="nearest")
        ax.plot(world.start[1], world.start[0], "o", color="#1a9850", ms=5)
        ax.plot(world.goal[1], world.goal[0], "*", color="#d73027", ms=8)
        value = parameters(name, SIZE, level)
        ax.set_title(f"level {level}: {FAMILIES[name].parameter} {value:g}", fontsize=7)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"{name} (32 x 32, test-split world 0 of each level; start o, goal *)", fontsize=9)
    fig.tight_layout()
    path = out / f"{name}.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def statistics(name: str, level: float, n: int) -> tuple[float, float, float]:
    density, moves, detour = [], [], []
    for i in range(n):
        world = split_world(name, SIZE, level, "test", i)
        d = bfs_moves(world.tiles, world.start, world.goal, 4, WALL)
        manhattan = abs(world.start[0] - world.goal[0]) + abs(world.start[1] - world.goal[1])
        density.append(float((world.tiles == WALL).mean()))
        moves.append(d)
        detour.append(d / manhattan)
    return float(np.mean(density)), float(np.mean(moves)), float(np.mean(detour))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=200)
    parser.add_argument("--out", default="reports/families")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("| family | level | parameter | wall density | mean BFS start-goal moves | mean detour (BFS / Manhattan) |")
    print("|---|---|---|---|---|---|")
    for name in FAMILIES:
        picture(name, out)
        for level in LEVELS:
            density, moves, detour = statistics(name, level, args.worlds)
            print(f"| {name} | {level} | {FAMILIES[name].parameter} {parameters(name, SIZE, level):g} | "
                  f"{density:.3f} | {moves:.1f} | {detour:.2f} |")


if __name__ == "__main__":
    main()
