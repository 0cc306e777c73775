"""The run configuration: one frozen dataclass per concern, the paper's values as defaults.

A configuration is built from a profile (``paper``, the default, is the
paper's protocol; ``quick`` and ``smoke`` shrink budgets) and then from a TOML
file whose tables are the sections below, e.g.::

    [protocol]
    episodes_per_level = 50
    [sensors]
    lidar = true

The core owns the sections ``world``, ``sensors``, ``costs``, ``navigation``,
``protocol`` and ``harness``.  Plug-ins declare their own sections through the
entry-point group ``prism_plan.config_sections`` (``gan = "worldmodels.gan.config:GANConfig"``):
a frozen dataclass whose defaults are the plug-in's, with optional class
attributes ``RANGES`` (``{field: (low, high)}``) and ``PROFILES``
(``{"quick": {field: value}}``).  This module imports no plug-in package.

Unknown sections or keys, wrong types and out-of-range values are errors that
name the key and what is accepted.
"""

from __future__ import annotations

import tomllib
import typing
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from functools import cache
from pathlib import Path
from typing import Any

from prism_plan.contracts import registry
from prism_plan.errors import UserError
from prism_plan.core.sensing import SensorConfig
from prism_plan.core.settings import (
    AUTO_STEPS,
    PAPER_LEVELS,
    HarnessConfig,
    NavigationConfig,
    ProtocolConfig,
    auto_step_cap,
)
from prism_plan.core.tiles import TraversalCosts
from prism_plan.core.worlds import WorldConfig


class ConfigError(UserError):
    """A configuration file or value is wrong; the message says what and what is accepted."""


#: The core's sections, in the order they are written.
CORE_SECTIONS: dict[str, type] = {
    "world": WorldConfig,
    "sensors": SensorConfig,
    "costs": TraversalCosts,
    "navigation": NavigationConfig,
    "protocol": ProtocolConfig,
    "harness": HarnessConfig,
}

#: Settings that say how a run is executed, not what it computes: a run folder may be
#: resumed with other values.
NOT_IDENTITY = {("harness", "executor"), ("protocol", "chunk_size")}


@cache
def plugin_section_types() -> dict[str, type]:
    """Every configuration section a plug-in declares, by section name (loaded once).

    A section whose plug-in fails to import is left out with a warning that names it;
    ``prism-plan list`` shows the failure.
    """
    out: dict[str, type] = {}
    for name in registry.names("config_section"):
        if name in CORE_SECTIONS:
            raise registry.PluginError(
                f"configuration section [{name}] of {registry.resolve('config_section', name).distribution} "
                "clashes with a core section; rename its entry point")
        try:
            out[name] = registry.load("config_section", name)
        except registry.PluginError as exc:
            warnings.warn(f"{exc}; its [{name}] settings are unavailable", stacklevel=2)
    return out


def _default_plugin_sections() -> dict[str, Any]:
    return {name: cls() for name, cls in plugin_section_types().items()}


