"""The library: what every ``prism-plan`` command does, callable from Python.

    from prism_plan import compare
    run = compare("runs/try", profile="smoke", world_models=["memory", "gan"], planners=["astar"], dqn=False)
    run.summary["conditions"]["gan+astar"]["overall"]["success_rate"]
    for episode in run.episodes():  # EpisodeRecord, from the run folder's SQLite store
        ...

Each command of the command line parses its options and calls one function
here (:func:`compare`, :func:`~prism_plan.api.evaluation.evaluate_world_models`,
:func:`~prism_plan.api.bench.benchmark`, :func:`~prism_plan.api.scaling.scaling_study`,
:func:`train`).  The functions raise the project's exceptions
(:mod:`prism_plan.errors`: a :class:`~prism_plan.errors.UserError` for a
mistake in what was asked); only the command line turns them into exit codes.
With ``progress=True`` they print what the command prints (notes and the bar
on stderr, the table on stdout); warnings (a plug-in skipped) are printed
either way.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from prism_plan.api.parts import joined, say, select_names

Names = str | Sequence[str] | None


@dataclass(frozen=True)
class Comparison:
    """A finished (or resumed-to-the-end) comparison: its folder, configuration and numbers.

    ``summary`` is what ``OUT/summary.json`` holds; the episodes stay in the
    folder's SQLite store and are read when asked for, as the report reads them.
    """

    out: Path
    config: Any
    conditions: tuple[Any, ...]
    summary: dict[str, Any]

    def episodes(self, condition: str | None = None) -> Iterator[Any]:
        """Every stored episode (of ``condition``, or all), as :class:`~prism_plan.runs.store.EpisodeRecord`."""
        from prism_plan.runs.store import DB_NAME, EpisodeRecord, ResultsStore

        names = {f.name for f in fields(EpisodeRecord)}
        store = ResultsStore.open_existing(self.out / DB_NAME)
        try:
            for row in store.episodes(condition):
                yield EpisodeRecord(**{k: v for k, v in row.items() if k in names})
        finally:
            store.close()

    def report(self, compress_log: bool = False) -> Path:
        """Write ``OUT/index.html`` (and the OMPL benchmark log) from the stored episodes; its path."""
        from prism_plan.reporting import write_report

        return Path(write_report(self.out, compress_log=compress_log))

    def print_table(self) -> None:
        """The table ``prism-plan compare`` ends with: success, steps, excess path, planner outcomes."""
        from prism_plan.api.parts import print_table

        print_table(self.summary)


def resolve_config(profile: str, config: Any = None, overrides: dict[str, Any] | None = None) -> Any:
    """A resolved :class:`~prism_plan.runs.config.Config` from a profile and ``config``, then ``overrides``.

    ``config`` is None, a TOML file (str or path), a dict of overrides by section
    (``{"protocol": {"estimates": 1}}``) or a ``Config`` (used as it is; the profile
    then only names the run).
    """
    from prism_plan.runs.config import Config, apply_overrides, load_config, resolve_step_cap

    if isinstance(config, Config):
        return resolve_step_cap(apply_overrides(config, overrides)) if overrides else config
    if isinstance(config, dict):
        merged = {s: dict(v) for s, v in config.items()}
        for section, values in (overrides or {}).items():
            merged.setdefault(section, {}).update(values)
        return load_config(profile, None, merged or None)
    return load_config(profile, config, overrides or None)


def _config_file(config: Any, out: Path) -> Path | None:
    """The ``--config`` that reproduces the run: the file given, or the folder's resolved config.toml."""
    from prism_plan.runs.folder import CONFIG_NAME

    if config is None:
        return None
    return Path(config) if isinstance(config, (str, os.PathLike)) else out / CONFIG_NAME


