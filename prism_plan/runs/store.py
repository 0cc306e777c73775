"""The results database: one SQLite file per run folder, one row per episode.

Rows are written as units of work finish, each unit in one transaction, so a
run killed at any moment (SIGKILL included) leaves only whole episodes behind
and a rerun with the same folder resumes where it stopped.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from prism_plan.errors import UserError


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode as the database stores it; its fields generate the ``episodes`` table.

    ``path`` and ``failure_reasons`` are stored as JSON text, ``success`` as 0/1.
    """

    condition: str
    estimate: int
    randomness: float
    episode: int
    world_seed: int
    agent_seed: int
    success: bool
    steps: int
    steps_all: int            # steps as the paper's all-episode mean counts them (failures: the cap)
    shortest: int             # BFS shortest path on the true world
    excess: int | None        # steps - shortest, successes only
    planned_steps: int
    fallback_steps: int
    policy_steps: int
    planner_calls: int
    planner_failures: int
    failure_reasons: dict     # stored reason key -> count (see prism_plan.episodes.outcomes)
    resamples_adopted: int
    bumps: int
    terminated: str
    plan_time_s: float
    model_time_s: float
    wall_time_s: float
    path: list                # [[row, col], ...] from start to the last cell
    path_length: float | None = None  # length travelled: 1 per straight move, √2 per diagonal, 0 per bump

    def as_row(self) -> dict[str, Any]:
        """The record as a plain dict (shallow: ``dataclasses.asdict`` would deep-copy the path)."""
        return {name: getattr(self, name) for name in EPISODE_COLUMNS}


KEY_COLUMNS = ("condition", "estimate", "randomness", "episode")
_SQL_TYPES = {"str": "TEXT", "int": "INTEGER", "float": "REAL", "bool": "INTEGER", "dict": "TEXT", "list": "TEXT"}


def _column_sql(f: Any) -> str:
    optional = "None" in str(f.type)
    base = _SQL_TYPES[str(f.type).split("|")[0].strip()]
    return f"    {f.name:<18}{base}{'' if optional else ' NOT NULL'}"


EPISODE_COLUMNS = tuple(f.name for f in fields(EpisodeRecord))

#: Bumped whenever a table changes; ``PRAGMA user_version`` holds it.  Version 1 is the
#: unversioned schema of prism-plan 0.1 before this field (same tables; migrated by stamping);
#: version 3 added ``path_length`` (older rows keep NULL there).
SCHEMA_VERSION = 3
#: Nullable columns added since version 1: an older database gets them (NULL) when opened.
ADDED_COLUMNS = {"path_length": "REAL"}

SCHEMA = f"""
CREATE TABLE IF NOT EXISTS meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS conditions (
    condition            TEXT PRIMARY KEY,
    world_model          TEXT NOT NULL,
    decision             TEXT NOT NULL,
    kind                 TEXT NOT NULL,      -- 'planner' or 'policy'
    world_model_estimate INTEGER,            -- fixed world-model estimate (DQN+GAN), else NULL
    info                 TEXT NOT NULL DEFAULT '{{}}'
);
CREATE TABLE IF NOT EXISTS episodes (
{("," + chr(10)).join(_column_sql(f) for f in fields(EpisodeRecord))},
    PRIMARY KEY ({", ".join(KEY_COLUMNS)})
);
CREATE TABLE IF NOT EXISTS provenance (
    condition   TEXT    NOT NULL,
    estimate    INTEGER NOT NULL,
    fingerprint TEXT    NOT NULL,       -- sha256 of detail: what the plug-ins were built from
    detail      TEXT    NOT NULL,       -- JSON {{"world_model": {{...}}, "decision": {{...}}, "code": {{...}}}}
    PRIMARY KEY (condition, estimate)
);
"""

DB_NAME = "results.sqlite"


