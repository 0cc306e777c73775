"""Change hints: the block of the overlaid map that can differ from a planner's previous call.

A planner that declares ``accepts_changes = True`` (an incremental search such
as D* Lite) is called with ``changed=``: a block ``(r0, r1, c0, c1)`` (rows
``r0:r1``, columns ``c0:c1``) outside which the map equals the map of its
previous call in the same episode, or None when the harness cannot guarantee
one (the planner then compares the whole map itself).

The harness gives a block only when it can prove it.  The overlaid map is the
evidence where known, else the world model's hypothesis.  The evidence changes
only inside the sensor's reach: memory is overwritten only with visible cells,
which lie within ``floor(radius)`` rows and columns of the agent
(:func:`sensed_block`); the current-view evidence of the no-memory ablation
changes inside the previous and the current view.  The hypothesis may change
anywhere, unless the world model declares ``hypothesis_follows_evidence = True``
(its tiles change between steps only where the evidence changed, e.g. memory-only,
whose hypothesis is the memory) and is not stochastic (a backtrack resample is a
new draw).  The block since the planner's last call is the union (bounding block)
of every step's sensed blocks since then; a call that raised or ran over its time
limit makes the next hint None (the planner may have kept a half-updated state).
"""

from __future__ import annotations

import math

from prism_plan.core.tiles import Cell

__all__ = ["Block", "ChangeTracker", "sensed_block"]

#: Rows ``r0:r1`` and columns ``c0:c1`` of a map (ends exclusive).
Block = tuple[int, int, int, int]


def sensed_block(pos: Cell, radius: float, shape: tuple[int, int]) -> Block:
    """The block holding every cell the sensor can see from ``pos`` (a disc of Euclidean ``radius``)."""
    reach = math.floor(radius)
    r, c = pos
    h, w = shape
    return max(r - reach, 0), min(r + reach + 1, h), max(c - reach, 0), min(c + reach + 1, w)


def union(a: Block | None, b: Block) -> Block:
    """The bounding block of ``a`` (None: empty) and ``b``."""
    if a is None:
        return b
    return min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])


class ChangeTracker:
    """The change hint of one episode's planner calls (see the module docstring).

    ``exact`` False (the world model may change its hypothesis anywhere): every hint is None.
    """

    def __init__(self, shape: tuple[int, int], radius: float, *, exact: bool, observation_only: bool) -> None:
        self.shape, self.radius = shape, radius
        self.exact, self.observation_only = exact, observation_only
        self._called = False  # the planner has a previous call whose map the pending block is relative to
        self._pending: Block | None = None  # changes since that call; None: none yet
        self._last_view: Block | None = None

    def sensed(self, pos: Cell) -> None:
        """The agent sensed from ``pos`` this step (the evidence may have changed there)."""
        if not self.exact:
            return
        block = sensed_block(pos, self.radius, self.shape)
        if self.observation_only and self._last_view is not None:
            self._pending = union(self._pending, self._last_view)  # last step's view is evidence no more
        self._last_view = block
        self._pending = union(self._pending, block)

    def take(self) -> Block | None:
        """The hint for a planner call now; the next hint is relative to this call's map."""
        if not self.exact:
            return None
        hint = (self._pending or (0, 0, 0, 0)) if self._called else None
        self._called, self._pending = True, None
        return hint

    def forget(self) -> None:
        """The last call failed: the next hint is None."""
        self._called, self._pending = False, None
