"""A* at every size and connectivity: 8-connected costs against an independent Dijkstra oracle,
the compiled kernels against the Python reference search, one tile-code check everywhere, and a
golden digest that pins the paper's 4-connected answers to what they were before the kernel."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from planners.astar import AStarPlanner, DijkstraPlanner, _layout, padded_costs, search
from prism_plan.core.paths import InvalidPathError, validate_path
from prism_plan.core.tiles import EMPTY, SLIPPERY, UNKNOWN, WALL, TraversalCosts
from prism_plan.core.worlds import generate_world


def oracle_cost_8(tiles: np.ndarray, start, goal, costs: TraversalCosts) -> float:
    """scipy Dijkstra on the directed 8-connected graph built cell by cell with MovingAI's rules."""
    h, w = tiles.shape
    cost = costs.grid(tiles)
    free = tiles != WALL
    rows, cols, data = [], [], []
    for r in range(h):
        for c in range(w):
            if not free[r, c]:
                continue
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    r2, c2 = r + dr, c + dc
                    if (dr, dc) == (0, 0) or not (0 <= r2 < h and 0 <= c2 < w) or not free[r2, c2]:
                        continue
                    if dr and dc and not (free[r + dr, c] and free[r, c + dc]):
                        continue  # no corner cutting
                    rows.append(r * w + c)
                    cols.append(r2 * w + c2)
                    data.append(cost[r2, c2] * (math.sqrt(2) if dr and dc else 1.0))
    graph = csr_matrix((data, (rows, cols)), shape=(h * w, h * w))
    return float(dijkstra(graph, indices=start[0] * w + start[1])[goal[0] * w + goal[1]])


