"""Run folders: the resolved configuration, the results database, summary.json, run.json."""

from __future__ import annotations

import fcntl
import json
import os
import platform
import sys
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

from prism_plan.runs.config import Config, from_dict, identity_differences, to_dict, to_toml
from prism_plan.errors import UserError
from prism_plan.files import atomic_write_bytes, atomic_write_text  # noqa: F401  (re-exported)
from prism_plan.runs.worlds import largest_cap, level_labels
from prism_plan.metrics.summary import level_key, summarise
from prism_plan.metrics.stats import intervals_note
from prism_plan.runs.store import DB_NAME, ResultsStore

CONFIG_NAME = "config.toml"
SUMMARY_NAME = "summary.json"
RUN_INFO_NAME = "run.json"


class RunFolderError(UserError):
    """A run folder is missing, or was made with another configuration."""


def open_run(out: Path, config: Config) -> ResultsStore:
    """Create or reopen a run folder; refuse to mix configurations in one folder."""
    out.mkdir(parents=True, exist_ok=True)
    store = ResultsStore(out / DB_NAME)
    stored = store.get_meta("config")
    current = to_dict(config)
    if stored is None:
        store.set_meta("config", current)
        atomic_write_text(out / CONFIG_NAME, to_toml(config))
    elif changed := identity_differences(stored, current):
        store.close()
        raise RunFolderError(
            f"run folder {str(out)!r} holds results of another configuration "
            f"(differs in {', '.join(changed[:5])}{' ...' if len(changed) > 5 else ''}); "
            "rerun with the same options to resume, or choose a new --out")
    return store


def require_run(run_dir: Path) -> tuple[ResultsStore, Config]:
    """Open an existing run folder for reading."""
    if not run_dir.is_dir():
        raise RunFolderError(f"run folder {str(run_dir)!r} does not exist")
    if not (run_dir / DB_NAME).is_file():
        raise RunFolderError(f"{str(run_dir)!r} is not a run folder: it has no {DB_NAME}")
    store = ResultsStore.open_existing(run_dir / DB_NAME)
    stored = store.get_meta("config")
    if stored is None:
        store.close()
        raise RunFolderError(f"{str(run_dir)!r} has a results database without a configuration")
    return store, from_dict(stored)


def write_summary(store: ResultsStore, run_dir: Path, config: Config) -> dict[str, Any]:
    rows = store.episode_summaries()  # once, without decoding paths: neither summary reads them
    summary = {
        "conditions": summarise(rows, largest_cap(config)),  # a MovingAI run: its longest scenario cap
        "protocol": to_dict(config)["protocol"],
        "max_steps": largest_cap(config),
        "condition_info": {c["condition"]: c for c in store.conditions()},
        # condition -> estimate -> what its plug-ins were built from (checkpoint hashes, epochs)
        "provenance": {c: {str(e): d for e, d in per.items()} for c, per in store.all_provenance().items()},
        "intervals": intervals_note(),  # what ci95, se_worlds, wilcoxon_p, holm_p and distinguishable mean
    }
    if labels := level_labels(config):  # a MovingAI run: its "randomness" keys are bucket ranges
        summary["levels"] = {"meaning": "scenario bucket ranges of world.scenarios, not goal randomness",
                             "labels": {level_key(v): label for v, label in sorted(labels.items())}}
    from prism_plan.metrics.paired import PairingError, choose_baseline, paired_differences

    baseline = choose_baseline(summary["conditions"])
    try:  # every condition against the baseline on the same worlds (the report's paired table)
        if baseline is not None:
            summary["paired"] = {"baseline": baseline, "conditions": paired_differences(rows, baseline)}
    except PairingError:  # pairs on different worlds
        pass
    atomic_write_text(run_dir / SUMMARY_NAME, json.dumps(summary, indent=2, sort_keys=False))
    return summary


def covered_seconds(intervals: list[list[float]]) -> float:
    """Length of the union of [start, end] intervals."""
    total, end = 0.0, float("-inf")
    for a, b in sorted(intervals):
        if b <= end:
            continue
        total += b - max(a, end)
        end = b
    return total


def update_run_info(run_dir: Path, update: Callable[[dict[str, Any]], dict[str, Any]]) -> dict[str, Any]:
    """Read-modify-write run.json under a lock, so sessions finishing together lose nothing."""
    path = run_dir / RUN_INFO_NAME
    with open(run_dir / f".{RUN_INFO_NAME}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            previous = json.loads(path.read_text()) if path.is_file() else {}
        except json.JSONDecodeError:
            previous = {}
        info = update(previous)
        atomic_write_text(path, json.dumps(info, indent=2))
    return info


def session_intervals(previous: dict[str, Any]) -> list[list[float]]:
    """The [start, end] of every session run.json holds (one from its totals, for a file from before
    intervals were kept)."""
    intervals = previous.get("intervals")
    if intervals is None and previous:
        start = previous.get("started", 0.0)
        intervals = [[start, start + previous.get("wall_time_s", 0.0)]]
    return [list(iv) for iv in intervals or []]


def begin_session(run_dir: Path, started: float) -> dict[str, Any]:
    """Record a session in run.json as it starts: counted, with an interval that
    :func:`end_session` closes; a session stopped by Ctrl-C or killed is not forgotten."""

    def add(previous: dict[str, Any]) -> dict[str, Any]:
        intervals = session_intervals(previous) + [[started, started]]
        return {**previous, "started": min(previous.get("started", started), started),
                "finished": max(previous.get("finished", started), started),
                "wall_time_s": covered_seconds(intervals), "intervals": intervals,
                "sessions": previous.get("sessions", 0) + 1}

    return update_run_info(run_dir, add)


def end_session(previous: dict[str, Any], started: float, finished: float) -> dict[str, Any]:
    """run.json's session fields with the session begun at ``started`` closed at ``finished``."""
    intervals = session_intervals(previous)
    opened = next((iv for iv in intervals if iv == [started, started]), None)
    if opened is None:  # not begun here (a run.json written meanwhile by older code): count it now
        intervals.append([started, finished])
        sessions = previous.get("sessions", 0) + 1
    else:
        opened[1] = finished
        sessions = previous.get("sessions", 0)
    return {"started": min(previous.get("started", started), started),
            "finished": max(previous.get("finished", finished), finished),
            # Wall time during which at least one session ran: sessions run side by side
            # (stages of one run in parallel) overlap and count once.
            "wall_time_s": covered_seconds(intervals), "intervals": intervals, "sessions": sessions}


def environment_info() -> dict[str, Any]:
    versions = {}
    for dist in ("prism-plan", "numpy", "scipy", "torch", "ompl", "matplotlib", "jinja2", "safetensors"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    return {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "versions": versions,
    }
