"""Everything a report shows, read from a run folder: the results database first.

The database is the source of truth: metrics are recomputed from its episode
rows with :func:`prism_plan.metrics.summary.summarise`, so a report never disagrees with
the stored episodes.  A published folder without its database (reports/paper:
the database is too big to ship) is read from summary.json instead, with the
example episodes from examples.json, which every report with a database writes.
run.json and worldmodel-eval.json are optional extras.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from prism_plan.runs.config import Config, ConfigError, load_config
from prism_plan.runs.worlds import largest_cap
from prism_plan.metrics.summary import level_key, summarise
from prism_plan.reporting.paper_values import PAPER_NAMES
from prism_plan.runs.folder import CONFIG_NAME, RUN_INFO_NAME, SUMMARY_NAME, RunFolderError, require_run
from prism_plan.runs.store import DB_NAME, ResultsStore

WORLDMODEL_EVAL_NAME = "worldmodel-eval.json"
#: The episodes a report draws, with what the pictures need: a folder without its
#: database (a published one) still draws the same examples.
EXAMPLES_NAME = "examples.json"


@dataclass
class RunData:
    """One run folder, loaded."""

    run_dir: Path
    config: Config
    #: Rows of the conditions table, paper conditions first (in the paper's order).
    conditions: list[dict[str, Any]]
    #: Every episode row, as ResultsStore.episodes() yields them but with "path_cells"
    #: (the path's length in cells) instead of the path: see :func:`read_episodes`.
    rows: list[dict[str, Any]]
    #: metrics.summarise(rows, cap): {condition: {"overall", "by_randomness", ...}}.
    summary: dict[str, Any]
    levels: list[float]
    run_info: dict[str, Any] | None
    worldmodel_eval: dict[str, Any] | None
    config_text: str
    #: ResultsStore.all_provenance(): condition -> estimate -> what its plug-ins were built from.
    provenance: dict[str, dict[int, dict[str, Any]]] = field(default_factory=dict)
    #: False for a folder read from summary.json alone (``rows`` is then empty).
    has_database: bool = True
    #: examples.json's rows (with their "path") when the folder has no database, else None.
    examples: list[dict[str, Any]] | None = None

    @property
    def n_episodes(self) -> int:
        """Stored episodes: the database's rows, or the summary's episode counts."""
        if self.has_database:
            return len(self.rows)
        return sum(int((s.get("diagnostics") or {}).get("episodes", 0)) for s in self.summary.values())

    @property
    def ids(self) -> list[str]:
        return [c["condition"] for c in self.conditions]

    def by_level(self, condition: str, level: float) -> dict[str, Any] | None:
        return self.summary.get(condition, {}).get("by_randomness", {}).get(level_key(level))

    def overall(self, condition: str) -> dict[str, Any] | None:
        return self.summary.get(condition, {}).get("overall")

    def label(self, condition: str) -> str:
        """:func:`label` where this run plays the paper's worlds; elsewhere the condition id alone
        (the paper's method names belong to its worlds)."""
        from prism_plan.runs import worlds as world_source

        return label(condition) if world_source.compares_to_paper(self.config) else condition


def label(condition: str) -> str:
    """A reader's name for a condition: the paper's method name where it has one."""
    paper = PAPER_NAMES.get(condition)
    return f"{paper} ({condition})" if paper else condition


def _read_json(path: Path) -> dict[str, Any] | None:
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    return data if isinstance(data, dict) else None


def read_episodes(db_path: Path) -> list[dict[str, Any]]:
    """Every episode row without decoding its path (see :meth:`ResultsStore.episode_summaries`)."""
    with ResultsStore.open_existing(db_path) as store:
        return store.episode_summaries()


def episode_path(run: RunData, row: dict[str, Any]) -> list[list[int]]:
    """One stored episode's path, [[row, col], ...] from the start."""
    if "path" in row:  # an examples.json row carries its path
        return [list(p) for p in row["path"]]
    if not run.has_database:
        return []
    with ResultsStore.open_existing(run.run_dir / DB_NAME) as store:
        return store.episode_path(row["condition"], row["estimate"], row["randomness"], row["episode"])


def _sort_conditions(table: list[dict[str, Any]]) -> None:
    paper_order = list(PAPER_NAMES)
    table.sort(key=lambda c: (paper_order.index(c["condition"]) if c["condition"] in PAPER_NAMES
                              else len(paper_order)))


def _load_published(run_dir: Path) -> RunData:
    """A folder with summary.json, config.toml and (optionally) examples.json but no database."""
    summary = _read_json(run_dir / SUMMARY_NAME)
    config_path = run_dir / CONFIG_NAME
    if summary is None or not isinstance(summary.get("conditions"), dict) or not config_path.is_file():
        raise RunFolderError(f"{str(run_dir)!r} is not a run folder: it has no {DB_NAME} "
                             f"(nor a {SUMMARY_NAME} and {CONFIG_NAME} to report from)")
    try:
        config = load_config("paper", config_path)
    except ConfigError as exc:
        raise RunFolderError(f"{str(run_dir)!r}: {exc}") from None
    conditions = summary["conditions"]
    info = summary.get("condition_info") or {}
    table = [info.get(c) or {"condition": c, "world_model": "?", "decision": "?", "kind": "?",
                             "world_model_estimate": None, "info": {}} for c in conditions]
    _sort_conditions(table)
    levels = sorted({float(k) for s in conditions.values() for k in s.get("by_randomness", {})} or
                    {float(x) for x in config.protocol.randomness_levels})
    provenance = {c: {int(e): d for e, d in per.items()} for c, per in (summary.get("provenance") or {}).items()}
    examples = _read_json(run_dir / EXAMPLES_NAME)
    return RunData(
        run_dir=run_dir, config=config, conditions=table, rows=[], summary=conditions, levels=levels,
        run_info=_read_json(run_dir / RUN_INFO_NAME),
        worldmodel_eval=_read_json(run_dir / WORLDMODEL_EVAL_NAME),
        config_text=config_path.read_text(encoding="utf-8"), provenance=provenance,
        has_database=False, examples=list(examples.get("episodes") or []) if examples else [],
    )


def load_run(run_dir: Path) -> RunData:
    """Read a run folder (RunFolderError if it is not one).

    Without results.sqlite, a folder with summary.json and config.toml is read
    from those (see :func:`_load_published`).
    """
    run_dir = Path(run_dir)
    if run_dir.is_dir() and not (run_dir / DB_NAME).exists() and (run_dir / SUMMARY_NAME).is_file():
        return _load_published(run_dir)
    store, config = require_run(run_dir)
    try:
        table = store.conditions()
        provenance = store.all_provenance()
    finally:
        store.close()
    rows = read_episodes(run_dir / DB_NAME)
    known = {c["condition"] for c in table}
    # Episodes of a condition missing from the conditions table still count.
    for cond in dict.fromkeys(r["condition"] for r in rows):
        if cond not in known:
            table.append({"condition": cond, "world_model": "?", "decision": "?", "kind": "?",
                          "world_model_estimate": None, "info": {}})
            known.add(cond)
    _sort_conditions(table)
    levels = sorted({float(r["randomness"]) for r in rows} or
                    {float(x) for x in config.protocol.randomness_levels})
    config_path = run_dir / CONFIG_NAME
    return RunData(
        run_dir=run_dir, config=config, conditions=table, rows=rows,
        summary=summarise(rows, largest_cap(config)), levels=levels,
        run_info=_read_json(run_dir / RUN_INFO_NAME),
        worldmodel_eval=_read_json(run_dir / WORLDMODEL_EVAL_NAME),
        config_text=config_path.read_text(encoding="utf-8") if config_path.is_file() else "",
        provenance=provenance,
    )