def compare(out: str | os.PathLike | None, *, profile: str = "paper", world_models: Names = None,
            planners: Names = None, policies: Names = None, dqn: bool = True, config: Any = None,
            seed: int | None = None, workers: int | None = None, executor: str | None = None,
            engine: str | None = None, report: bool = True, progress: bool = True,
            ray_address: str | None = None, rerun_stale: bool = False, worlds: str | None = None,
            size: int | None = None, split: str | None = None, strict: bool = False) -> Comparison:
    """Run every world model x planner (and the learned policies) into the run folder ``out``.

    ``worlds``, ``size`` and ``split`` are shorthands for ``[world] source``, ``[world] size`` and
    ``[protocol] split``; with either of the first two a run keeps the paper's 100-step cap only
    where it is 10x10 (elsewhere the cap becomes one step per cell unless the configuration sets
    another than 100).  ``strict`` refuses checkpoints trained for other worlds than the run's.

    Names are lists or ``"a,b"``; None is every registered plug-in that loads.
    Episodes already stored in ``out`` are kept (the same call resumes); a folder
    of another configuration, or of other checkpoints or plug-in code (unless
    ``rerun_stale``), is refused.  ``out`` None is ``runs/<profile>``.  Writes
    OUT/results.sqlite, config.toml, summary.json, run.json and (``report``) index.html.
    """
    from prism_plan.runs import capabilities
    from prism_plan.contracts import registry
    from prism_plan.runs.harness import build_conditions, condition_parts, policy_condition
    from prism_plan.contracts.interfaces import hook
    from prism_plan.runs.folder import SUMMARY_NAME

    note = say if progress else (lambda message: None)
    overrides: dict[str, dict[str, Any]] = {}
    if seed is not None:
        overrides["protocol"] = {"seed": seed}
    if engine is not None:
        overrides["harness"] = {"engine": engine}
    if executor is not None:
        overrides.setdefault("harness", {})["executor"] = executor
    if worlds is not None:
        overrides.setdefault("world", {})["source"] = worlds
    if size is not None:
        overrides.setdefault("world", {})["size"] = size
    if split is not None:
        overrides.setdefault("protocol", {})["split"] = split
    cfg = resolve_config(profile, config, overrides)
    if (worlds is not None or size is not None) and cfg.navigation.max_steps == 100 and cfg.world.size != 10:
        cfg = resolve_config(profile, config, {**overrides, "navigation": {"max_steps": 0}})
    wms = select_names("--world-models", world_models, "worldmodel")
    pls = select_names("--planners", planners, "planner")
    pols = [] if not dqn else select_names("--policies", policies, "policy")
    if policies is None:  # a default policy whose world model fails to load is skipped too
        for name in list(pols):
            wm = policy_condition(name).world_model
            if wm in registry.names("worldmodel") and registry.load_failure("worldmodel", wm):
                say(f"warning: skipping policy {name!r}: its world model {wm!r} fails to load")
                pols.remove(name)
    conditions = build_conditions(wms, pls, pols)
    named = {"worldmodel": wms if world_models is not None else [], "planner": pls if planners is not None else [],
             "policy": pols if policies is not None else []}
    conditions = capabilities.runnable(conditions, cfg, named, warn=say)
    if cfg.world.source == "generated" and cfg.world.size != 10 and cfg.navigation.max_steps == 100:
        note(f"note: navigation.max_steps = 100 is the paper's cap for 10x10; on {cfg.world.size}x"
             f"{cfg.world.size} worlds max_steps = 0 gives the size-scaled cap "
             f"({cfg.world.size ** 2}, one step per cell)")
    out = Path(out) if out is not None else Path("runs") / profile
    workers = workers or os.cpu_count() or 1
    if ray_address is not None and cfg.harness.executor != "ray":
        from prism_plan.errors import UserError

        raise UserError(f"--ray-address needs --executor ray (the executor is {cfg.harness.executor})")

    # Policies may need training first (missing DQN checkpoints): they say how long it takes.
    for condition in conditions:
        if condition.kind == "policy":
            prepare = hook(registry.load("policy", condition.decision), "prepare")
            if prepare is not None:
                prepare(cfg, cfg.protocol.estimates, note)
    # Planner kernels compile (a first run) or load here, once, with a progress line, before any budget.
    from prism_plan.runs.prewarm import warm_planners

    warm_planners([c.decision for c in conditions if c.kind == "planner"], cfg)
    # Build every plug-in once here, so a missing checkpoint or broken plug-in
    # is reported before any work starts.
    records = []  # what each was built from: its checkpoint must have been trained for these worlds
    for condition in conditions:
        for estimate in range(cfg.protocol.estimates):
            wm, decision = condition_parts(condition, cfg, estimate)
            records.append({"world_model": hook(wm, "provenance") or {}, "decision": hook(decision, "provenance") or {}})
    from prism_plan.runs import checkpoint_fit, checkpoint_worlds

    checkpoint_fit.check(records, cfg, strict=strict, warn=say)
    checkpoint_worlds.check(records, cfg)  # never on the seeds or maps a checkpoint was trained on

    command = _reproduce(world_models, planners, policies, dqn, out, seed, profile, _config_file(config, out), engine)
    _run(out, cfg, conditions, workers, ray_address, rerun_stale, progress, note,
                   lambda previous, done: {"command": command, "profile": profile, **done})
    result = Comparison(out, cfg, tuple(conditions), json.loads((out / SUMMARY_NAME).read_text(encoding="utf-8")))
    if progress:
        import click

        from prism_plan.episodes import budget

        result.print_table()
        click.echo(budget.summary_line(result.summary["conditions"], cfg.navigation.planner_time_limit_s))
    if report:
        path = result.report()
        note(f"report: {path}")
    return result