@dataclass(frozen=True)
class Config:
    """Everything a run depends on.  Written, resolved, into every run folder.

    Plug-in sections are read with :meth:`section` (or as attributes:
    ``config.gan``); change one with :meth:`with_section`.
    """

    world: WorldConfig = field(default_factory=WorldConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    costs: TraversalCosts = field(default_factory=TraversalCosts)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    protocol: ProtocolConfig = field(default_factory=ProtocolConfig)
    harness: HarnessConfig = field(default_factory=HarnessConfig)
    plugins: Mapping[str, Any] = field(default_factory=_default_plugin_sections)
    """Plug-in sections by name (dataclass instances; a stored section whose plug-in is gone stays a dict)."""

    def section(self, name: str) -> Any:
        """A section by name, core or plug-in."""
        if name in CORE_SECTIONS:
            return getattr(self, name)
        try:
            return self.plugins[name]
        except KeyError:
            known = ", ".join([*CORE_SECTIONS, *self.plugins])
            raise ConfigError(f"no configuration section [{name}]; known: {known}") from None

    def with_section(self, name: str, value: Any) -> Config:
        """A copy with section ``name`` replaced by ``value``."""
        if name in CORE_SECTIONS:
            return replace(self, **{name: value})
        return replace(self, plugins={**self.plugins, name: value})

    def __getattr__(self, name: str) -> Any:
        # Only reached when normal lookup fails: plug-in sections read as attributes.
        plugins = self.__dict__.get("plugins")
        if plugins is not None and name in plugins:
            return plugins[name]
        raise AttributeError(f"{type(self).__name__!s} has no section or attribute {name!r}")

    def section_names(self) -> list[str]:
        return [*CORE_SECTIONS, *sorted(self.plugins)]


#: Profiles of the core sections; plug-in sections add theirs through their ``PROFILES``.
CORE_PROFILES: dict[str, dict[str, dict[str, Any]]] = {
    "paper": {},
    # Every condition, five estimates, 10 episodes per estimate and level (250 per condition). Measured
    # on 62 of the 68 conditions: median standard error of overall success 0.4 points, of steps 0.5.
    "quick": {
        "protocol": {"episodes_per_level": 10, "estimates": 5},
    },
    "smoke": {
        "protocol": {"episodes_per_level": 4, "estimates": 2, "chunk_size": 4},
    },
}
PROFILE_NAMES = tuple(CORE_PROFILES)


def profile_overrides(profile: str) -> dict[str, dict[str, Any]]:
    """The settings a profile changes: the core's, then each plug-in section's ``PROFILES``."""
    if profile not in CORE_PROFILES:
        raise ConfigError(f"unknown profile {profile!r}; known profiles: {', '.join(CORE_PROFILES)}")
    out = {section: dict(table) for section, table in CORE_PROFILES[profile].items()}
    for name, cls in plugin_section_types().items():
        table = getattr(cls, "PROFILES", {}).get(profile)
        if table:
            out[name] = dict(table)
    return out


_RANGES: dict[tuple[str, str], tuple[float | None, float | None]] = {
    ("world", "size"): (3, 256),
    ("world", "deviation_prob"): (0.0, 1.0),
    ("world", "path_slippery_prob"): (0.0, 1.0),
    ("world", "open_prob"): (0.0, 1.0),
    ("world", "open_slippery_prob"): (0.0, 1.0),
    ("world", "scenario_cap_factor"): (1.0, None),
    ("world", "scenario_cap_extra"): (0, None),
    ("sensors", "radius"): (0.0, None),
    ("sensors", "noise_sd"): (0.0, None),
    ("navigation", "max_steps"): (0, None),  # 0: auto (H x W), resolved by load_config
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


def _check_range(section: str, key: str, value: Any, section_type: type) -> None:
    plugin_ranges = getattr(section_type, "RANGES", None) or {}
    lo, hi = _RANGES.get((section, key), plugin_ranges.get(key, (None, None)))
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
    sections = config.section_names()
    for section, table in overrides.items():
        if section not in sections:
            raise ConfigError(f"{source}: unknown section [{section}]; known: {', '.join(sections)}")
        if not isinstance(table, dict):
            raise ConfigError(f"{source}: [{section}] must be a table of settings, got {table!r}")
        current = config.section(section)
        if isinstance(current, dict):  # a stored section whose plug-in is not installed: kept as it is
            config = config.with_section(section, {**current, **table})
            continue
        hints = typing.get_type_hints(type(current))
        known = {f.name for f in fields(current)}
        updates = {}
        for key, value in table.items():
            if key not in known:
                raise ConfigError(f"{source}: unknown key {section}.{key}; known keys: {', '.join(sorted(known))}")
            coerced = _coerce(section, key, value, hints[key])
            _check_range(section, key, coerced, type(current))
            updates[key] = coerced
        try:
            config = config.with_section(section, replace(current, **updates))
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{source}: [{section}] {exc}") from None
    return config


def load_config(profile: str = "paper", path: str | Path | None = None,
                overrides: dict[str, Any] | None = None) -> Config:
    """The resolved configuration: defaults, then the profile, then the file, then overrides."""
    config = apply_overrides(Config(), profile_overrides(profile), f"profile {profile!r}")
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"config file {str(path)!r} does not exist")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"config file {str(path)!r} is not valid TOML: {exc}") from None
        # [world] map and scenarios are read relative to the file
        from prism_plan.core.sources import resolve_paths

        config = apply_overrides(config, resolve_paths(data, path.parent), str(path))
    if overrides:
        config = apply_overrides(config, overrides)
    check_world_source(config)
    return resolve_step_cap(config)


