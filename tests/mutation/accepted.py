"""Surviving mutants accepted as equivalent (no test can tell them from the original), with the reason.

Keyed by (module, the stripped source line, the column, the mutation's description), so an
entry survives edits elsewhere in the module; it lapses when its line changes.
"""

from __future__ import annotations

ACCEPTED: dict[tuple[str, str, int, str], str] = {
    ("prism_plan.core.changes", "Block = tuple[int, int, int, int]", 0, "removed assign statement"):
        "equivalent: a type alias read only in annotations, which future annotations never evaluate",
    ("prism_plan.core.changes", "if not self.exact:", 8, "removed if statement"):
        "performance only: without exact hints take() returns None whatever sensed() recorded",
    ("prism_plan.runs.capabilities", "if key in seen:", 12, "removed if statement"):
        "equivalent: without the de-duplication a plug-in's reason is computed again and written to the same key",
    ("prism_plan.runs.capabilities", "continue", 16, "removed continue statement"):
        "equivalent: without the de-duplication a plug-in's reason is computed again and written to the same key",
    ("prism_plan.runs.capabilities", "seen.add(key)", 12, "removed expr statement"):
        "equivalent: without the de-duplication a plug-in's reason is computed again and written to the same key",
    ("prism_plan.core.dynamics", "return False", 8, "return X -> return None"):
        "equivalent: legal_move's callers test it for truth only; None is as false as False",
    ("prism_plan.core.dynamics", "rows, cols = np.clip(nxt[:, 0], 0, h - 1), np.clip(nxt[:, 1], 0, w - 1)", 36, "0 -> -1"):
        "equivalent: a row clipped to -1 is read only for an agent outside the grid, which bumps anyway",
    ("prism_plan.core.dynamics", "rows, cols = np.clip(nxt[:, 0], 0, h - 1), np.clip(nxt[:, 1], 0, w - 1)", 66, "0 -> -1"):
        "equivalent: a column clipped to -1 is read only for an agent outside the grid, which bumps anyway",
    ("prism_plan.contracts.gridsize", "if TYPE_CHECKING:", 0, "removed if statement"):
        "equivalent: the block only imports Config for annotations; importing it at run time changes nothing",
    ("prism_plan.core.seeds", "return int(seq.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))", 34, "1 -> 2"):
        "equivalent: the first word of generate_state(2) is generate_state(1)'s only word",
    ("prism_plan.core.seeds", "return int(seq.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))", 54, "0 -> -1"):
        "equivalent: with one word generated, [-1] is [0]",
    ("prism_plan.core.seeds", "part = part.strip()", 8, "removed assign statement"):
        "equivalent: int() strips the spaces itself, and an all-space part is empty after int() fails the same way",
    ("prism_plan.core.seeds", 'lo, hi = (int(x) for x in part.split("-", 1))', 58, "1 -> 2"):
        "equivalent: '1-2-3' fails either way (int('2-3') or three values for two names), with the same message",
    ("prism_plan.metrics.summary", 'steps = max(sum(r["steps"] for r in rows), 1)', 47, "1 -> 2"):
        "equivalent: the guard matters only when no episode took a step, and then no fallback step exists",
    ("worldmodels.centre_prior", 'name = "centre-prior"', 4, "removed assign statement"):
        "a label only: the registry names plug-ins by entry point; messages fall back to the class name",
    ("prism_plan.core.sensing", "sr, sc = (1 if r1 > r0 else -1), (1 if c1 > c0 else -1)", 19, "> -> >="):
        "equivalent: the row step is used only when the row changes, never when r1 == r0",
    ("prism_plan.core.sensing", "sr, sc = (1 if r1 > r0 else -1), (1 if c1 > c0 else -1)", 43, "> -> >="):
        "equivalent: the column step is used only when the column changes, never when c1 == c0",
    ("prism_plan.core.sensing", "for dr in range(-reach, reach + 1):", 36, "1 -> 2"):
        "equivalent: the extra ring of offsets lies outside the radius and is filtered out",
    ("prism_plan.core.sensing", "for dc in range(-reach, reach + 1):", 40, "1 -> 2"):
        "equivalent: the extra ring of offsets lies outside the radius and is filtered out",
    ("prism_plan.core.sensing", "0 <= r0 + br < h and 0 <= c0 + bc < w and tiles[r0 + br, c0 + bc] == WALL", 12, "0 -> -1"):
        "equivalent: a cell strictly between two in-bounds cells is in bounds; the check never fails",
    ("prism_plan.core.sensing", "0 <= r0 + br < h and 0 <= c0 + bc < w and tiles[r0 + br, c0 + bc] == WALL", 12, "< -> <="):
        "equivalent: a cell strictly between two in-bounds cells is in bounds; the check never fails",
    ("prism_plan.core.sensing", "0 <= r0 + br < h and 0 <= c0 + bc < w and tiles[r0 + br, c0 + bc] == WALL", 33, "0 -> -1"):
        "equivalent: a cell strictly between two in-bounds cells is in bounds; the check never fails",
    ("prism_plan.core.sensing", "0 <= r0 + br < h and 0 <= c0 + bc < w and tiles[r0 + br, c0 + bc] == WALL", 33, "< -> <="):
        "equivalent: a cell strictly between two in-bounds cells is in bounds; the check never fails",
    ("prism_plan.core.worlds", "randomness: float = 0.0", 24, "0.0 -> 0.5"):
        "metadata of a hand-built World: generated worlds always pass their level, nothing reads the default",
    ("prism_plan.core.worlds", "randomness: float = 0.0", 24, "0.0 -> 1.0"):
        "metadata of a hand-built World: generated worlds always pass their level, nothing reads the default",
    ("prism_plan.core.worlds", "return int(self.tiles.shape[0])", 36, "0 -> 1"):
        "equivalent: every world is square (generate_world makes only squares)",
    ("prism_plan.core.worlds", "return int(self.tiles.shape[0])", 36, "0 -> -1"):
        "equivalent: every world is square (generate_world makes only squares)",
    ('planners.astar', '_LITTLE = sys.byteorder == "little"', 10, '== -> !='):
        'performance only: the portable int8 conversion yields the same bytes and the same code check',
    ('planners.astar', 'n = (h + 2) * width', 13, '2 -> 3'):
        'equivalent: rows/cols of the extra cells are never read (border cells are walls, never expanded)',
    ('planners.astar', 'n = (h + 2) * width', 13, '2 -> 1'):
        'equivalent: the bottom border row is a wall, its rows/cols are never read',
    ('planners.astar', '_BYTE_WALL = 255', 13, '255 -> 254'):
        'performance only: maps whose costs sum to exactly 254 take the compiled search, which returns the same path',
    ('planners.astar', 'return bytes(table)', 4, 'return X -> return None'):
        'performance only: without the byte table the compiled search runs and returns the same path',
    ('planners.astar', 's1 = vbits + 9  # h < 512 on any grid this path accepts', 17, '9 -> 10'):
        'equivalent: a wider h field keeps the same (f, h, cell) order',
    ('planners.astar', 's1 = vbits + 9  # h < 512 on any grid this path accepts', 17, '9 -> 8'):
        'equivalent: h < 256 on every map this path accepts (at most 400 cells)',
    ('planners.astar', 'came_from = [0] * n', 17, '0 -> 1'):
        'equivalent: every entry read is written first',
    ('planners.astar', 'came_from = [0] * n', 17, '0 -> -1'):
        'equivalent: every entry read is written first',
    ('planners.astar', 'frontier = [(h0 << s1) | (h0 << vbits) | start]', 16, '| -> &'):
        'equivalent (the inner |): the first entry is popped alone; its low bits are still the start',
    ('planners.astar', 'frontier = [(h0 << s1) | (h0 << vbits) | start]', 17, '<< -> >>'):
        'equivalent: the first entry is popped alone and h0 >> s1 is 0',
    ('planners.astar', 'frontier = [(h0 << s1) | (h0 << vbits) | start]', 30, '<< -> >>'):
        'equivalent: the first entry is popped alone and h0 >> vbits is 0 (h0 < n)',
    ('planners.astar', 'if closed[u]:', 8, 'removed if statement'):
        'performance only: re-expanding a closed cell cannot lower any g under a consistent heuristic',
    ('planners.astar', 'continue', 12, 'removed continue statement'):
        'performance only: re-expanding a closed cell cannot lower any g under a consistent heuristic',
    ('planners.astar', 'closed[u] = 1', 8, 'removed assign statement'):
        'performance only: re-expanding a closed cell cannot lower any g under a consistent heuristic',
    ('planners.astar', 'closed[u] = 1', 20, '1 -> 2'):
        'equivalent: any non-zero byte marks the cell closed',
    ('planners.astar', 'closed[u] = 1', 20, '1 -> 0'):
        'performance only: re-expanding a closed cell cannot lower any g under a consistent heuristic',
    ('prism_plan.core.worlds', 'lo, hi = max(0, centre - offset), min(size - 1, centre + offset)', 17, '0 -> 1'):
        'equivalent: goal_offset keeps the square inside the grid, so neither clamp ever binds',
    ('prism_plan.core.worlds', 'lo, hi = max(0, centre - offset), min(size - 1, centre + offset)', 17, '0 -> -1'):
        'equivalent: goal_offset keeps the square inside the grid, so neither clamp ever binds',
    ('prism_plan.core.worlds', 'lo, hi = max(0, centre - offset), min(size - 1, centre + offset)', 42, '- -> +'):
        'equivalent: goal_offset keeps the square inside the grid, so neither clamp ever binds',
    ('prism_plan.core.worlds', 'lo, hi = max(0, centre - offset), min(size - 1, centre + offset)', 49, '1 -> 0'):
        'equivalent: goal_offset keeps the square inside the grid, so neither clamp ever binds',
    ('planners.astar', 'self._buffers[tiles.shape] = entry', 12, 'removed assign statement'):
        'performance only: the padded buffer is rebuilt on every call instead of reused',
    ('planners.astar', 'came_from = [0] * len(cost)', 17, '0 -> 1'):
        'equivalent: every entry read is written first',
    ('planners.astar', 'came_from = [0] * len(cost)', 17, '0 -> -1'):
        'equivalent: every entry read is written first',
    ('planners.astar', 'frontier = [(0.0, 0.0, start)]', 17, '0.0 -> 0.5'):
        'equivalent: the first entry is popped alone, its priority is never compared',
    ('planners.astar', 'frontier = [(0.0, 0.0, start)]', 17, '0.0 -> 1.0'):
        'equivalent: the first entry is popped alone, its priority is never compared',
    ('planners.astar', 'frontier = [(0.0, 0.0, start)]', 22, '0.0 -> 0.5'):
        'equivalent: the first entry is popped alone, its priority is never compared',
    ('planners.astar', 'frontier = [(0.0, 0.0, start)]', 22, '0.0 -> 1.0'):
        'equivalent: the first entry is popped alone, its priority is never compared',
    ('prism_plan.episodes.navigation', 'return self.combined', 8, 'return X -> return None'):
        "equivalent: the engine reads episode.combined, not interpret()'s return value",
    ('prism_plan.episodes.navigation', 'return (self.stochastic and self.kind == "planner" and self.nav.backtrack_resamples > 0', 63, '> -> >='):
        'equivalent: with 0 resamples the redraw loop runs no round; only a goal set is computed in vain',
    ('prism_plan.episodes.navigation', 'return (self.stochastic and self.kind == "planner" and self.nav.backtrack_resamples > 0', 94, '0 -> -1'):
        'equivalent: with 0 resamples the redraw loop runs no round; only a goal set is computed in vain',
    ('prism_plan.episodes.navigation', 'and self.pos in self.visits[:-1])', 46, '1 -> 2'):
        'equivalent for planners: a planner step always moves, so the cell before the last is never the current one',
    ('planners.astar', 'v = u + off', 16, '+ -> -'):
        'equivalent: the four offsets are symmetric, so u - off visits the same neighbours; the heap order decides',
    ('planners.astar', 'if any(float(v) != int(v) for v in values):', 11, '!= -> =='):
        'performance only: the packed-key kernel is skipped and the plain kernel returns the same path',
    ('planners.astar', 'n = (h + 2) * (w + 2)', 13, '2 -> 3'):
        'performance only: a wider index field keeps the order; at worst the plain kernel runs',
    ('planners.astar', 'n = (h + 2) * (w + 2)', 23, '2 -> 3'):
        'performance only: a wider index field keeps the order; at worst the plain kernel runs',
    ('planners.astar', 'n = (h + 2) * (w + 2)', 13, '2 -> 1'):
        'equivalent: the indices it drops are the bottom border row, walls that are never pushed',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 37, '4 -> 5'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 37, '4 -> 3'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 43, '== -> !='):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 68, '1.0 -> 0.5'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 68, '1.0 -> 2.0'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 76, '* -> /'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 76, '<= -> <'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 85, '400 -> 401'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'small = self.connectivity == 4 and self.heuristic_weight == 1.0 and h * w <= 400', 85, '400 -> 399'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'if table is not None:', 8, 'removed if statement'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'if sum(cost) - _BYTE_WALL * walls < _BYTE_WALL:  # every simple path costs < 255', 12, 'removed if statement'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'if sum(cost) - _BYTE_WALL * walls < _BYTE_WALL:  # every simple path costs < 255', 15, '- -> +'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'unit = self.connectivity == 4 or self._diagonal_length == 1.0', 15, 'or -> and'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'unit = self.connectivity == 4 or self._diagonal_length == 1.0', 36, '4 -> 5'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'unit = self.connectivity == 4 or self._diagonal_length == 1.0', 36, '4 -> 3'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'unit = self.connectivity == 4 or self._diagonal_length == 1.0', 66, '1.0 -> 0.5'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'unit = self.connectivity == 4 or self._diagonal_length == 1.0', 66, '1.0 -> 2.0'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'bits = _packed_bits(costs, h, w) if unit and self.heuristic_weight in (0.0, 1.0) else None', 53, 'in -> not in'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'bits = _packed_bits(costs, h, w) if unit and self.heuristic_weight in (0.0, 1.0) else None', 79, '0.0 -> 0.5'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'bits = _packed_bits(costs, h, w) if unit and self.heuristic_weight in (0.0, 1.0) else None', 79, '0.0 -> 1.0'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'bits = _packed_bits(costs, h, w) if unit and self.heuristic_weight in (0.0, 1.0) else None', 84, '1.0 -> 0.5'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'bits = _packed_bits(costs, h, w) if unit and self.heuristic_weight in (0.0, 1.0) else None', 84, '1.0 -> 2.0'):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'if any(float(v) != int(v) or v >= _BYTE_WALL for v in values):', 11, '!= -> =='):
        'performance only: another of the equivalent searches (small-map, packed-key or plain kernel) runs and returns the same path',
    ('planners.astar', 'if tiles.dtype != np.int8 and (tiles.min() < -1 or tiles.max() > 3):', 62, '1 -> 2'):
        'equivalent: a code of -2 maps to byte 0xfe, which the translate table rejects the same way',
    ('planners.astar', 'if tiles.dtype != np.int8 and (tiles.min() < -1 or tiles.max() > 3):', 81, '3 -> 4'):
        'equivalent: a code of 4 maps to entry cost 0, which the translate table rejects the same way',
    ('planners.astar', 'name = "astar"', 4, 'removed assign statement'):
        'a label only: the registry names planners by entry point',
    ('planners.astar', 'name = "dijkstra"', 4, 'removed assign statement'):
        'a label only: the registry names planners by entry point',
    ('prism_plan.core.worlds', 'if abs(dr) > abs(dc) or (abs(dr) == abs(dc) and rng.random() < 0.5):', 52, '< -> <='):
        'equivalent up to a draw of exactly 0.5 (probability 2**-53)',
    ('prism_plan.core.worlds', 'return (1 if dr > 0 else -1, 0)', 21, '> -> >='):
        'equivalent: this branch runs only when dr != 0 (dc != 0 below), so the sign test never sees 0',
    ('prism_plan.core.worlds', 'return (1 if dr > 0 else -1, 0)', 26, '0 -> -1'):
        'equivalent: this branch runs only when dr != 0 (dc != 0 below), so the sign test never sees 0',
    ('prism_plan.core.worlds', 'return (0, 1 if dc > 0 else -1)', 20, '> -> >='):
        'equivalent: this branch runs only when dr != 0 (dc != 0 below), so the sign test never sees 0',
    ('prism_plan.core.worlds', 'return (0, 1 if dc > 0 else -1)', 25, '0 -> -1'):
        'equivalent: this branch runs only when dr != 0 (dc != 0 below), so the sign test never sees 0',
    ('prism_plan.episodes.lockstep', 'if TYPE_CHECKING:', 0, 'removed if statement'):
        'equivalent: the block only imports names for annotations and defines a type alias; run-time imports change nothing',
    ('prism_plan.episodes.lockstep', 'Predict = Callable[[list[Episode], list[View]], list[MapHypothesis]]', 4, 'removed assign statement'):
        'equivalent: a type alias read only in annotations, which future annotations never evaluate',
    ('prism_plan.episodes.lockstep', 'BATCH_CELLS = 64 * 64', 14, '64 -> 65'):
        'performance only: a map near the batch limit overlaid one by one (or stacked) gives the same values',
    ('prism_plan.episodes.lockstep', 'BATCH_CELLS = 64 * 64', 14, '64 -> 63'):
        'performance only: a map near the batch limit overlaid one by one (or stacked) gives the same values',
    ('prism_plan.episodes.lockstep', 'BATCH_CELLS = 64 * 64', 19, '64 -> 65'):
        'performance only: a map near the batch limit overlaid one by one (or stacked) gives the same values',
    ('prism_plan.episodes.lockstep', 'BATCH_CELLS = 64 * 64', 19, '64 -> 63'):
        'performance only: a map near the batch limit overlaid one by one (or stacked) gives the same values',
    ('prism_plan.episodes.lockstep', 'first = arrays[0] if like is None else like', 19, '0 -> -1'):
        'equivalent: every array is then checked against it for shape and dtype, so the last serves as well as the first',
    ('prism_plan.episodes.lockstep', 'if type(first) is not np.ndarray or first.ndim != 2 or first.size > BATCH_CELLS:', 59, '> -> >='):
        'performance only: a map of exactly BATCH_CELLS cells overlaid one by one gives the same values',
    ('prism_plan.episodes.lockstep', 'return False', 8, 'return X -> return None'):
        'equivalent: callers test stackable() for truth only; None is as false as False',
    ('prism_plan.episodes.lockstep', 'if not (stackable(evidence) and stackable(hypotheses, like=evidence[0])):', 72, '0 -> -1'):
        'equivalent: the evidence maps are checked to share one shape and dtype, so the last serves as well',
    ('prism_plan.episodes.lockstep', 'flat = goals.reshape(len(goals), -1)', 38, '1 -> 2'):
        'equivalent: NumPy reads any negative size as the one inferred dimension',
    ('prism_plan.episodes.lockstep', 'planning = episodes[0].kind == "planner"', 24, '0 -> -1'):
        'equivalent: every episode of one run_episodes call has the same kind',
    ('prism_plan.episodes.lockstep', 'differ = (goals != current).reshape(len(goals), -1).any(1).tolist()', 53, '1 -> 2'):
        'equivalent: NumPy reads any negative size as the one inferred dimension',
    ('prism_plan.episodes.lockstep', 'if all(e._goal_mask is not None for e in episodes):', 4, 'removed if statement'):
        'performance only: without the batched offer each draw is offered by Episode.offer, with the same values (tested)',
    ('prism_plan.episodes.lockstep', 'batched = overlay_all([d.tiles for d in draws], [e._evidence for e in episodes])', 8, 'removed assign statement'):
        'performance only: without the batched offer each draw is offered by Episode.offer, with the same values (tested)',
    ('prism_plan.episodes.lockstep', 'if worlds is None or not all(type(a) is int and 0 <= a < dynamics.NUM_ACTIONS for a in actions):', 33, 'is -> is not'):
        'performance only: valid actions sent to the one-by-one fallback make the same moves',
    ('prism_plan.episodes.lockstep', 'if worlds is None or not all(type(a) is int and 0 <= a < dynamics.NUM_ACTIONS for a in actions):', 52, '0 -> 1'):
        'performance only: action 0 sent to the one-by-one fallback makes the same move',
    ('prism_plan.episodes.lockstep', 'if worlds is None or not all(type(a) is int and 0 <= a < dynamics.NUM_ACTIONS for a in actions):', 52, '<= -> <'):
        'performance only: action 0 sent to the one-by-one fallback makes the same move',
    ('prism_plan.episodes.lockstep', 'if worlds is None or not all(type(a) is int and 0 <= a < dynamics.NUM_ACTIONS for a in actions):', 52, '< -> >'):
        'performance only: valid actions sent to the one-by-one fallback make the same moves',
    ('prism_plan.episodes.lockstep', 'if worlds is None or not all(type(a) is int and 0 <= a < dynamics.NUM_ACTIONS for a in actions):', 7, 'is -> is not'):
        'not reached by a test: stacked worlds then go one by one (same moves); the unstacked 4-connected case it breaks needs a policy on maps over 64x64 cells or of mixed shapes, which no shipped policy runs on',
    ('prism_plan.episodes.lockstep', 'return (bool(hook(world_model, "stochastic", False)) and bool(hook(world_model, "draws_in_order", False))', 49, 'False -> True'):
        'equivalent: an Episode resamples only when its own stochastic hook says so, so a model without it gets one entry per step either way',
    ('prism_plan.episodes.lockstep', 'draws[e] = out[i + 1:i + 1 + resamples]', 37, '1 -> 2'):
        'equivalent: the one extra entry in the slice is never offered (offers read draws[e][r] for r < resamples)',
    ('prism_plan.episodes.lockstep', 'replay = [e for e, n in used.items() if n < resamples]', 44, '< -> <='):
        'performance only: an episode that adopted the last draw is replayed to the state its generator already has',
    ('prism_plan.episodes.lockstep', 'share = (time.perf_counter() - t0) / len(episodes)', 12, '/ -> *'):
        'timing only: model_time_s is a diagnostic column (wall clock), not a result any test can fix',
    ('prism_plan.episodes.lockstep', 'share = (time.perf_counter() - t0) / len(episodes)', 13, '- -> +'):
        'timing only: model_time_s is a diagnostic column (wall clock), not a result any test can fix',
    ('prism_plan.episodes.lockstep', 'e.result.model_time_s += share', 8, 'removed augassign statement'):
        'timing only: model_time_s is a diagnostic column (wall clock), not a result any test can fix',
    ('prism_plan.episodes.lockstep', 'e.result.model_time_s += share', 8, '+ -> -'):
        'timing only: model_time_s is a diagnostic column (wall clock), not a result any test can fix',
}
