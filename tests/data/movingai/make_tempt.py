"""Write ``tempt.map`` and ``tempt.scen``: a map built to tempt diagonal corner cutting.

    python tests/data/movingai/make_tempt.py

Walls stand alone or touch only at corners (diagonal zig-zag lines and single
posts), so almost every straight-line diagonal route passes a wall's corner,
which MovingAI's rules forbid.  Scenario lengths come from the same
independent networkx oracle as ``make_scenarios.py`` (8-connected, diagonals
sqrt(2), no corner cutting; the map has no ``S``, so these are MovingAI's
lengths); buckets are ``floor(length / 4)`` as in MovingAI's files.
"""

from __future__ import annotations

import random

from make_scenarios import HERE, write

ROWS, COLS = 14, 22


def tempt_rows() -> list[str]:
    grid = [["." for _ in range(COLS)] for _ in range(ROWS)]
    for k in range(9):  # zig-zag lines whose cells touch only at corners
        grid[2 + k][3 + k] = "@"
        grid[1 + k][14 - k if k % 2 else 13 - k] = "@"
    rng = random.Random(7)
    for _ in range(22):  # single posts
        r, c = rng.randrange(ROWS), rng.randrange(COLS)
        grid[r][c] = "@"
    grid[12][2] = grid[12][3] = "T"  # a two-cell wall
    return ["".join(row) for row in grid]


def main() -> None:
    rows = tempt_rows()
    (HERE / "tempt.map").write_text(f"type octile\nheight {ROWS}\nwidth {COLS}\nmap\n" + "\n".join(rows) + "\n")
    write("tempt.map", "tempt.scen", "tempt.map", 30, seed=11)


if __name__ == "__main__":
    main()
