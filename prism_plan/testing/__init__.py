"""Checks for plug-in authors, as Gymnasium has ``check_env``.

Call them in your plug-in's own tests::

    from prism_plan.testing import check_no_peeking, check_planner
    check_planner(MyPlanner)
    check_no_peeking(MyPlanner)

Each builds the plug-in as the harness does (``from_context`` with a
:class:`~prism_plan.contracts.interfaces.PluginContext`, or no arguments), runs it on a
few small cases (:mod:`prism_plan.testing.cases`) and raises
:class:`~prism_plan.testing.rules.ContractError` naming the first rule it
breaks (:data:`~prism_plan.testing.rules.RULES`), with the map, start and goal
that broke it.  ``config`` is the configuration to build with (default: the
``smoke`` profile); give the plug-in's own section small budgets there to keep a
check fast.  Every declared capability is tried: each connectivity in
``connectivities``, ``accepts_changes``, ``predict_batch``/``act_batch``,
``draws_in_order``, ``hypothesis_follows_evidence`` and the sizes
``supports_size`` accepts (without the hook a plug-in claims every size).  A
plug-in that declares ``deterministic = False`` (its answers depend on wall-clock
time or threads, as OMPL's anytime planners' do) is spared the same-seed rule and
compared against replays of itself instead.

The checks build plug-ins through :class:`~prism_plan.contracts.interfaces.PluginContext`,
so they see the configuration with ``protocol.seed`` hidden, as in a run.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from prism_plan.runs.config import Config
from prism_plan.testing.cases import (
    Case,
    known_cases,
    render,
)
from prism_plan.testing.rules import (
    RULES,
    SEED,
    ContractError,
    build,
    check_config,
    check_pickle,
    first_difference,
    plugin_name,
    sizes,
    with_world,
)
from prism_plan.contracts.interfaces import MapHypothesis, hook
from prism_plan.core.memory import overlay_belief
from prism_plan.testing.model_checks import check_policy, check_world_model
from prism_plan.episodes.navigation import _per_episode as per_episode
from prism_plan.testing.no_peeking import check_no_peeking
from prism_plan.testing.sources import check_world_source
from prism_plan.core.paths import InvalidPathError, Path, validate_path
from prism_plan.core.tiles import GOAL, NUM_CHANNELS, WALL

__all__ = ["RULES", "ContractError", "check_no_peeking", "check_planner", "check_policy", "check_world_model",
           "check_world_source"]


def _cells(answer: Any) -> list | None:
    if answer is None:
        return None
    raw = answer.cells if isinstance(answer, Path) else answer
    return [tuple(map(int, c)) for c in raw]


def _belief(tiles: np.ndarray) -> MapHypothesis:
    """A belief that is certain of a known map (what the harness hands a belief planner there)."""
    probs = np.full((NUM_CHANNELS, *tiles.shape), 1.0 / NUM_CHANNELS)
    return overlay_belief(MapHypothesis(tiles=tiles, probs=probs, samples=np.repeat(tiles[None], 4, axis=0)),
                          tiles, tiles)


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a, copy=True)
    out.flags.writeable = False
    return out


def _plan(planner: Any, tiles: np.ndarray, case: Case, costs: Any, flags: tuple[bool, bool],
          changed: Any = None) -> Any:
    belief, changes = flags
    kwargs: dict[str, Any] = {}
    if belief:
        kwargs["belief"] = _belief(np.asarray(tiles))
    if changes:
        kwargs["changed"] = changed
    return planner.plan(tiles, case.start, case.goal, costs, **kwargs)


def check_planner(cls: Any, *, config: Config | None = None, name: str | None = None) -> None:
    """Run the planner contract on ``cls`` (an entry-point class or factory); raise :class:`ContractError`."""
    who = f"planner {name or plugin_name(cls)!r}"
    base = check_config(config)
    flags = (bool(hook(cls, "uses_belief")), bool(hook(cls, "accepts_changes")))
    deterministic = bool(hook(cls, "deterministic"))
    for conn in tuple(int(c) for c in hook(cls, "connectivities")):
        for size in sizes(cls, base, who):
            cfg = with_world(base, connectivity=conn, size=size)
            cases = known_cases(size, cfg.world)
            where = f" ({conn}-connected)"

            def answers(planner: Any, cases: Sequence[Case] = cases, cfg: Config = cfg) -> list:
                p = per_episode(planner, SEED)
                return [_cells(_plan(p, _frozen(c.tiles), c, cfg.costs, flags)) for c in cases]

            planner = build(cls, cfg, who)
            p = per_episode(planner, SEED)
            for case in cases:
                example = f"{case.label}{where}\n{render(case.tiles, case.start, case.goal)}"
                tiles = np.array(case.tiles, copy=True)
                try:
                    _plan(p, _frozen(tiles), case, cfg.costs, flags)
                    answer = _plan(p, tiles, case, cfg.costs, flags)
                except Exception as exc:
                    rule = "inputs-unmodified" if "read-only" in str(exc) else "valid-path"
                    raise ContractError(who, rule, f"plan raised {type(exc).__name__}: {exc}", example) from exc
                if not np.array_equal(tiles, case.tiles):
                    raise ContractError(who, "inputs-unmodified", "plan wrote into tiles", example)
                for retry in range(0 if deterministic else 3):  # a chance miss of a time-bound planner
                    if answer is not None or not case.reachable:
                        break
                    answer = _plan(per_episode(planner, SEED + 1 + retry), _frozen(tiles), case, cfg.costs, flags)
                if not case.reachable:
                    if answer is not None:
                        raise ContractError(who, "no-path", f"it returned {_cells(answer)}", example)
                    continue
                if answer is None:
                    raise ContractError(who, "valid-path", "it returned None", example)
                try:
                    validate_path(answer, case.tiles, case.start, case.goal, cfg.costs, conn)
                except InvalidPathError as exc:
                    raise ContractError(who, "valid-path", f"{exc}: {_cells(answer)}", example) from exc
            first = answers(planner) if deterministic else None  # not repeatable: nothing to compare
            if first is not None:
                second = answers(build(cls, cfg, who))
                if second != first:
                    raise ContractError(who, "same-seed", f"two instances seeded {SEED} answered differently"
                                        f"{where}", first_difference(cases, first, second))
            check_pickle(who, cls, planner, answers, first)
            if flags[1]:
                _check_changes(who, cls, cfg, cases[len(cases) // 2], conn)


def _check_changes(who: str, cls: Any, cfg: Config, case: Case, conn: int, calls: int = 10) -> None:
    """An episode of calls on a changing map: hinted answers equal answers given ``changed=None``."""
    rng = np.random.default_rng(3)
    hinted, plain = per_episode(build(cls, cfg, who), SEED), per_episode(build(cls, cfg, who), SEED)
    tiles, pos = np.array(case.tiles, copy=True), case.start
    h, w = tiles.shape
    for i in range(calls):
        hint = None
        if i:
            r0, c0 = int(rng.integers(h)), int(rng.integers(w))
            hint = (r0, min(r0 + 3, h), c0, min(c0 + 3, w)) if i % 4 else (0, 0, 0, 0)
            block = tiles[hint[0]:hint[1], hint[2]:hint[3]]
            flip = (rng.random(block.shape) < 0.5) & (block != GOAL)
            block[flip] = np.where(block[flip] == WALL, 0, WALL)
            if tiles[tuple(pos)] == WALL:
                tiles[tuple(pos)] = 0
        step = Case(_frozen(tiles), pos, case.goal, True, case.label)
        a = _cells(_plan(hinted, step.tiles, step, cfg.costs, (False, True), changed=hint))
        b = _cells(_plan(plain, step.tiles, step, cfg.costs, (False, True), changed=None))
        if a != b:
            raise ContractError(who, "accepts-changes", f"call {i + 1} with changed={hint}: {a} vs {b} "
                                f"({conn}-connected)", render(tiles, pos, case.goal))
        if a and len(a) > 1:
            pos = a[1]