def check_world_source(config: Config) -> None:
    """``[world] source`` names a registered world source, and ``[protocol] split`` a split."""
    known = sorted(registry.names("world"))
    if config.world.source not in known:
        raise ConfigError(f"world.source = {config.world.source!r} is not a registered world source; "
                          f"known: {', '.join(known)}")
    from prism_plan.core.sources import SPLITS

    if config.protocol.split not in SPLITS:
        raise ConfigError(f"protocol.split = {config.protocol.split!r}; accepted: {', '.join(SPLITS)}")


def resolve_step_cap(config: Config) -> Config:
    """``navigation.max_steps = 0`` (auto) replaced by the cap of ``world.size`` (H x W).

    Done once, after every override, so that a run folder stores the number it ran
    with: on 10x10 auto is the paper's 100 and the stored configuration is the paper's.
    """
    nav = config.navigation
    if nav.max_steps != AUTO_STEPS:
        return config
    size = config.world.size
    return config.with_section("navigation", replace(nav, max_steps=auto_step_cap(size, size)))


def _plain(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def section_dict(section: Any) -> dict[str, Any]:
    """One section as a plain dict (tuples become lists)."""
    if isinstance(section, dict):
        return {k: _plain(v) for k, v in section.items()}
    return {g.name: _plain(getattr(section, g.name)) for g in fields(section)}


def to_dict(config: Config) -> dict[str, Any]:
    """A plain, TOML/JSON-serialisable dict of every section (tuples become lists)."""
    return {name: section_dict(config.section(name)) for name in config.section_names()}


def from_dict(data: dict[str, Any]) -> Config:
    """A configuration from :func:`to_dict`'s output.

    Sections of plug-ins that are no longer installed are kept as plain tables,
    so an old run folder can still be read and reported.
    """
    config = Config()
    unknown = {k: v for k, v in data.items() if k not in config.section_names() and isinstance(v, dict)}
    if unknown:
        config = replace(config, plugins={**config.plugins, **{k: dict(v) for k, v in unknown.items()}})
    return apply_overrides(config, data, "stored configuration")


def identity_differences(stored: dict[str, Any], current: dict[str, Any]) -> list[str]:
    """The settings in which two configurations differ in what they compute.

    A section or key missing from ``stored`` (added to the software since) counts
    only when its current value is not the default; settings in :data:`NOT_IDENTITY`
    never count.
    """
    defaults = to_dict(Config())
    changed = []
    for section, table in current.items():
        for key, value in table.items():
            if (section, key) in NOT_IDENTITY:
                continue
            if section in stored and key in stored[section]:
                if stored[section][key] != value:
                    changed.append(f"{section}.{key}")
            elif defaults.get(section, {}).get(key, value) != value:
                changed.append(f"{section}.{key}")
    for section, table in stored.items():
        for key in table:
            if (section, key) not in NOT_IDENTITY and key not in current.get(section, {}):
                changed.append(f"{section}.{key}")
    return sorted(changed)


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
    "CORE_SECTIONS",
    "PAPER_LEVELS",
    "PROFILE_NAMES",
    "Config",
    "ConfigError",
    "HarnessConfig",
    "ProtocolConfig",
    "identity_differences",
    "profile_overrides",
    "apply_overrides",
    "from_dict",
    "load_config",
    "to_dict",
    "to_toml",
]
