"""A*'s two searches against each other (same expansion order, same paths) and costs near the byte limit."""

from __future__ import annotations

import numpy as np
import pytest

from planners.astar import AStarPlanner, _layout, padded_costs, search
from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL, TraversalCosts
from prism_plan.core.worlds import generate_world


def _reference(tiles: np.ndarray, start, goal, costs: TraversalCosts):
    """The float reference search on the padded grid, as (cells, cost) or None."""
    h, w = tiles.shape
    rows, cols, width = _layout(h, w)
    found = search(padded_costs(tiles, costs), width, rows, cols, (start[0] + 1) * width + start[1] + 1,
                   (goal[0] + 1) * width + goal[1] + 1)
    if found is None:
        return None
    flat, total = found
    return [(rows[i], cols[i]) for i in flat], total


@pytest.mark.parametrize("costs", [TraversalCosts(), TraversalCosts(slippery=5.0, unknown=2.0)],
                         ids=["paper", "integer-5-2"])
def test_the_small_map_search_finds_the_reference_path_cell_for_cell(costs):
    # Both searches expand (f, h, cell) smallest first, so ties break the same way: same cells.
    rng = np.random.default_rng(21)
    planner, compared = AStarPlanner(), 0
    for _ in range(200):
        world = generate_world(10, float(rng.choice([0.0, 0.5, 1.0])), rng)
        tiles = world.tiles.copy()
        tiles[(rng.random(tiles.shape) < 0.3) & (tiles != GOAL)] = UNKNOWN
        tiles[world.start] = EMPTY
        got = planner.plan(tiles, world.start, world.goal, costs)
        ref = _reference(tiles, world.start, world.goal, costs)
        assert (got is None) == (ref is None)
        if got is not None:
            assert got.cells == ref[0] and got.cost == ref[1]
            compared += 1
    assert compared > 150


def test_open_grid_ties_break_toward_the_goal_in_a_fixed_order():
    # On an open 5x5 grid many shortest paths exist; the (f, h, cell) order picks this one.
    tiles = np.zeros((5, 5), dtype=np.int64)
    path = AStarPlanner().plan(tiles, (0, 0), (4, 4))
    assert path.cells == _reference(tiles, (0, 0), (4, 4), TraversalCosts())[0]
    assert path.cost == 8.0 and len(path.cells) == 9


@pytest.mark.parametrize("slippery", [253.0, 254.0, 255.0, 300.0], ids=lambda v: f"slippery-{v:g}")
def test_costs_near_the_byte_wall_are_still_optimal(slippery):
    # A corridor through one slippery cell, or a long way round: which is cheaper depends on the cost.
    tiles = np.full((3, 7), WALL, dtype=np.int64)
    tiles[0, :] = EMPTY
    tiles[0, 3] = SLIPPERY
    tiles[1, 0] = tiles[1, 6] = EMPTY
    tiles[2, :] = EMPTY
    tiles[0, 6] = GOAL
    costs = TraversalCosts(slippery=slippery)
    path = AStarPlanner().plan(tiles, (0, 0), (0, 6), costs)
    through, around = slippery + 5.0, 10.0
    assert path.cost == min(through, around)
    walled = tiles.copy()
    walled[2, 3] = WALL  # only the slippery corridor is left
    only = AStarPlanner().plan(walled, (0, 0), (0, 6), costs)
    assert only is not None and only.cost == through and (0, 3) in only.cells
