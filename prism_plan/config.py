"""The run configuration: one frozen dataclass per concern, the paper's values as defaults.

A configuration is built from a profile (``paper``, the default, is the
paper's protocol; ``quick`` and ``smoke`` shrink budgets) and then from a TOML
file whose tables are the sections below, e.g.::

    [protocol]
    episodes_per_level = 50
    [sensors]
    lidar = true

Unknown sections or keys, wrong types and out-of-range values are errors that
name the key and what is accepted.
"""

from __future__ import annotations

import tomllib
import typing
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from planners.dqn.config import DQNConfig
from planners.ompl_config import OMPLConfig
from prism_plan.navigation import NavigationConfig
from prism_plan.sensing import SensorConfig
from prism_plan.tiles import TraversalCosts
from prism_plan.worlds import WorldConfig
from worldmodels.gan.config import GANConfig


class ConfigError(ValueError):
    """A configuration file or value is wrong; the message says what and what is accepted."""


PAPER_LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)


@dataclass(frozen=True)
class ProtocolConfig:
    """The evaluation protocol; defaults are the paper's (Experimental Protocols)."""

    randomness_levels: tuple[float, ...] = PAPER_LEVELS
    """Goal-randomness levels (paper: 0, 0.25, 0.5, 0.75, 1)."""
    episodes_per_level: int = 200
    """Episodes per randomness level and estimate (paper: 200)."""
    estimates: int = 5
    """Estimates per condition: checkpoints for learned models, realizations otherwise (paper: 5)."""
    seed: int = 0
    """Base seed from which every world, agent and training seed is derived."""
    chunk_size: int = 25
    """Episodes per unit of work (and per database commit)."""


@dataclass(frozen=True)
class Config:
    """Everything a run depends on.  Written, resolved, into every run folder."""

    world: WorldConfig = field(default_factory=WorldConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    costs: TraversalCosts = field(default_factory=TraversalCosts)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    protocol: ProtocolConfig = field(default_factory=ProtocolConfig)
    gan: GANConfig = field(default_factory=GANConfig)
    dqn: DQNConfig = field(default_factory=DQNConfig)
    ompl: OMPLConfig = field(default_factory=OMPLConfig)


PROFILES: dict[str, dict[str, dict[str, Any]]] = {
    "paper": {},
    "quick": {
        "protocol": {"episodes_per_level": 40, "estimates": 5},
        "gan": {"epochs": 150},
        "dqn": {"episodes": 300},
    },
    "smoke": {
        "protocol": {"episodes_per_level": 4, "estimates": 2, "chunk_size": 4},
        "gan": {"epochs": 2, "initial_samples": 64, "refresh_samples": 32, "refresh_every": 1,
                "checkpoint_every": 1},
        "dqn": {"episodes": 3, "max_steps": 30, "learning_starts": 16, "batch_size": 8},
    },
}


_RANGES: dict[tuple[str, str], tuple[float | None, float | None]] = {
    ("world", "size"): (3, 256),
    ("world", "deviation_prob"): (0.0, 1.0),
    ("world", "path_slippery_prob"): (0.0, 1.0),
    ("world", "open_prob"): (0.0, 1.0),
    ("world", "open_slippery_prob"): (0.0, 1.0),
    ("sensors", "radius"): (0.0, None),
    ("sensors", "noise_sd"): (0.0, None),
    ("navigation", "max_steps"): (1, None),
    ("navigation", "history"): (0, None),
    ("navigation", "backtrack_resamples"): (0, None),
    ("navigation", "planner_time_limit_s"): (0.0, None),
    ("protocol", "randomness_levels"): (0.0, 1.0),
    ("protocol", "episodes_per_level"): (1, None),
    ("protocol", "estimates"): (1, None),
    ("protocol", "seed"): (0, None),
    ("protocol", "chunk_size"): (1, None),
}


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _coerce(section: str, key: str, value: Any, tp: Any) -> Any:
    where = f"{section}.{key}"
    origin = typing.get_origin(tp)
    if origin is tuple:
        (inner, *_rest) = typing.get_args(tp)
        if not isinstance(value, (list, tuple)) or not value:
            raise ConfigError(f"{where} must be a non-empty list of {_type_name(inner)}, got {value!r}")
        return tuple(_coerce(section, key, v, inner) for v in value)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} must be a number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {value!r}")
        return value
    return value


def _check_range(section: str, key: str, value: Any) -> None:
    lo, hi = _RANGES.get((section, key), (None, None))
    values = value if isinstance(value, tuple) else (value,)
    for v in values:
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            if (lo is not None and v < lo) or (hi is not None and v > hi):
                accepted = f"[{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
                raise ConfigError(f"{section}.{key} = {value!r} is out of range; accepted: {accepted}")


def apply_overrides(config: Config, overrides: dict[str, Any], source: str = "config") -> Config:
    """A new Config with ``{section: {key: value}}`` applied, fully validated."""
    if not isinstance(overrides, dict):
        raise ConfigError(f"{source}: expected tables of settings, got {type(overrides).__name__}")
    sections = {f.name: f for f in fields(Config)}
    changes = {}
    for section, table in overrides.items():
        if section not in sections:
            raise ConfigError(f"{source}: unknown section [{section}]; known: {', '.join(sections)}")
        if not isinstance(table, dict):
            raise ConfigError(f"{source}: [{section}] must be a table of settings, got {table!r}")
        current = getattr(config, section)
        hints = typing.get_type_hints(type(current))
        known = {f.name for f in fields(current)}
        updates = {}
        for key, value in table.items():
            if key not in known:
                raise ConfigError(f"{source}: unknown key {section}.{key}; known keys: {', '.join(sorted(known))}")
            coerced = _coerce(section, key, value, hints[key])
            _check_range(section, key, coerced)
            updates[key] = coerced
        try:
            changes[section] = replace(current, **updates)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{source}: [{section}] {exc}") from None
    return replace(config, **changes)


def load_config(profile: str = "paper", path: str | Path | None = None,
                overrides: dict[str, Any] | None = None) -> Config:
    """The resolved configuration: defaults, then the profile, then the file, then overrides."""
    if profile not in PROFILES:
        raise ConfigError(f"unknown profile {profile!r}; known profiles: {', '.join(PROFILES)}")
    config = apply_overrides(Config(), PROFILES[profile], f"profile {profile!r}")
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"config file {str(path)!r} does not exist")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"config file {str(path)!r} is not valid TOML: {exc}") from None
        config = apply_overrides(config, data, str(path))
    if overrides:
        config = apply_overrides(config, overrides)
    return config


def to_dict(config: Any) -> dict[str, Any]:
    """A plain, TOML/JSON-serialisable dict (tuples become lists)."""
    def plain(v: Any) -> Any:
        if isinstance(v, tuple):
            return [plain(x) for x in v]
        return v
    return {f.name: ({g.name: plain(getattr(getattr(config, f.name), g.name))
                      for g in fields(getattr(config, f.name))})
            for f in fields(config)}


def from_dict(data: dict[str, Any]) -> Config:
    return apply_overrides(Config(), data, "stored configuration")


def to_toml(config: Config) -> str:
    """The configuration as TOML text that :func:`load_config` reads back."""
    lines = []
    for section, table in to_dict(config).items():
        lines.append(f"[{section}]")
        for key, value in table.items():
            lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


__all__ = [
    "PROFILES",
    "Config",
    "ConfigError",
    "ProtocolConfig",
    "apply_overrides",
    "from_dict",
    "load_config",
    "to_dict",
    "to_toml",
]
