"""``prism-plan compare``: every world model x planner, plus the DQN baselines, on the paper's protocol."""

from __future__ import annotations

import os
import shlex
import sys
import time
from pathlib import Path

import click
from tqdm import tqdm

from prism_plan.contracts import registry
from prism_plan.runs import capabilities
from prism_plan.episodes import outcomes
from prism_plan.cli.options import profile_option
from prism_plan.runs.config import load_config
from prism_plan.errors import Interrupted, UserError, user_errors
from prism_plan.runs.harness import (
    build_conditions,
    check_provenance,
    condition_parts,
    discard_stale,
    execute,
    pending_units,
    policy_condition,
)
from prism_plan.contracts.interfaces import hook
from prism_plan.runs import worlds as world_source
from prism_plan.metrics.summary import format_mean_sd
from prism_plan.runs.folder import (
    covered_seconds,
    environment_info,
    open_run,
    update_run_info,
    write_summary,
)
from prism_plan.core.settings import ENGINES, EXECUTORS


def _names(option: str, value: str | None, kind: str) -> list[str]:
    """The names an option lists (each once, in order), or every registered plug-in that loads.

    A name listed twice runs once (with a note).  Without the option, a registered
    plug-in that fails to load is skipped with a warning naming it; a plug-in the
    user names explicitly must load (the error says why it does not).
    """
    if value is None:
        names = []
        for name in registry.names(kind):
            failure = registry.load_failure(kind, name)
            if failure:
                info = registry.resolve(kind, name)
                click.echo(f"warning: skipping {kind} {name!r} ({info.target}, from {info.distribution}): it "
                           f"fails to load ({failure}); name it in {option} to see the error", err=True)
            else:
                names.append(name)
        return names
    listed = [v.strip() for v in value.split(",") if v.strip()]
    if not listed:
        raise UserError(f"{option} needs at least one name; known: {', '.join(registry.names(kind))}")
    names = list(dict.fromkeys(listed))
    if len(names) < len(listed):
        twice = sorted({n for n in listed if listed.count(n) > 1})
        click.echo(f"note: {option} lists {', '.join(twice)} more than once; each runs once", err=True)
    return names


@click.command("compare")
@click.option("--world-models", metavar="A,B", help="World models to compare (default: every registered one).")
@click.option("--planners", metavar="X,Y", help="Planners to pair with every world model (default: every registered one).")
@click.option("--policies", metavar="P,Q", help="Learned-policy baselines (default: every registered one).")
@click.option("--no-dqn", is_flag=True, help="Skip the learned-policy (DQN) baselines.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Run folder (default: runs/<profile>). Rerunning with the same folder resumes.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Parallel worker processes (default: the number of CPUs).")
@click.option("--executor", type=click.Choice(EXECUTORS), default=None,
              help="Where units run: processes (a local pool), local (this process) or ray "
                   "(default: [harness] executor, processes).")
@click.option("--ray-address", metavar="ADDR", default=None,
              help="With --executor ray: the cluster to join (auto = the running one); "
                   "default: start a local Ray instance with --workers CPUs.")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Base seed (default: protocol.seed = 0).")
@profile_option("paper = the paper's protocol; quick = minutes; smoke = seconds.")
@click.option("--config", "config_file", type=click.Path(path_type=Path), default=None,
              help="TOML file overriding any configuration field.")
@click.option("--rerun-stale", is_flag=True,
              help="Discard and rerun stored episodes made from other checkpoints or plug-in code than the "
                   "current ones (without it such a folder is refused).")
@click.option("--engine", type=click.Choice(ENGINES), default=None,
              help="lockstep: a unit's episodes step together, world models and policies called once per "
                   "step for all (default, [harness] engine); sequential: one episode after another. "
                   "A run folder never mixes engines.")
