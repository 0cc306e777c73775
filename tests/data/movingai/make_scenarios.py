"""Regenerate the test maps' .scen files: optimal lengths from networkx, independent of the toolkit's A*.

    python tests/data/movingai/make_scenarios.py

The graph is built here cell by cell with MovingAI's 8-connected rules (diagonal
sqrt(2) times a straight move, no corner cutting) and this toolkit's entry costs
(``S`` costs the paper's slippery 3.0, every other passable cell 1.0; a move
costs the target's entry cost times its length).  On maps without ``S`` these are
MovingAI's own optimal lengths.  ``rooms.map`` is written first from
``prism_plan.core.synthetic.rooms_map`` (cut to 24 x 40 so that x and y differ).
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import networkx as nx

HERE = Path(__file__).parent
PASSABLE = {".": 1.0, "G": 1.0, "S": 3.0}


def grid(path: Path) -> list[str]:
    lines = path.read_text().replace("\r\n", "\n").split("\n")
    height = int(lines[1].split()[1])
    return lines[4:4 + height]


def graph(rows: list[str]) -> nx.DiGraph:
    h, w = len(rows), len(rows[0])
    ok = lambda r, c: 0 <= r < h and 0 <= c < w and rows[r][c] in PASSABLE
    g = nx.DiGraph()
    for r in range(h):
        for c in range(w):
            if not ok(r, c):
                continue
            g.add_node((r, c))
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    if (dr, dc) == (0, 0) or not ok(r + dr, c + dc):
                        continue
                    if dr and dc and not (ok(r + dr, c) and ok(r, c + dc)):
                        continue
                    g.add_edge((r, c), (r + dr, c + dc),
                               weight=PASSABLE[rows[r + dr][c + dc]] * (math.sqrt(2) if dr and dc else 1.0))
    return g


def write(map_file: str, scen_file: str, name_in_scen: str, count: int, seed: int, crlf: bool = False,
          trailer: str = "") -> None:
    rows = grid(HERE / map_file)
    g = graph(rows)
    rng = random.Random(seed)
    nodes = sorted(g.nodes)
    lines = ["version 1"]
    while len(lines) <= count:
        (sr, sc), (gr, gc) = rng.sample(nodes, 2)
        try:
            length = nx.dijkstra_path_length(g, (sr, sc), (gr, gc))
        except nx.NetworkXNoPath:
            continue
        lines.append(f"{int(length // 4)}\t{name_in_scen}\t{len(rows[0])}\t{len(rows)}\t{sc}\t{sr}\t{gc}\t{gr}\t"
                     f"{length:.8f}")
    end = "\r\n" if crlf else "\n"
    (HERE / scen_file).write_bytes((end.join(lines) + end + trailer).encode())


def main() -> None:
    import sys

    sys.path.insert(0, str(HERE.parents[2]))
    from prism_plan.core.movingai import write_map
    from prism_plan.core.synthetic import rooms_map

    write_map(HERE / "rooms.map", rooms_map(40, seed=5, room=7, clutter=0.15, slippery=0.08)[:24])
    crlf = (HERE / "crlf.map")
    crlf.write_bytes(b"type octile\r\nheight 5\r\nwidth 9\r\nmap\r\n"
                     b"..@......\r\n..@.TT...\r\n.....T.@.\r\nG.@.....S\r\n..@..W...\r\n")
    write("corners.map", "corners.scen", "corners.map", 40, seed=1)
    write("rooms.map", "rooms.scen", "maps/dao/rooms.map", 60, seed=2,
          trailer="\nThis scenario set was generated for prism-plan's tests.\n")
    write("crlf.map", "crlf.scen", "mazes\\crlf.map", 20, seed=3, crlf=True)


if __name__ == "__main__":
    main()