class ResultsStore:
    """A run folder's results database."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._db = sqlite3.connect(self.path, timeout=60.0)
        self._db.row_factory = sqlite3.Row
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._migrate()

    def _migrate(self) -> None:
        """Create the tables, or check and upgrade an older database; refuse a newer or foreign one."""
        version = self._db.execute("PRAGMA user_version").fetchone()[0]
        if version > SCHEMA_VERSION:
            raise UserError(f"{str(self.path)!r} was written by a newer prism-plan (schema {version}; this one "
                            f"reads up to {SCHEMA_VERSION}); upgrade prism-plan to read it")
        tables = {r[0] for r in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if "episodes" in tables:
            have = [r[1] for r in self._db.execute("PRAGMA table_info(episodes)")]
            missing = [c for c in EPISODE_COLUMNS if c not in have and c not in ADDED_COLUMNS]
            if missing:
                raise UserError(f"{str(self.path)!r} has an episodes table without the columns "
                                f"{', '.join(missing)}; it is not a results database this prism-plan can read")
            with self._db:  # version 2 -> 3: the columns added since, NULL in old rows
                for column, sql_type in ADDED_COLUMNS.items():
                    if column not in have:
                        self._db.execute(f"ALTER TABLE episodes ADD COLUMN {column} {sql_type}")
        self._db.executescript(SCHEMA)
        if version < SCHEMA_VERSION:
            with self._db:  # version 1 -> 2: same tables; stamp the version
                self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    @classmethod
    def open_existing(cls, path: str | Path) -> ResultsStore:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no results database at {str(path)!r}")
        try:
            return cls(path)
        except sqlite3.DatabaseError as exc:
            raise UserError(f"{str(path)!r} is not a prism-plan results database: {exc}") from None

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- metadata -----------------------------------------------------------
    def get_meta(self, key: str) -> Any:
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else json.loads(row["value"])

    def set_meta(self, key: str, value: Any) -> None:
        with self._db:
            self._db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)",
                             (key, json.dumps(value, sort_keys=True)))

    def add_condition(self, condition: str, world_model: str, decision: str, kind: str,
                      world_model_estimate: int | None, info: dict | None = None) -> None:
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO conditions VALUES (?, ?, ?, ?, ?, ?)",
                (condition, world_model, decision, kind, world_model_estimate, json.dumps(info or {})))

    def conditions(self) -> list[dict[str, Any]]:
        rows = self._db.execute("SELECT * FROM conditions ORDER BY rowid").fetchall()
        return [dict(r) | {"info": json.loads(r["info"])} for r in rows]

    # -- provenance: which checkpoints (etc.) a condition's episodes came from ----------
    def provenance(self, condition: str, estimate: int) -> tuple[str, dict[str, Any]] | None:
        row = self._db.execute("SELECT fingerprint, detail FROM provenance WHERE condition = ? AND estimate = ?",
                               (condition, estimate)).fetchone()
        return None if row is None else (row["fingerprint"], json.loads(row["detail"]))

    def all_provenance(self) -> dict[str, dict[int, dict[str, Any]]]:
        out: dict[str, dict[int, dict[str, Any]]] = {}
        for row in self._db.execute("SELECT * FROM provenance ORDER BY condition, estimate"):
            out.setdefault(row["condition"], {})[row["estimate"]] = json.loads(row["detail"])
        return out

    def set_provenance(self, condition: str, estimate: int, fingerprint: str, detail: dict[str, Any]) -> None:
        with self._db:
            self._db.execute("INSERT OR REPLACE INTO provenance VALUES (?, ?, ?, ?)",
                             (condition, estimate, fingerprint, json.dumps(detail, sort_keys=True)))

    def discard(self, condition: str, estimate: int) -> int:
        """Delete one condition estimate's episodes and provenance (one transaction); returns rows deleted."""
        with self._db:
            cur = self._db.execute("DELETE FROM episodes WHERE condition = ? AND estimate = ?",
                                   (condition, estimate))
            self._db.execute("DELETE FROM provenance WHERE condition = ? AND estimate = ?", (condition, estimate))
        return cur.rowcount

    def count_estimate(self, condition: str, estimate: int) -> int:
        return self._db.execute("SELECT COUNT(*) FROM episodes WHERE condition = ? AND estimate = ?",
                                (condition, estimate)).fetchone()[0]

    # -- episodes -----------------------------------------------------------
    def write_episodes(self, rows: Iterable[dict[str, Any] | EpisodeRecord]) -> int:
        """Insert rows in one transaction; rows already present are kept as they are."""
        values = [tuple(_db_value(getattr(row, c) if isinstance(row, EpisodeRecord) else row[c])
                        for c in EPISODE_COLUMNS) for row in rows]
        with self._db:
            cur = self._db.executemany(
                f"INSERT OR IGNORE INTO episodes ({', '.join(EPISODE_COLUMNS)}) "
                f"VALUES ({', '.join('?' * len(EPISODE_COLUMNS))})", values)
        return cur.rowcount

    def done_episodes(self, condition: str, estimate: int, randomness: float) -> set[int]:
        rows = self._db.execute(
            "SELECT episode FROM episodes WHERE condition = ? AND estimate = ? AND randomness = ?",
            (condition, estimate, float(randomness)))
        return {r[0] for r in rows}

    def count(self, condition: str | None = None) -> int:
        if condition is None:
            return self._db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
        return self._db.execute("SELECT COUNT(*) FROM episodes WHERE condition = ?",
                                (condition,)).fetchone()[0]

    def episodes(self, condition: str | None = None) -> Iterator[dict[str, Any]]:
        sql = "SELECT * FROM episodes"
        args: tuple = ()
        if condition is not None:
            sql += " WHERE condition = ?"
            args = (condition,)
        sql += " ORDER BY condition, estimate, randomness, episode"
        for row in self._db.execute(sql, args):
            out = dict(row)
            out["path"] = json.loads(out["path"])
            out["failure_reasons"] = json.loads(out["failure_reasons"])
            out["success"] = bool(out["success"])
            yield out


    def episode_summaries(self) -> list[dict[str, Any]]:
        """Every episode row without its path, with the path's cell count as ``path_cells``.

        Decoding every row's JSON path dominates reading a paper-size run; a report
        needs only the lengths for all rows and the paths of the few episodes it draws.
        """
        columns = [c for c in EPISODE_COLUMNS if c != "path"]
        order = "ORDER BY condition, estimate, randomness, episode"
        try:
            cursor = self._db.execute(f"SELECT {', '.join(columns)}, json_array_length(path) FROM episodes {order}")
        except sqlite3.OperationalError:  # an SQLite without JSON1: count the cells' opening brackets
            cursor = self._db.execute(f"SELECT {', '.join(columns)}, "
                                      f"length(path) - length(replace(path, '[', '')) - 1 FROM episodes {order}")
        rows = []
        for values in cursor:
            row = dict(zip(columns, values))
            row["path_cells"] = values[-1]
            row["success"] = bool(row["success"])
            reasons = row["failure_reasons"]
            row["failure_reasons"] = {} if reasons == "{}" else json.loads(reasons)
            rows.append(row)
        return rows

    def episode_path(self, condition: str, estimate: int, randomness: float, episode: int) -> list[list[int]]:
        """One stored episode's path, [[row, col], ...] from the start ([] when it is not stored)."""
        found = self._db.execute("SELECT path FROM episodes WHERE condition = ? AND estimate = ? AND "
                                 "randomness = ? AND episode = ?",
                                 (condition, estimate, float(randomness), episode)).fetchone()
        return json.loads(found[0]) if found else []


def _db_value(value: Any) -> Any:
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    if isinstance(value, bool):
        return int(value)
    return value