@click.option("--report/--no-report", default=True, show_default=True, help="Write the HTML report at the end.")
@user_errors
def command(world_models: str | None, planners: str | None, policies: str | None, no_dqn: bool,
            out: Path | None, workers: int | None, executor: str | None, ray_address: str | None,
            seed: int | None, profile: str, config_file: Path | None, rerun_stale: bool, engine: str | None,
            report: bool) -> None:
    """Run the comparison and store every episode in OUT/results.sqlite.

    Writes OUT/config.toml (resolved configuration), OUT/summary.json (mean and
    SD across estimates, overall and per randomness level), OUT/run.json and
    the report OUT/index.html.
    """
    overrides: dict = {}
    if seed is not None:
        overrides["protocol"] = {"seed": seed}
    if engine is not None:
        overrides["harness"] = {"engine": engine}
    if executor is not None:
        overrides.setdefault("harness", {})["executor"] = executor
    config = load_config(profile, config_file, overrides or None)
    wms = _names("--world-models", world_models, "worldmodel")
    pls = _names("--planners", planners, "planner")
    pols = [] if no_dqn else _names("--policies", policies, "policy")
    if policies is None:  # a default policy whose world model fails to load is skipped too
        for name in list(pols):
            wm = policy_condition(name).world_model
            if wm in registry.names("worldmodel") and registry.load_failure("worldmodel", wm):
                click.echo(f"warning: skipping policy {name!r}: its world model {wm!r} fails to load", err=True)
                pols.remove(name)
    conditions = build_conditions(wms, pls, pols)
    named = {"worldmodel": wms if world_models is not None else [], "planner": pls if planners is not None else [],
             "policy": pols if policies is not None else []}
    conditions = capabilities.runnable(conditions, config, named, warn=lambda msg: click.echo(msg, err=True))
    if config.world.source == "generated" and config.world.size != 10 and config.navigation.max_steps == 100:
        click.echo(f"note: navigation.max_steps = 100 is the paper's cap for 10x10; on {config.world.size}x"
                   f"{config.world.size} worlds max_steps = 0 gives the size-scaled cap "
                   f"({config.world.size ** 2}, one step per cell)", err=True)
    out = out or Path("runs") / profile
    workers = workers or os.cpu_count() or 1
    executor = config.harness.executor
    if ray_address is not None and executor != "ray":
        raise UserError(f"--ray-address needs --executor ray (the executor is {executor})")

    # Policies may need training first (missing DQN checkpoints): they say how long it takes.
    for condition in conditions:
        if condition.kind == "policy":
            prepare = hook(registry.load("policy", condition.decision), "prepare")
            if prepare is not None:
                prepare(config, config.protocol.estimates, lambda msg: click.echo(msg, err=True))

    # Build every plug-in once here, so a missing checkpoint or broken plug-in
    # is reported before any work starts.
    for condition in conditions:
        for estimate in range(config.protocol.estimates):
            condition_parts(condition, config, estimate)

    store = open_run(out, config)
    started = time.time()
    try:
        world_source.check_run_files(store, config, out)  # a MovingAI map or .scen edited since: refused
        if note := world_source.skipped_note(config):
            click.echo(note, err=True)
        for c in conditions:
            store.add_condition(c.id, c.world_model, c.decision, c.kind, c.world_model_estimate)
        stale = check_provenance(store, conditions, config)
        if stale and not rerun_stale:
            names = ", ".join(s.describe() for s in stale[:4]) + (f" and {len(stale) - 4} more" if len(stale) > 4 else "")
            raise UserError(f"{out} holds episodes made from other checkpoints or plug-in code than the current "
                            f"ones ({names}); "
                            "pass --rerun-stale to discard and rerun them, or choose a new --out")
        if stale:
            removed = discard_stale(store, stale)
            click.echo(f"--rerun-stale: discarded {removed} episodes of {len(stale)} condition estimate(s) "
                       "made from other checkpoints or plug-in code; they run again now", err=True)
        units = pending_units(store, conditions, config)
        total = sum(len(u.episodes) for u in units)
        done_before = sum(store.count(c.id) for c in conditions)
        click.echo(f"{len(conditions)} conditions x {config.protocol.estimates} estimates x "
                   f"{_levels_text(config)} -> {out}  ({done_before} episodes already stored, {total} to run, "
                   f"{workers} worker{'s' if workers > 1 else ''}, executor {executor})", err=True)
        if total >= PILOT_FROM:
            click.echo(f"estimated time: {_duration(estimate_seconds(units, config, workers))} "
                       f"(from a {PILOT_EPISODES}-episode pilot per condition and level, plus worker start-up; the bar's ETA follows the real "
                       "run); Ctrl-C keeps what is done and the same command resumes", err=True)
        per_condition: dict[str, float] = {}
        with tqdm(total=total, unit="ep", desc="compare", dynamic_ncols=True, file=sys.stderr,
                  disable=total == 0) as bar:
            def on_rows(unit, rows):
                store.write_episodes(rows)
                per_condition[unit.condition.id] = per_condition.get(unit.condition.id, 0.0) + \
                    sum(r["wall_time_s"] for r in rows)
                bar.set_postfix_str(unit.condition.id, refresh=False)
                bar.update(len(rows))

            try:
                execute(units, config, workers, on_rows, executor=executor, ray_address=ray_address)
            except KeyboardInterrupt:
                raise Interrupted(f"finished episodes are saved in {out}; rerun the same command to resume") \
                    from None
        summary = write_summary(store, out, config)
        finished = time.time()
        command_line = _reproduce_command(world_models, planners, policies, no_dqn, out, seed, profile,
                                          config_file, engine)

        def record(previous: dict) -> dict:
            cond = previous.get("condition_worker_seconds", {})
            for k, v in per_condition.items():
                cond[k] = cond.get(k, 0.0) + v
            intervals = previous.get("intervals")
            if intervals is None and previous:  # a run.json from before intervals were kept
                start = previous.get("started", started)
                intervals = [[start, start + previous.get("wall_time_s", 0.0)]]
            intervals = (intervals or []) + [[started, finished]]
            return {
                "command": command_line,
                "profile": profile,
                "started": min(previous.get("started", started), started),
                "finished": max(previous.get("finished", finished), finished),
                # Wall time during which at least one session ran: sessions run side by side
                # (stages of one run in parallel) overlap and count once.
                "wall_time_s": covered_seconds(intervals),
                "intervals": intervals,
                "sessions": previous.get("sessions", 0) + 1,
                "workers": workers,
                "engine": config.harness.engine,
                "executor": executor,
                "condition_worker_seconds": cond,
                "environment": environment_info(),
            }

        update_run_info(out, record)
    finally:
        store.close()
    _print_table(summary)
    if report:
        from prism_plan.reporting import write_report

        path = write_report(out)
        click.echo(f"report: {path}", err=True)


