"""The world-model and policy checks of :mod:`prism_plan.testing` (the same rules, other calls).

A world model is given the views of a short walk along a shortest path on
generated worlds (read-only arrays, as the episode loop hands them over); a
policy gets the overlaid hypotheses of the world model it names, from the
registry, on the same views.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from prism_plan.runs.config import Config
from prism_plan.testing.cases import (
    Case,
    known_cases,
    render,
    same_view,
    walk_views,
    writable_copy,
)
from prism_plan.testing.rules import (
    SEED,
    ContractError,
    build,
    check_config,
    check_pickle,
    equal,
    first_difference,
    plugin_name,
    sizes,
    with_world,
)
from prism_plan.contracts.interfaces import MapHypothesis, View, hook
from prism_plan.core.memory import overlay
from prism_plan.episodes.navigation import _per_episode as per_episode
from prism_plan.core.tiles import GOAL, NUM_CHANNELS

__all__ = ["check_policy", "check_world_model"]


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
        first = run(model) if hook(cls, "deterministic") else None
        if first is not None and not equal(run(build(cls, cfg, who)), first):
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
                            first_difference(views, batched, alone))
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
    from prism_plan.contracts import registry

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
    deterministic = bool(hook(cls, "deterministic"))
    if deterministic and run(build(cls, cfg, who)) != first:
        raise ContractError(who, "same-seed", f"two instances seeded {SEED} acted differently")
    check_pickle(who, cls, policy, run, first if deterministic else None)
    act_batch = hook(policy, "act_batch")
    if act_batch is not None:
        batched = [int(a) for a in act_batch([np.array(h, copy=True) for h, _ in states], [v for _, v in states])]
        if deterministic and batched != first:
            raise ContractError(who, "batch", "act_batch entries differ from act",
                                first_difference([render(h) for h, _ in states], batched, first))
