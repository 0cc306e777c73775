"""Checks for plug-in authors, as Gymnasium has ``check_env``.

Call them in your plug-in's own tests::

    from prism_plan.testing import check_no_peeking, check_planner
    check_planner(MyPlanner)
    check_no_peeking(MyPlanner)

Each builds the plug-in as the harness does (``from_context`` with a
:class:`~prism_plan.interfaces.PluginContext`, or no arguments), runs it on a
few small cases (:mod:`prism_plan.contract_cases`) and raises
:class:`~prism_plan.contract_rules.ContractError` naming the first rule it
breaks (:data:`~prism_plan.contract_rules.RULES`), with the map, start and goal
that broke it.  ``config`` is the configuration to build with (default: the
``smoke`` profile); give the plug-in's own section small budgets there to keep a
check fast.  Every declared capability is tried: each connectivity in
``connectivities``, ``accepts_changes``, ``predict_batch``/``act_batch``,
``draws_in_order``, ``hypothesis_follows_evidence`` and the sizes
``supports_size`` accepts (without the hook a plug-in claims every size).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from prism_plan.config import Config
from prism_plan.contract_cases import (
    Case,
    known_cases,
    render,
    same_view,
    walk_views,
    writable_copy,
)
from prism_plan.contract_rules import (
    RULES,
    SEED,
    ContractError,
    build,
    check_config,
    check_pickle,
    equal,
    plugin_name,
    sizes,
    with_world,
)
from prism_plan.interfaces import MapHypothesis, View, hook
from prism_plan.memory import overlay, overlay_belief
from prism_plan.navigation import _per_episode as per_episode
from prism_plan.no_peeking import check_no_peeking
from prism_plan.paths import InvalidPathError, Path, validate_path
from prism_plan.tiles import GOAL, NUM_CHANNELS, WALL

__all__ = ["RULES", "ContractError", "check_no_peeking", "check_planner", "check_policy", "check_world_model"]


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
            first = answers(planner)
            deterministic = bool(hook(cls, "deterministic"))
            second = answers(build(cls, cfg, who))
            if deterministic and second != first:
                raise ContractError(who, "same-seed", f"two instances seeded {SEED} answered differently{where}",
                                    _first_difference(cases, first, second))
            check_pickle(who, cls, planner, answers, first if deterministic else None)
            if flags[1]:
                _check_changes(who, cls, cfg, cases[len(cases) // 2], conn)


def _first_difference(cases: Sequence[Any], a: list, b: list) -> str:
    for case, x, y in zip(cases, a, b):
        if not equal(x, y):
            shown = render(case.tiles, case.start, case.goal) if isinstance(case, Case) else str(case)
            return f"{getattr(case, 'label', '')}\n{shown}\n  {x}\n  vs {y}"
    return ""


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


# -- world models -------------------------------------------------------------------------------------

def _views(cfg: Config, size: int) -> list[tuple[Case, list[View]]]:
    cases = [c for c in known_cases(size, cfg.world, episodes=1) if c.tiles.shape == (size, size)]
    return [(c, walk_views(c, cfg.sensors, cfg.world.connectivity)) for c in cases]


def _check_hypothesis(who: str, hyp: Any, view: View, example: str) -> None:
    def broken(detail: str) -> ContractError:
        return ContractError(who, "hypothesis", detail, example)
    if not isinstance(hyp, MapHypothesis):
        raise broken(f"predict returned a {type(hyp).__name__}")
    tiles = np.asarray(hyp.tiles)
    if tiles.shape != view.shape or not np.isin(tiles, (-1, 0, 1, 2, 3)).all():
        raise broken(f"tiles of shape {tiles.shape} with codes {sorted(set(np.unique(tiles).tolist()))}")
    if hyp.probs is not None:
        probs = np.asarray(hyp.probs)
        if probs.shape != (NUM_CHANNELS, *view.shape) or not np.isfinite(probs).all() \
                or probs.min() < -1e-6 or probs.max() > 1 + 1e-6:
            raise broken(f"probs of shape {probs.shape}, range [{probs.min():.3g}, {probs.max():.3g}]")
    if hyp.samples is not None:
        s = np.asarray(hyp.samples)
        if s.ndim != 3 or s.shape[1:] != view.shape or not np.isin(s, (0, 1, 2, 3)).all() \
                or not ((s == GOAL).reshape(len(s), -1).sum(1) == 1).all():
            raise broken(f"samples of shape {s.shape} (each must be a known map with one goal cell)")


def _output(hyp: MapHypothesis) -> list:
    return [np.asarray(hyp.tiles), None if hyp.probs is None else np.asarray(hyp.probs),
            None if hyp.samples is None else np.asarray(hyp.samples)]


def check_world_model(cls: Any, *, config: Config | None = None, name: str | None = None) -> None:
    """Run the world-model contract on ``cls``; raise :class:`ContractError`."""
    who = f"world model {name or plugin_name(cls)!r}"
    base = check_config(config)
    for size in sizes(cls, base, who):
        cfg = with_world(base, size=size)
        model = build(cls, cfg, who)
        walks = _views(cfg, size)

        def run(model: Any, walks: list = walks) -> list:
            out = []
            for _case, views in walks:
                m, rng = per_episode(model, SEED), np.random.default_rng(SEED)
                out += [_output(m.predict(v, rng)) for v in views]
            return out

        for case, views in walks:
            m, rng = per_episode(model, SEED), np.random.default_rng(SEED)
            previous = None
            for view in views:
                example = f"{case.label}, step {view.step} at {view.position}\n{render(view.memory)}"
                copy = writable_copy(view)
                try:
                    m.predict(view, np.random.default_rng(0))
                    hyp = m.predict(copy, rng)
                except Exception as exc:
                    rule = "inputs-unmodified" if "read-only" in str(exc) else "hypothesis"
                    raise ContractError(who, rule, f"predict raised {type(exc).__name__}: {exc}", example) from exc
                if not same_view(copy, view):
                    raise ContractError(who, "inputs-unmodified", "predict wrote into the view", example)
                _check_hypothesis(who, hyp, view, example)
                if hook(model, "hypothesis_follows_evidence") and previous is not None:
                    _check_follows(who, model, previous, (view, hyp), example)
                previous = (view, hyp)
        first = run(model)
        if not equal(run(build(cls, cfg, who)), first):
            raise ContractError(who, "same-seed", f"two instances with generators seeded {SEED} predicted "
                                f"differently ({size}x{size})")
        check_pickle(who, cls, model, run, first)
        if hook(model, "predict_batch") is not None:
            _check_predict_batch(who, model, [v for _c, views in walks for v in views])


def _check_follows(who: str, model: Any, previous: tuple, current: tuple, example: str) -> None:
    key = "observation" if hook(model, "overlay_source") == "observation" else "memory"
    (v0, h0), (v1, h1) = previous, current
    moved = np.asarray(h0.tiles) != np.asarray(h1.tiles)
    evidence = np.asarray(getattr(v0, key)) != np.asarray(getattr(v1, key))
    if (moved & ~evidence).any():
        cells = [tuple(map(int, c)) for c in np.argwhere(moved & ~evidence)[:5]]
        raise ContractError(who, "follows-evidence", f"its tiles changed at {cells} where the {key} did not",
                            example)


def _check_predict_batch(who: str, model: Any, views: list[View]) -> None:
    seeds = list(range(len(views)))
    one = [np.random.default_rng(s) for s in seeds]
    alone = [_output(model.predict(v, g)) for v, g in zip(views, one)]
    many = [np.random.default_rng(s) for s in seeds]
    batched = [_output(h) for h in model.predict_batch(list(views), many)]
    if not equal(batched, alone):
        raise ContractError(who, "batch", "predict_batch entries differ from predict",
                            _first_difference(views, batched, alone))
    if any(a.bit_generator.state != b.bit_generator.state for a, b in zip(one, many)):
        raise ContractError(who, "batch", "predict_batch left the generators elsewhere than predict does")
    if not (hook(model, "stochastic") and hook(model, "draws_in_order")):
        return
    g_alone, g_batch = np.random.default_rng(11), np.random.default_rng(11)
    k = 3
    alone = [_output(model.predict(views[0], g_alone)) for _ in range(k)]
    batched = [_output(h) for h in model.predict_batch([views[0]] * k, [g_batch] * k)]
    if not equal(batched, alone) or g_alone.bit_generator.state != g_batch.bit_generator.state:
        raise ContractError(who, "draws-in-order", f"one generator given {k} times in a batch did not draw as "
                            f"{k} predict calls")


# -- policies ------------------------------------------------------------------------------------------

def check_policy(cls: Any, *, config: Config | None = None, name: str | None = None) -> None:
    """Run the policy contract on ``cls`` (with the world model it names, from the registry)."""
    from prism_plan import registry

    who = f"policy {name or plugin_name(cls)!r}"
    base = check_config(config)
    wm_name = hook(cls, "world_model")
    try:
        wm_cls = registry.load("worldmodel", wm_name)
    except registry.PluginError as exc:
        raise ContractError(who, "world-model", str(exc)) from exc
    for conn in tuple(int(c) for c in hook(cls, "connectivities")):
        for size in sizes(cls, base, who):
            cfg = with_world(base, connectivity=conn, size=size)
            wm = build(wm_cls, cfg, who + f" (its world model {wm_name!r})", hook(cls, "world_model_estimate") or 0)
            policy = build(cls, cfg, who)
            states = []
            for _case, views in _views(cfg, size):
                rng = np.random.default_rng(SEED)
                states += [(overlay(wm.predict(v, rng).tiles, v.memory), v) for v in views]
            _check_acts(who, cls, cfg, policy, states, conn)


def _check_acts(who: str, cls: Any, cfg: Config, policy: Any, states: list, conn: int) -> None:
    moves = 4 if conn == 4 else 8

    def run(policy: Any) -> list[int]:
        p = per_episode(policy, SEED)
        return [int(p.act(np.array(h, copy=True), v)) for h, v in states]

    p = per_episode(policy, SEED)
    for hyp, view in states:
        example = f"step {view.step} at {view.position}\n{render(hyp)}"
        h, v = np.array(hyp, copy=True), writable_copy(view)
        try:
            action = p.act(h, v)
        except Exception as exc:
            raise ContractError(who, "action", f"act raised {type(exc).__name__}: {exc}", example) from exc
        if not np.array_equal(h, hyp) or not same_view(v, view):
            raise ContractError(who, "inputs-unmodified", "act wrote into its inputs", example)
        if isinstance(action, bool) or not isinstance(action, (int, np.integer)) or not 0 <= action < moves:
            raise ContractError(who, "action", f"act returned {action!r}", example)
    first = run(policy)
    if run(build(cls, cfg, who)) != first:
        raise ContractError(who, "same-seed", f"two instances seeded {SEED} acted differently")
    check_pickle(who, cls, policy, run, first)
    act_batch = hook(policy, "act_batch")
    if act_batch is not None:
        batched = [int(a) for a in act_batch([np.array(h, copy=True) for h, _ in states], [v for _, v in states])]
        if batched != first:
            raise ContractError(who, "batch", "act_batch entries differ from act",
                                _first_difference([render(h) for h, _ in states], batched, first))
