"""What the generator says about a cell once the carved walk is fixed.

Given the carved set C (the walk's cells, start and goal included) the cells are
independent: the start is empty, the goal is the goal, another carved cell is
slippery with ``path_slippery_prob`` and empty otherwise, and an uncarved cell
opens with ``open_prob`` (slippery with ``open_slippery_prob`` once open) and
stays a wall otherwise.  Sensing is exact, and which cells get seen depends only
on what has been seen and on the agent's choices, so the likelihood of the
memory is the product over observed cells of these numbers.

Relative to "no observed cell carved" a walk's likelihood is the product, over
the observed cells it carves (start and goal excluded), of ``carved / uncarved``
for the observed class: 0 for a wall, ``(1 - p_path) / (p_open (1 - p_open_slip))``
for an empty cell (10/3 by default).  Where the uncarved probability is 0 the
cell must be carved: its factor is the carved probability and a walk missing it
has likelihood 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prism_plan.core.tiles import EMPTY, GOAL, SLIPPERY, UNKNOWN, WALL
from prism_plan.core.worlds import WorldConfig
from worldmodels.posterior.smc import BLOCKED, CARVED_BIT, FREE, SEEN_EMPTY, SEEN_SLIPPERY

#: Class order of the (empty, wall, slippery) probability vectors below.
CLASSES = (EMPTY, WALL, SLIPPERY)


@dataclass(frozen=True)
class CellLaw:
    """Class probabilities of a non-start, non-goal cell, carved or not."""

    carved: tuple[float, float, float]
    uncarved: tuple[float, float, float]

    @classmethod
    def from_world(cls, config: WorldConfig) -> CellLaw:
        ps, po, pos = config.path_slippery_prob, config.open_prob, config.open_slippery_prob
        return cls(carved=(1.0 - ps, 0.0, ps), uncarved=(po * (1.0 - pos), 1.0 - po, po * pos))


@dataclass(frozen=True)
class Evidence:
    """The memory read as likelihood factors per cell (flattened, row-major)."""

    codes: np.ndarray         # (N,) uint8 cell code (see :mod:`.smc`) before any carving
    code_factor: np.ndarray   # (4,) weight factor of carving a cell of each evidence class
    must_carve: np.ndarray    # (M,) observed cells a consistent walk has to carve
    impossible: bool          # the memory has probability 0 whatever the walk
    observed: np.ndarray      # (N,) bool
    wall: np.ndarray          # (N,) bool: observed cells no walk may carve
    goal: int | None          # the observed goal cell, if seen


def read_evidence(memory: np.ndarray, start: int, law: CellLaw) -> Evidence:
    """Likelihood factors of a memory map for walks from ``start`` (a cell index)."""
    flat = np.asarray(memory).reshape(-1)
    observed = flat != UNKNOWN
    codes = np.full(flat.shape[0], FREE, dtype=np.uint8)
    code_factor = np.array([0.0, 1.0, 0.0, 0.0])
    must, impossible = [], False
    for k, (code, cell_code) in enumerate(zip(CLASSES, (SEEN_EMPTY, BLOCKED, SEEN_SLIPPERY))):
        cells = np.nonzero(flat == code)[0]
        carved, uncarved = law.carved[k], law.uncarved[k]
        if code != WALL:
            code_factor[cell_code] = carved / uncarved if uncarved > 0 else carved
        if not len(cells):
            continue
        codes[cells] = cell_code if carved > 0 else BLOCKED
        if uncarved == 0:
            must.extend(cells.tolist())
            impossible |= carved == 0
    goals = np.nonzero(flat == GOAL)[0]
    if len(goals) > 1:
        raise ValueError(f"memory holds {len(goals)} goal cells; the generator makes exactly one")
    goal = int(goals[0]) if len(goals) else None
    if flat[start] not in (EMPTY, UNKNOWN):
        impossible = True  # the generator always leaves the start empty
    codes[start] = FREE | CARVED_BIT
    if goal is not None:
        codes[goal] = FREE
        impossible |= goal == start
    must_arr = np.array([c for c in must if c not in (start, goal)], dtype=np.intp)
    return Evidence(codes=codes, code_factor=code_factor, must_carve=must_arr, impossible=impossible,
                    observed=observed, wall=codes == BLOCKED, goal=goal)


def class_marginals(carved: np.ndarray, goal: np.ndarray, law: CellLaw) -> np.ndarray:
    """(3 + 1, N) P(empty, wall, slippery, goal) from P(carved) and P(goal) per cell.

    ``carved`` counts the goal cell as carved (it is on the walk); start and
    observed cells are fixed by the caller.
    """
    carved_other = np.clip(carved - goal, 0.0, 1.0)
    free = np.clip(1.0 - carved, 0.0, 1.0)
    out = np.empty((4, carved.shape[0]))
    for k in range(3):
        out[k] = carved_other * law.carved[k] + free * law.uncarved[k]
    out[3] = goal
    return out
