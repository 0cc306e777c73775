"""The comparison harness: conditions, units of work, and running them into the store.

A unit of work is a pure function of (condition, estimate, level, episode
indices, resolved configuration) -> episode rows; writing the rows is the
caller's job.  The executor is a detail (:mod:`prism_plan.runs.executors`: in-process,
a pool of processes, or Ray), and the same seeds give the same rows on each.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import metadata
from typing import Any

from prism_plan.contracts import registry
from prism_plan.errors import PluginRaised
from prism_plan.runs.config import Config, section_dict
from prism_plan.runs import executors
from prism_plan.contracts.interfaces import PluginContext, build_plugin, hook
from prism_plan.runs import worlds as world_source
from prism_plan.core.connectivity import travelled
from prism_plan.episodes.navigation import PluginFailure, run_episode, run_episodes
from prism_plan.core.seeds import agent_seed, world_seed
from prism_plan.runs.store import EpisodeRecord, ResultsStore


@dataclass(frozen=True)
class Condition:
    """One compared method: a world model with a planner, or a learned policy."""

    id: str
    world_model: str
    decision: str
    kind: str  # "planner" | "policy"
    #: A fixed world-model estimate (DQN+GAN holds GAN checkpoint 1); None = follow the estimate.
    world_model_estimate: int | None = None


def planner_condition(world_model: str, planner: str) -> Condition:
    return Condition(f"{world_model}+{planner}", world_model, planner, "planner")


def policy_condition(policy: str) -> Condition:
    cls = registry.load("policy", policy)
    return Condition(policy, hook(cls, "world_model"), policy, "policy", hook(cls, "world_model_estimate"))


def build_conditions(world_models: Sequence[str], planners: Sequence[str],
                     policies: Sequence[str]) -> list[Condition]:
    """Every world model x planner pairing, then the policies; names are checked."""
    for name in world_models:
        registry.resolve("worldmodel", name)
    for name in planners:
        registry.resolve("planner", name)
    for name in policies:
        registry.resolve("policy", name)
    out = [planner_condition(w, p) for w in world_models for p in planners]
    out += [policy_condition(p) for p in policies]
    for c in out:
        registry.resolve("worldmodel", c.world_model)
    return out


@dataclass(frozen=True)
class WorkUnit:
    condition: Condition
    estimate: int
    randomness: float
    episodes: tuple[int, ...]


class UnitFailure(PluginRaised):
    """A plug-in raised while a unit ran: names the plug-in, the condition and the episode batch."""


# Plug-ins built in this process, by (kind, name, estimate, configuration); learned models load once.
_BUILT: dict[tuple[str, str, int, str], Any] = {}


def _config_key(config: Config) -> str:
    # The whole configuration: a plug-in may read any section (OMPL reads [ompl] and [navigation]).
    return json.dumps({n: section_dict(config.section(n)) for n in config.section_names()}, sort_keys=True)


def build(kind: str, name: str, config: Config, estimate: int) -> Any:
    key = (kind, name, estimate, _config_key(config))
    if key not in _BUILT:
        _BUILT[key] = build_plugin(registry.load(kind, name), PluginContext(config, estimate))
    return _BUILT[key]


def condition_parts(condition: Condition, config: Config, estimate: int) -> tuple[Any, Any]:
    wm_estimate = estimate if condition.world_model_estimate is None else condition.world_model_estimate
    world_model = build("worldmodel", condition.world_model, config, wm_estimate)
    decision = build(condition.kind, condition.decision, config, estimate)
    return world_model, decision


def code_provenance(kind: str, name: str) -> dict[str, Any]:
    """A plug-in's code: its distribution, version, module and the SHA-256 of the module's source."""
    info = registry.resolve(kind, name)
    module_name = info.target.split(":", 1)[0]
    detail: dict[str, Any] = {"distribution": info.distribution, "module": module_name}
    try:
        detail["version"] = metadata.version(info.distribution)
    except (metadata.PackageNotFoundError, ValueError):
        detail["version"] = None
    module = sys.modules.get(module_name) or importlib.import_module(module_name)
    source = getattr(module, "__file__", None)
    if source and os.path.isfile(source):
        with open(source, "rb") as fh:
            detail["source_sha256"] = hashlib.sha256(fh.read()).hexdigest()
    return detail


def provenance(condition: Condition, config: Config, estimate: int) -> dict[str, Any]:
    """What one condition estimate is built from: each plug-in's ``provenance`` and code.

    ``world_model``/``decision`` hold the plug-ins' own records (checkpoint
    hashes, epochs); ``code`` their distributions, versions and module source
    hashes, so that editing a plug-in's code makes its stored episodes stale.
    """
    world_model, decision = condition_parts(condition, config, estimate)
    return {"world_model": dict(hook(world_model, "provenance") or {}),
            "decision": dict(hook(decision, "provenance") or {}),
            "code": {"world_model": code_provenance("worldmodel", condition.world_model),
                     "decision": code_provenance(condition.kind, condition.decision)}}


def fingerprint(detail: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(detail, sort_keys=True).encode()).hexdigest()


@dataclass(frozen=True)
class Stale:
    """A condition estimate whose stored episodes came from other checkpoints or plug-in code than now."""

    condition: str
    estimate: int
    episodes: int
    current: dict[str, Any]

    def describe(self) -> str:
        return f"{self.condition} estimate {self.estimate} ({self.episodes} episodes)"


def check_provenance(store: ResultsStore, conditions: Sequence[Condition], config: Config) -> list[Stale]:
    """Record provenance for new condition estimates; return those whose stored episodes are stale.

    A condition estimate is stale when its episodes were made from other
    checkpoints or plug-in code (a different fingerprint), or were stored
    without a record.
    """
    stale = []
    for condition in conditions:
        for estimate in range(config.protocol.estimates):
            current = provenance(condition, config, estimate)
            stored = store.provenance(condition.id, estimate)
            count = store.count_estimate(condition.id, estimate)
            if stored is not None and stored[0] == fingerprint(current):
                continue
            if count:
                stale.append(Stale(condition.id, estimate, count, current))
            else:
                store.set_provenance(condition.id, estimate, fingerprint(current), current)
    return stale


def discard_stale(store: ResultsStore, stale: Sequence[Stale]) -> int:
    """Delete stale episodes so they rerun; the current provenance is recorded in their place."""
    removed = 0
    for item in stale:
        removed += store.discard(item.condition, item.estimate)
        store.set_provenance(item.condition, item.estimate, fingerprint(item.current), item.current)
    return removed


def lockstep_safe(decision: Any) -> bool:
    """Whether a decision module's episodes may be interleaved.

    A shared instance with a ``seed`` hook and no ``for_episode`` keeps episode
    state in itself (OMPL's planners kept across queries, ``fresh_planner = false``): its
    episodes run one at a time.
    """
    return hook(decision, "for_episode") is not None or hook(decision, "seed") is None


def run_unit(unit: WorkUnit, config: Config) -> list[dict[str, Any]]:
    """Run a unit of work and return its episode rows (pure: writes nothing).

    The ``lockstep`` engine runs the unit's episodes together (batched world
    model and policy calls); ``sequential`` runs them one after another.
    """
    world_model, decision = condition_parts(unit.condition, config, unit.estimate)
    base = config.protocol.seed
    source = world_source.world_source(config)
    worlds, seeds = [], []
    for episode in unit.episodes:
        worlds.append(source.world(unit.randomness, episode))
        seeds.append(agent_seed(base, unit.condition.id, unit.estimate, unit.randomness, episode))
    lockstep = config.harness.engine == "lockstep"
    batches = ([list(range(len(worlds)))] if lockstep and lockstep_safe(decision)
               else [[i] for i in range(len(worlds))])
    results: list[Any] = [None] * len(worlds)
    times: list[float] = [0.0] * len(worlds)
    for batch in batches:
        t0 = time.perf_counter()
        try:
            out = run_episodes([worlds[i] for i in batch], world_model, decision, [seeds[i] for i in batch],
                               kind=unit.condition.kind, batch=lockstep, navigation=config.navigation,
                               sensors=config.sensors, costs=config.costs,
                               connectivity=config.world.connectivity)
        except PluginFailure as exc:
            episodes = [unit.episodes[i] for i in batch]
            where = f"episode {episodes[0]}" if len(episodes) == 1 else f"episodes {episodes[0]}-{episodes[-1]}"
            registered = unit.condition.world_model if exc.role == "world model" else unit.condition.decision
            raise UnitFailure(f"{exc.named(registered)} in condition {unit.condition.id} (estimate {unit.estimate}, "
                              f"randomness {unit.randomness}, {where})") from exc.original
        elapsed = (time.perf_counter() - t0) / len(batch)
        for i, result in zip(batch, out):
            results[i], times[i] = result, elapsed
    return [episode_row(unit, episode, seed, result, wall, config)
            for episode, seed, result, wall in zip(unit.episodes, seeds, results, times)]


def episode_row(unit: WorkUnit, episode: int, aseed: int, result: Any, wall_time_s: float,
                config: Config) -> dict[str, Any]:
    """The database row of one episode (an :class:`~prism_plan.runs.store.EpisodeRecord` as a dict)."""
    cap = result.max_steps or config.navigation.max_steps  # a MovingAI scenario's own cap
    return EpisodeRecord(
        condition=unit.condition.id, estimate=unit.estimate, randomness=float(unit.randomness), episode=episode,
        world_seed=world_seed(config.protocol.seed, unit.randomness, episode), agent_seed=aseed,
        success=result.success, steps=result.steps, steps_all=result.steps_all(cap),
        shortest=result.shortest, excess=result.excess,
        planned_steps=result.planned_steps, fallback_steps=result.fallback_steps,
        policy_steps=result.policy_steps, planner_calls=result.planner_calls,
        planner_failures=result.planner_failures, failure_reasons=result.failure_reasons,
        resamples_adopted=result.resamples_adopted, bumps=result.bumps,
        terminated=result.terminated, plan_time_s=result.plan_time_s,
        model_time_s=result.model_time_s, wall_time_s=wall_time_s,
        path=[list(p) for p in result.path], path_length=travelled(result.path)).as_row()


def replay(config: Config, condition: Condition, estimate: int, randomness: float,
           episode: int) -> tuple[Any, Any]:
    """Re-run one stored episode from its seeds, keeping the final memory and hypothesis.

    Returns ``(world, EpisodeResult)``; used by reports to draw episodes.
    """
    from dataclasses import replace

    world_model, decision = condition_parts(condition, config, estimate)
    base = config.protocol.seed
    world = world_source.world_source(config).world(randomness, episode)
    result = run_episode(world, world_model, decision,
                         agent_seed(base, condition.id, estimate, randomness, episode),
                         kind=condition.kind, navigation=replace(config.navigation, record_maps=True),
                         sensors=config.sensors, costs=config.costs, connectivity=config.world.connectivity)
    return world, result


def pending_units(store: ResultsStore, conditions: Sequence[Condition], config: Config) -> list[WorkUnit]:
    """The units still to run: episodes already in the store are skipped (resume)."""
    proto = config.protocol
    source = world_source.world_source(config)
    chunk = source.unit_size(config.protocol.chunk_size)  # protocol.chunk_size, fewer on large maps
    units = []
    for condition in conditions:
        for estimate in range(proto.estimates):
            for level in proto.randomness_levels:
                done = store.done_episodes(condition.id, estimate, level)
                todo = [e for e in range(source.episode_count(level)) if e not in done]
                for i in range(0, len(todo), chunk):
                    units.append(WorkUnit(condition, estimate, float(level), tuple(todo[i:i + chunk])))
    return units


def execute(units: Sequence[WorkUnit], config: Config, workers: int,
            on_rows: Callable[[WorkUnit, list[dict[str, Any]]], None], *,
            executor: str | None = None, ray_address: str | None = None) -> None:
    """Run ``units`` under ``config`` on ``executor`` (None: ``[harness] executor``; see
    :func:`prism_plan.runs.executors.execute`)."""
    executors.execute(functools.partial(run_unit, config=config), units, workers, on_rows,
                      executor=executor or config.harness.executor, ray_address=ray_address)
