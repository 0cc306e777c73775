from __future__ import annotations

import numpy as np
import pytest

from prism_plan.core.paths import InvalidPathError, Path, validate_path
from prism_plan.core.tiles import SLIPPERY, WALL

TILES = np.zeros((4, 4), dtype=int)
TILES[1, 1] = WALL
TILES[0, 2] = SLIPPERY


def test_a_good_path_is_accepted_and_costed():
    path = validate_path([(0, 0), (0, 1), (0, 2), (0, 3)], TILES, (0, 0), (0, 3))
    assert isinstance(path, Path) and path.cost == 1 + 3 + 1


@pytest.mark.parametrize("cells,why", [
    ([], "empty"),
    ([(0, 1), (0, 2), (0, 3)], "starts at"),
    ([(0, 0), (0, 1), (0, 2)], "ends at"),
    ([(0, 0), (0, 2), (0, 3)], "4-connected"),
    ([(0, 0), (1, 1), (0, 3)], "wall"),
    ([(0, 0), (1, 0), (1, 1), (1, 2), (0, 2), (0, 3)], "wall"),
    ([(0, 0), (-1, 0), (-1, 1), (0, 1), (0, 2), (0, 3)], "out of bounds"),
    ([(0, 0), (1, 1), (1, 2), (1, 3), (0, 3)], "wall"),
    ([(0, 0), (1, 0), (0, 1), (0, 2), (0, 3)], "4-connected"),  # diagonal corner cut
    ("abc", "expected a Path"),
    ([(0, 0), "x"], r"not a \(row, col\) pair"),
    ([(0, 0), (0.5, 1)], "not an integer cell"),
], ids=["empty", "wrong-start", "wrong-end", "jump", "through-wall", "via-wall", "out-of-bounds",
        "diagonal-into-wall", "diagonal", "string", "garbage", "fractional"])
def test_each_kind_of_bad_path_is_rejected(cells, why):
    with pytest.raises(InvalidPathError, match=why):
        validate_path(cells, TILES, (0, 0), (0, 3))


def test_a_path_record_is_accepted_like_a_list():
    rec = Path(cells=[(0, 0), (1, 0), (2, 0)], cost=0.0)
    assert validate_path(rec, TILES, (0, 0), (2, 0)).cost == 2.0
