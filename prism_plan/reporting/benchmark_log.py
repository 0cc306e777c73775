"""``ompl-benchmark.log``: a run in the log format of OMPL's benchmark tools.

OMPL's ``ompl_benchmark_statistics`` (``ompl.tools.readBenchmarkLog``) reads
this file into its SQLite database, which Planner Arena plots.  Each condition
is one "planner"; each episode is one run with the properties below.

Format details the reader depends on: the experiment name, hostname and other
header values are read as single whitespace-separated tokens (only the last
token survives), so they are written without spaces; property names are
written as one token (with underscores) because readers differ in how they
join multi-word names; every run value is followed by "; "; a missing value is
"nan" (read as NULL).
"""

from __future__ import annotations

import gzip
import re
import time
from pathlib import Path
from typing import Any

from prism_plan.reporting.data import RunData
from prism_plan.runs.folder import atomic_write_bytes, atomic_write_text

LOG_NAME = "ompl-benchmark.log"

#: (property name, SQL type, value of an episode row).  "status" must keep that
#: name: Planner Arena draws its bar charts of ENUM columns called status.
RUN_PROPERTIES: tuple[tuple[str, str, Any], ...] = (
    ("time", "REAL", lambda r: r["wall_time_s"]),
    ("solved", "BOOLEAN", lambda r: int(bool(r["success"]))),
    ("status", "ENUM", None),  # filled from the status enum
    ("steps", "INTEGER", lambda r: r["steps"]),
    ("steps_all", "INTEGER", lambda r: r["steps_all"]),
    # √2 per diagonal; rows stored before path_length existed: cells - 1 (4-connected, bumps counted)
    ("path_length", "REAL", lambda r: (float(r["path_length"]) if r.get("path_length") is not None
                                       else float(max(r["path_cells"] - 1, 0)))),
    ("shortest_path_length", "INTEGER", lambda r: r["shortest"]),
    ("excess_path_length", "INTEGER", lambda r: r["excess"]),
    ("randomness", "REAL", lambda r: r["randomness"]),
    ("estimate", "INTEGER", lambda r: r["estimate"] + 1),
    ("episode", "INTEGER", lambda r: r["episode"]),
    ("planner_calls", "INTEGER", lambda r: r["planner_calls"]),
    ("planner_failures", "INTEGER", lambda r: r["planner_failures"]),
    ("fallback_steps", "INTEGER", lambda r: r["fallback_steps"]),
    ("plan_time", "REAL", lambda r: r["plan_time_s"]),
    ("model_time", "REAL", lambda r: r["model_time_s"]),
)

SUCCESS_STATUS = "reached goal"


def token(value: Any, fallback: str = "unknown") -> str:
    """A value as one whitespace-free token."""
    out = re.sub(r"\s+", "_", str(value).strip())
    return out or fallback


def one_line(value: str) -> str:
    return re.sub(r"[\r\n]+", " ", value).strip() or "unnamed"


def status_of(row: dict[str, Any]) -> str:
    if row["success"]:
        return SUCCESS_STATUS
    return (row["terminated"] or "step-cap").replace("-", " ").replace("|", "/")


def _value(v: Any) -> str:
    if v is None:
        return "nan"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def render(run: RunData) -> str:
    """The log text for a loaded run."""
    info = run.run_info or {}
    env = info.get("environment") or {}
    by_cond: dict[str, list[dict[str, Any]]] = {c: [] for c in run.ids}
    for r in run.rows:
        by_cond.setdefault(r["condition"], []).append(r)
    statuses = [SUCCESS_STATUS] + sorted({status_of(r) for r in run.rows} - {SUCCESS_STATUS})
    version = (env.get("versions") or {}).get("prism-plan") or "0.0.0"
    started = info.get("started")
    date = time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(started if started else time.time()))
    total = info.get("wall_time_s") or sum(r["wall_time_s"] for r in run.rows)
    runs_per = {len(v) for v in by_cond.values()}
    proto = run.config.protocol
    exp_props = (("max_steps", "INTEGER", run.config.navigation.max_steps),
                 ("estimates", "INTEGER", proto.estimates),
                 ("episodes_per_level", "INTEGER", proto.episodes_per_level),
                 ("randomness_levels", "VARCHAR(256)", token(",".join(f"{x:g}" for x in proto.randomness_levels))),
                 ("grid_size", "INTEGER", run.config.world.size))
    cpu = (f"processor {env.get('processor', 'unknown')}, {env.get('cpus', '?')} CPUs, "
           f"python {env.get('python', '?')}")
    setup = "\n".join(line for line in run.config_text.splitlines() if not line.startswith("|>>>"))
    lines = [
        f"prism-plan version {token(version)}",
        f"Experiment {token('prism-plan_' + run.run_dir.resolve().name)}",
        f"{len(exp_props)} experiment properties",
        *(f"{name} {typ} = {value}" for name, typ, value in exp_props),
        f"Running on {token(env.get('platform') or env.get('machine'))}",
        f"Starting at {date}",
        "<<<|", setup, "|>>>",
        "<<<|", cpu, "|>>>",
        f"{proto.seed} is the random seed",
        f"{run.config.navigation.planner_time_limit_s:g} seconds per run",
        "0 MB per run",
        *([f"{runs_per.pop()} runs per planner"] if len(runs_per) == 1 else []),
        f"{total:.3f} seconds spent to collect the data",
        "1 enum types",
        "|".join(["status", *statuses]),
        f"{len(by_cond)} planners",
    ]
    info_by_id = {c["condition"]: c for c in run.conditions}
    for cond, rows in by_cond.items():
        c = info_by_id.get(cond, {})
        common = [f"world_model = {one_line(str(c.get('world_model', '?')))}",
                  f"decision = {one_line(str(c.get('decision', '?')))}",
                  f"kind = {one_line(str(c.get('kind', '?')))}"]
        lines += [one_line(cond), f"{len(common)} common properties", *common,
                  f"{len(RUN_PROPERTIES)} properties for each run",
                  *(f"{name} {typ}" for name, typ, _ in RUN_PROPERTIES),
                  f"{len(rows)} runs"]
        for r in rows:
            values = [statuses.index(status_of(r)) if get is None else get(r) for _, _, get in RUN_PROPERTIES]
            lines.append("".join(f"{_value(v)}; " for v in values))
        lines.append(".")
    return "\n".join(lines) + "\n"


def write_benchmark_log(run: RunData, path: Path | None = None, compress: bool = False) -> Path:
    """Write RUN_DIR/ompl-benchmark.log (``.log.gz`` when ``compress``; or ``path``) and return its path.

    Only the variant written is kept: a stale copy in the other form is removed.
    """
    if path is None:
        path = run.run_dir / (LOG_NAME + ".gz" if compress else LOG_NAME)
        other = run.run_dir / (LOG_NAME if compress else LOG_NAME + ".gz")
        if other.is_file():
            other.unlink()
    text = render(run)
    if compress:
        atomic_write_bytes(path, gzip.compress(text.encode("utf-8"), compresslevel=9, mtime=0))
    else:
        atomic_write_text(path, text)
    return path