def _reproduce(world_models: Names, planners: Names, policies: Names, dqn: bool, out: Path, seed: int | None,
               profile: str, config_file: Path | None, engine: str | None) -> str:
    from prism_plan.api.parts import reproduce_command

    return reproduce_command(joined(world_models), joined(planners), joined(policies), not dqn, out, seed,
                             profile, config_file, engine)


def _run(out: Path, cfg: Any, conditions: Sequence[Any], workers: int, ray_address: str | None,
         rerun_stale: bool, progress: bool, note: Callable[[str], None],
         head: Callable[[dict[str, Any], dict[str, Any]], dict[str, Any]]) -> dict[str, Any]:
    """Open the folder, refuse stale or edited inputs, run what is pending, write summary and run.json."""
    from tqdm import tqdm

    from prism_plan.api.parts import (
        PILOT_EPISODES,
        PILOT_FROM,
        duration,
        estimate_seconds,
        levels_text,
    )
    from prism_plan.errors import Interrupted, UserError
    from prism_plan.runs.harness import execute
    from prism_plan.runs.harness import check_provenance, discard_stale, pending_units
    from prism_plan.runs import worlds as world_source
    from prism_plan.runs.folder import (
        begin_session,
        end_session,
        environment_info,
        open_run,
        update_run_info,
        write_summary,
    )

    store = open_run(out, cfg)
    started = time.time()
    try:
        world_source.check_run_files(store, cfg, out)  # a MovingAI map or .scen edited since: refused
        if skipped := world_source.skipped_note(cfg):
            say(skipped)
        for c in conditions:
            store.add_condition(c.id, c.world_model, c.decision, c.kind, c.world_model_estimate)
        stale = check_provenance(store, conditions, cfg)
        if stale and not rerun_stale:
            names = ", ".join(s.describe() for s in stale[:4]) + (f" and {len(stale) - 4} more" if len(stale) > 4 else "")
            raise UserError(f"{out} holds episodes made from other checkpoints or plug-in code than the current "
                            f"ones ({names}); "
                            "pass --rerun-stale to discard and rerun them, or choose a new --out")
        if stale:
            removed = discard_stale(store, stale)
            say(f"--rerun-stale: discarded {removed} episodes of {len(stale)} condition estimate(s) "
                "made from other checkpoints or plug-in code; they run again now")
        units = pending_units(store, conditions, cfg)
        total = sum(len(u.episodes) for u in units)
        done_before = sum(store.count(c.id) for c in conditions)
        executor = cfg.harness.executor
        note(f"{len(conditions)} conditions x {cfg.protocol.estimates} estimates x "
             f"{levels_text(cfg)} -> {out}  ({done_before} episodes already stored, {total} to run, "
             f"{workers} worker{'s' if workers > 1 else ''}, executor {executor})")
        if total >= PILOT_FROM and progress:
            note(f"estimated time: {duration(estimate_seconds(units, cfg, workers))} "
                 f"(from a {PILOT_EPISODES}-episode pilot per condition and level, plus worker start-up; the bar's ETA follows the real "
                 "run); Ctrl-C keeps what is done and the same command resumes")
        per_condition: dict[str, float] = {}

        def record(previous: dict[str, Any]) -> dict[str, Any]:
            cond = previous.get("condition_worker_seconds", {})
            for k, v in per_condition.items():
                cond[k] = cond.get(k, 0.0) + v
            return head(previous, {
                **end_session(previous, started, time.time()),
                "workers": workers,
                "engine": cfg.harness.engine,
                "executor": executor,
                "condition_worker_seconds": cond,
                "environment": environment_info(),
            })

        with tqdm(total=total, unit="ep", desc="compare", dynamic_ncols=True, file=sys.stderr,
                  disable=total == 0 or not progress) as bar:
            def on_rows(unit: Any, rows: list[dict[str, Any]]) -> None:
                store.write_episodes(rows)
                per_condition[unit.condition.id] = per_condition.get(unit.condition.id, 0.0) + \
                    sum(r["wall_time_s"] for r in rows)
                bar.set_postfix_str(unit.condition.id, refresh=False)
                bar.update(len(rows))

            begin_session(out, started)  # recorded as it starts, closed as it ends (finished or not)
            try:
                execute(units, cfg, workers, on_rows, ray_address=ray_address)
            except BaseException as exc:
                update_run_info(out, record)  # an interrupted or failed session keeps its time
                if isinstance(exc, KeyboardInterrupt):
                    raise Interrupted(f"finished episodes are saved in {out}; rerun the same command to "
                                      "resume") from None
                raise
        summary = write_summary(store, out, cfg)
        update_run_info(out, record)
    finally:
        store.close()
    return summary