def _worlds(size: int, count: int, seed: int, unknown: float = 0.3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        world = generate_world(size, float(rng.choice([0.0, 0.5, 1.0])), rng)
        tiles = world.tiles.copy()
        hide = rng.random(tiles.shape) < unknown
        hide[world.start] = hide[world.goal] = False
        tiles[hide] = UNKNOWN
        yield tiles, world.start, world.goal


@pytest.mark.parametrize("size,count", [(10, 120), (24, 30), (40, 10)], ids=["10x10", "24x24", "40x40"])
@pytest.mark.parametrize("costs", [TraversalCosts(), TraversalCosts(slippery=2.5, unknown=1.5)],
                         ids=["paper-costs", "float-costs"])
def test_8_connected_cost_equals_dijkstra_oracle(size: int, count: int, costs: TraversalCosts) -> None:
    planner = AStarPlanner(connectivity=8)
    diagonal_paths = 0
    for tiles, start, goal in _worlds(size, count, seed=size):
        path = planner.plan(tiles, start, goal, costs)
        assert path is not None
        checked = validate_path(path, tiles, start, goal, costs, connectivity=8)
        assert path.cost == pytest.approx(checked.cost, rel=1e-12)
        assert path.cost == pytest.approx(oracle_cost_8(tiles, start, goal, costs), rel=1e-12)
        assert path.info["expansions"] >= 1
        diagonal_paths += any(a[0] != b[0] and a[1] != b[1] for a, b in zip(path.cells, path.cells[1:]))
    assert diagonal_paths > count // 2  # the worlds really exercise diagonal moves


def test_8_connected_dijkstra_matches_astar() -> None:
    a, d = AStarPlanner(connectivity=8), DijkstraPlanner(connectivity=8)
    for tiles, start, goal in _worlds(16, 40, seed=4):
        assert a.plan(tiles, start, goal).cost == pytest.approx(d.plan(tiles, start, goal).cost, rel=1e-12)


def test_no_corner_cutting_and_slippery_diagonals() -> None:
    tiles = np.full((3, 3), EMPTY, dtype=np.int64)
    tiles[0, 1] = WALL
    # (0,0) -> (1,1) would pass the wall's corner: the way round is two straight moves.
    assert AStarPlanner(connectivity=8).plan(tiles, (0, 0), (1, 1)).cost == 2.0
    tiles[0, 1] = EMPTY
    tiles[1, 1] = SLIPPERY
    # Into a slippery cell diagonally: 3 * sqrt(2) = 4.24 < two straight moves through an empty
    # cell then the slippery one (1 + 3).  Entry cost of the target times the move's length.
    path = AStarPlanner(connectivity=8).plan(tiles, (0, 0), (1, 1))
    assert path.cells == [(0, 0), (0, 1), (1, 1)] and path.cost == 4.0
    # Corner to corner: through the slippery centre 3*sqrt2 + sqrt2 = 5.66; round it 1 + sqrt2 + 1.
    path = AStarPlanner(connectivity=8).plan(tiles, (0, 0), (2, 2))
    assert path.cost == pytest.approx(2 + math.sqrt(2), rel=1e-12)
    assert (1, 1) not in path.cells


@pytest.mark.parametrize("costs", [TraversalCosts(), TraversalCosts(slippery=2.5, unknown=1.5)],
                         ids=["packed-integer-key", "float-key"])
def test_compiled_kernel_returns_the_python_reference_path(costs: TraversalCosts) -> None:
    planner = AStarPlanner()
    for tiles, start, goal in _worlds(32, 25, seed=9):
        h, w = tiles.shape
        rows, cols, width = _layout(h, w)
        flat, total = search(padded_costs(tiles, costs), width, rows, cols,
                             (start[0] + 1) * width + start[1] + 1, (goal[0] + 1) * width + goal[1] + 1)
        path = planner.plan(tiles, start, goal, costs)
        assert path.cells == [(rows[i], cols[i]) for i in flat]
        assert path.cost == total


@pytest.mark.parametrize(("connectivity", "diagonal", "corner_cut", "weight"),
                         [(4, 1.0, False, 1.0), (4, 1.0, False, 0.0), (8, 1.0, False, 1.0), (8, 1.0, True, 1.0),
                          (8, 1.0, True, 0.0)],
                         ids=["4-connected", "4-connected-dijkstra", "8-unit-diagonal", "8-unit-corner-cutting",
                              "8-unit-corner-cutting-dijkstra"])
def test_packed_kernel_returns_the_float_kernels_path(connectivity, diagonal, corner_cut, weight) -> None:
    """The written-out packed kernel (planners.gridpacked) against the table-driven float kernel: the
    same path, cost and expansions on 48x48 maps with walls, slippery and unknown cells."""
    from planners import gridsearch
    from planners.astar import _cost_table, _moves

    class Rules(AStarPlanner):
        _diagonal_length = diagonal
        _corner_cutting = corner_cut
        heuristic_weight = weight

    planner = Rules(connectivity)
    kind = gridsearch.MANHATTAN if connectivity == 4 else gridsearch.CHEBYSHEV
    costs = TraversalCosts()
    for tiles, start, goal in _worlds(48, 12, seed=connectivity + int(corner_cut)):
        got = planner.plan(tiles, start, goal, costs)
        h, w = tiles.shape
        rows, cols, width = _layout(h, w)
        ws = gridsearch.Workspace((h + 2) * width)
        assert gridsearch.fill_costs(tiles, _cost_table(costs), ws.cost)
        s, g = (start[0] + 1) * width + start[1] + 1, (goal[0] + 1) * width + goal[1] + 1
        flat, total, expansions, _ = gridsearch.astar(ws.cost, width, s, g, *_moves(width, connectivity, diagonal),
                                                      corner_cut, kind, weight, ws.g, ws.came, ws.mark, ws.heap, 1)
        if not len(flat):
            assert got is None
            continue
        assert got.cells == [(rows[i], cols[i]) for i in flat.tolist()]
        assert (got.cost, got.info["expansions"]) == (total, expansions)


@pytest.mark.parametrize("connectivity", [4, 8], ids=["4-connected", "8-connected"])
def test_compiled_kernels_refuse_a_start_or_goal_on_a_wall(connectivity: int) -> None:
    tiles = np.zeros((30, 30), dtype=np.int64)  # > 400 cells: the compiled kernels
    for costs in (TraversalCosts(), TraversalCosts(slippery=2.5)):  # packed and float kernels
        tiles[0, 0] = WALL
        assert AStarPlanner(connectivity).plan(tiles, (0, 0), (29, 29), costs) is None
        tiles[0, 0], tiles[29, 29] = EMPTY, WALL
        assert AStarPlanner(connectivity).plan(tiles, (0, 0), (29, 29), costs) is None
        tiles[29, 29] = EMPTY


def test_whole_number_costs_too_large_for_the_packed_state_still_give_the_reference_path() -> None:
    """Costs whose sums pass 2**31 cannot live in the packed kernel's 32-bit g: the float kernel runs."""
    costs = TraversalCosts(empty=2.0**28, unknown=2.0**28, slippery=3 * 2.0**28, goal=2.0**28)  # paths > 2**32
    for tiles, start, goal in _worlds(32, 5, seed=4):
        h, w = tiles.shape
        rows, cols, width = _layout(h, w)
        flat, total = search(padded_costs(tiles, costs), width, rows, cols,
                             (start[0] + 1) * width + start[1] + 1, (goal[0] + 1) * width + goal[1] + 1)
        path = AStarPlanner().plan(tiles, start, goal, costs)
        assert path.cells == [(rows[i], cols[i]) for i in flat] and path.cost == total


@pytest.mark.parametrize("code", [7, -2, 256], ids=["code-7", "code-minus-2", "code-256"])
@pytest.mark.parametrize("size", [10, 30], ids=["10x10", "30x30"])
@pytest.mark.parametrize("connectivity", [4, 8], ids=["4-connected", "8-connected"])
@pytest.mark.parametrize("dtype", [np.int64, np.int32], ids=["int64", "int32"])
def test_bad_tile_codes_raise_the_same_error_at_every_size(code, size, connectivity, dtype) -> None:
    tiles = np.zeros((size, size), dtype=dtype)
    tiles[size // 2, size // 3] = code
    with pytest.raises(ValueError, match=r"^tiles must hold codes -1 \(unknown\), 0 \(empty\), 1 \(wall\)"):
        AStarPlanner(connectivity=connectivity).plan(tiles, (0, 0), (size - 1, size - 1))


@pytest.mark.parametrize("value", [3, 6, "8", True], ids=["3", "6", "string-8", "bool"])
def test_connectivity_must_be_4_or_8(value) -> None:
    with pytest.raises(ValueError, match="connectivity must be 4 or 8"):
        AStarPlanner(connectivity=value)


def test_validation_accepts_diagonals_only_when_8_connected() -> None:
    tiles = np.zeros((3, 3), dtype=np.int64)
    cells = [(0, 0), (1, 1), (2, 2)]
    assert validate_path(cells, tiles, (0, 0), (2, 2), connectivity=8).cost == pytest.approx(2 * math.sqrt(2))
    with pytest.raises(InvalidPathError, match="not one 4-connected move"):
        validate_path(cells, tiles, (0, 0), (2, 2))
    tiles[0, 1] = WALL
    with pytest.raises(InvalidPathError, match=r"cuts the corner of the wall \(0, 1\)"):
        validate_path(cells, tiles, (0, 0), (2, 2), connectivity=8)
    with pytest.raises(InvalidPathError, match="not one 8-connected move"):
        validate_path([(0, 0), (2, 2)], tiles, (0, 0), (2, 2), connectivity=8)


#: sha256 of (cells, cost) of 1,200 answers of the 4-connected A* as it was before the compiled
#: kernel (main at 5357e60): 10, 16 and 24 cells a side, 40 % unknown, paper and 2.5 slippery costs.
GOLDEN_4_CONNECTED = "f6eeabee87d75118aa6acd06cdcb42cea1b7ca52ba7be5183fabcc2a22313d94"


def test_4_connected_answers_are_byte_identical_to_before() -> None:
    digest = hashlib.sha256()
    rng = np.random.default_rng(2024)
    planner = AStarPlanner()
    for size in (10, 16, 24):
        for _ in range(200):
            world = generate_world(size, float(rng.choice([0.0, 0.25, 0.5, 0.75, 1.0])), rng)
            tiles = world.tiles.copy()
            hide = rng.random(tiles.shape) < 0.4
            hide[world.start] = False
            tiles[hide] = UNKNOWN
            for costs in (TraversalCosts(), TraversalCosts(slippery=2.5)):
                path = planner.plan(tiles, world.start, world.goal, costs)
                digest.update(repr((path.cells, path.cost)).encode() if path else b"none")
    assert digest.hexdigest() == GOLDEN_4_CONNECTED


def test_from_context_reads_the_worlds_connectivity() -> None:
    from types import SimpleNamespace

    from planners.dstar_lite import DStarLitePlanner
    from prism_plan.runs.config import load_config
    from prism_plan.contracts.interfaces import PluginContext, build_plugin

    assert build_plugin(AStarPlanner, PluginContext(load_config("paper"))).connectivity == 4
    eight = SimpleNamespace(world=SimpleNamespace(connectivity=8, size=64))
    for cls in (AStarPlanner, DStarLitePlanner):
        planner = build_plugin(cls, PluginContext(eight))
        assert planner.connectivity == 8
        tiles = np.zeros((40, 40), dtype=np.int64)
        assert planner.plan(tiles, (0, 0), (39, 39)).cost == pytest.approx(39 * math.sqrt(2))