def _levels_text(config) -> str:
    """The protocol's levels x episodes, as the run plays them (a map's levels are bucket ranges)."""

    levels = config.protocol.randomness_levels
    if not world_source.is_fixed_map(config):
        return f"{len(levels)} levels x {config.protocol.episodes_per_level} episodes"
    counts = "/".join(str(world_source.world_source(config).episode_count(lv)) for lv in sorted(levels))
    described = world_source.describe(config)
    what = described["scenarios"] or f"pairs drawn on {described['map']}"
    return f"{len(levels)} bucket ranges x {counts} scenarios of {what}"


#: Runs of at least this many episodes print an estimated time first.
PILOT_FROM = 2000
PILOT_EPISODES = 2


def estimate_seconds(units, config, workers: int) -> float:
    """Wall seconds the pending units should take: a short pilot of every condition, scaled.

    The pilot runs episodes 0-1 at every randomness level of estimate 0 in this
    process (one torch thread, as the workers) and keeps no rows.
    """
    import torch

    from prism_plan.runs.harness import WorkUnit, run_unit
    from prism_plan.runs.worlds import world_source

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    per_episode: dict[str, float] = {}
    try:
        for condition in {u.condition.id: u.condition for u in units}.values():
            t0 = time.perf_counter()
            levels = config.protocol.randomness_levels
            pilots = 0
            for level in levels:
                episodes = tuple(range(min(PILOT_EPISODES, world_source(config).episode_count(level))))
                run_unit(WorkUnit(condition, 0, float(level), episodes), config)
                pilots += len(episodes)
            per_episode[condition.id] = (time.perf_counter() - t0) / max(1, pilots)
    finally:
        torch.set_num_threads(threads)
    work = sum(per_episode[u.condition.id] * len(u.episodes) for u in units)
    return work / max(1, min(workers, len(units)))


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"about {seconds:.0f} s"
    if seconds < 5400:
        return f"about {seconds / 60:.0f} min"
    return f"about {seconds / 3600:.1f} h"


def _reproduce_command(world_models, planners, policies, no_dqn, out, seed, profile, config_file,
                       engine=None) -> str:
    """The command line that reproduces (or resumes) this run, from the parsed options."""
    parts = ["prism-plan", "compare"]
    for flag, value in (("--world-models", world_models), ("--planners", planners),
                        ("--policies", policies), ("--seed", seed), ("--config", config_file),
                        ("--engine", engine)):
        if value is not None:
            parts += [flag, str(value)]
    if no_dqn:
        parts.append("--no-dqn")
    parts += ["--profile", profile, "--out", str(out)]
    return " ".join(shlex.quote(p) for p in parts)


def _print_table(summary: dict) -> None:
    """The overall numbers per condition, the planner outcomes, and a warning per condition
    whose planner calls mostly fell back to exploration (see prism_plan.episodes.outcomes)."""
    rows = summary["conditions"]
    if not rows:
        return
    info = summary.get("condition_info") or {}
    width = max(len(c) for c in rows)
    click.echo(f"{'condition':<{width}}  {'success %':>16}  {'steps (all)':>16}  {'excess path':>14}  "
               f"{'planner failures':>16}  {'no move':>8}")

    def fmt(m: dict, digits: int = 2) -> str:
        return format_mean_sd(m["mean"], m["sd"], digits, missing="-")

    def pct(x: float | None) -> str:
        return "-" if x is None else f"{100 * x:.1f} %"

    warnings = []
    for cond, s in rows.items():
        o = s["overall"]
        r = outcomes.rates(s.get("diagnostics") or {}, (info.get(cond) or {}).get("kind", "planner"))
        click.echo(f"{cond:<{width}}  {fmt(o['success_rate']):>16}  {fmt(o['steps_all']):>16}  "
                   f"{fmt(o['excess_path']):>14}  {pct(r['failure_rate']):>16}  {pct(r['fallback_rate']):>8}")
        if r["mostly_fallback"]:
            warnings.append(f"warning: {cond} mostly fell back to exploration ({outcomes.describe(r)}); "
                            "its numbers measure the exploration fallback more than the planner")
    click.echo("planner failures: calls answered with an invalid path, an exception or over the time budget; "
               "no move: calls that gave no move (those, no path, or a blocked move)", err=True)
    for line in warnings:
        click.echo(line, err=True)