def train(kind: str, **options: Any) -> Any:
    """Run the registered training entry point ``train.<kind>`` (``train("gan", seeds="1-2", profile="smoke")``).

    ``options`` are the command's parameters by their Python names (``prism-plan train
    KIND --help`` lists them); the rest take their defaults.  The entry point's own
    function runs, so a mistake raises (a :class:`~prism_plan.errors.UserError`)
    rather than exiting.
    """
    import click

    from prism_plan.contracts import registry
    from prism_plan.errors import UserError

    names = [n.split(".", 1)[1] for n in registry.names("command") if n.startswith("train.")]
    if kind not in names:
        raise UserError(f"unknown training entry point {kind!r}; registered: {', '.join(names) or 'none'}")
    command = registry.load("command", f"train.{kind}")
    if not isinstance(command, click.Command) or command.callback is None:
        raise UserError(f"training entry point train.{kind} is not a click command")
    known = {p.name for p in command.params if p.expose_value}
    if unknown := sorted(set(options) - known):
        raise UserError(f"train {kind}: unknown option(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
    function = getattr(command.callback, "__wrapped__", command.callback)  # without the CLI's exit codes
    with click.Context(command, info_name=kind) as ctx:
        for param in command.params:
            if param.expose_value and param.name not in options:
                options[param.name] = param.type_cast_value(ctx, param.get_default(ctx))
        return function(**options)
