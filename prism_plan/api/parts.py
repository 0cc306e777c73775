"""The pieces of a comparison that :func:`prism_plan.api.comparisons.compare` strings together.

Which plug-ins a comparison runs (every registered one that loads, or the
names given), how long it should take (a short pilot), the command line that
reproduces it, and the table it prints at the end.  They were the body of
``prism-plan compare``; they live here so a notebook runs the same comparison
the command line does, with the same messages.
"""

from __future__ import annotations

import shlex
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import click

from prism_plan.episodes import outcomes
from prism_plan.contracts import registry
from prism_plan.errors import UserError
from prism_plan.metrics.summary import format_mean_sd

#: Runs of at least this many episodes print an estimated time first.
PILOT_FROM = 2000
PILOT_EPISODES = 2


def say(message: str) -> None:
    """A note or warning for the person running the comparison: one line on stderr."""
    click.echo(message, err=True)


def select_names(option: str, value: str | Sequence[str] | None, kind: str,
                 warn: Callable[[str], None] = say) -> list[str]:
    """The names an option lists (each once, in order), or every registered plug-in that loads.

    A name listed twice runs once (with a note).  Without the option, a registered
    plug-in that fails to load is skipped with a warning naming it; a plug-in the
    user names explicitly must load (the error says why it does not).  ``value``
    is the option's text (``"a,b"``) or, from the library, a sequence of names.
    """
    if value is None:
        names = []
        for name in registry.names(kind):
            failure = registry.load_failure(kind, name)
            if failure:
                info = registry.resolve(kind, name)
                warn(f"warning: skipping {kind} {name!r} ({info.target}, from {info.distribution}): it "
                     f"fails to load ({failure}); name it in {option} to see the error")
            else:
                names.append(name)
        return names
    items = value.split(",") if isinstance(value, str) else [str(v) for v in value]
    listed = [v.strip() for v in items if v.strip()]
    if not listed:
        raise UserError(f"{option} needs at least one name; known: {', '.join(registry.names(kind))}")
    names = list(dict.fromkeys(listed))
    if len(names) < len(listed):
        twice = sorted({n for n in listed if listed.count(n) > 1})
        warn(f"note: {option} lists {', '.join(twice)} more than once; each runs once")
    return names


def joined(value: str | Sequence[str] | None) -> str | None:
    """An option's value as the command line spells it: ``["a", "b"]`` -> ``"a,b"``."""
    return value if value is None or isinstance(value, str) else ",".join(value)


def levels_text(config: Any) -> str:
    """The protocol's levels x episodes, as the run plays them (a map's levels are bucket ranges)."""
    from prism_plan.runs import worlds as world_source

    levels = config.protocol.randomness_levels
    if not world_source.is_fixed_map(config):
        return f"{len(levels)} levels x {config.protocol.episodes_per_level} episodes"
    counts = "/".join(str(world_source.world_source(config).episode_count(lv)) for lv in sorted(levels))
    described = world_source.describe(config)
    what = described["scenarios"] or f"pairs drawn on {described['map']}"
    return f"{len(levels)} bucket ranges x {counts} scenarios of {what}"


def estimate_seconds(units: Sequence[Any], config: Any, workers: int) -> float:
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


def duration(seconds: float) -> str:
    if seconds < 90:
        return f"about {seconds:.0f} s"
    if seconds < 5400:
        return f"about {seconds / 60:.0f} min"
    return f"about {seconds / 3600:.1f} h"


def reproduce_command(world_models: str | None, planners: str | None, policies: str | None, no_dqn: bool,
                      out: Path, seed: int | None, profile: str, config_file: Path | None,
                      engine: str | None = None) -> str:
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


def print_table(summary: dict[str, Any]) -> None:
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
    say("planner failures: calls answered with an invalid path, an exception or over the time budget; "
        "no move: calls that gave no move (those, no path, or a blocked move)")
    for line in warnings:
        say(line)
