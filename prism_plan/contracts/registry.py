"""Plug-in discovery through Python entry points.

Built-in planners, world models and policies register exactly like third-party
ones, in ``[project.entry-points."prism_plan.<kind>"]`` of a ``pyproject.toml``.
Discovery reads only the entry-point metadata; a plug-in's module is imported
the first time it is used, and cached.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from importlib import metadata
from typing import Any

from prism_plan.errors import UserError

GROUPS = {
    "planner": "prism_plan.planners",
    "worldmodel": "prism_plan.worldmodels",
    "policy": "prism_plan.policies",
    #: A world source: ``rooms = "prism_plan.core.sources:RoomsWorlds"`` is ``[world] source = "rooms"``.
    "world": "prism_plan.worlds",
    #: A plug-in's configuration section: ``gan = "worldmodels.gan.config:GANConfig"`` is ``[gan]``.
    "config_section": "prism_plan.config_sections",
    #: A plug-in's sub-command: ``"train.gan" = "module:command"`` is ``prism-plan train gan``.
    "command": "prism_plan.commands",
}


class PluginError(UserError):
    """A plug-in name is unknown, registered twice, or fails to load."""


@dataclass(frozen=True)
class PluginInfo:
    kind: str
    name: str
    target: str          # "module:attribute"
    distribution: str    # the installed distribution that registered it


def _distribution_name(ep: metadata.EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    return dist.metadata["Name"] if dist is not None else "<unknown distribution>"


@cache
def discover(kind: str) -> dict[str, PluginInfo]:
    """Every registered plug-in of ``kind``, by name; duplicates are an error."""
    if kind not in GROUPS:
        raise PluginError(f"unknown plug-in kind {kind!r}; known kinds: {', '.join(GROUPS)}")
    found: dict[str, PluginInfo] = {}
    for ep in metadata.entry_points(group=GROUPS[kind]):
        info = PluginInfo(kind, ep.name, ep.value, _distribution_name(ep))
        previous = found.get(ep.name)
        if previous is not None and previous.target != info.target:
            raise PluginError(
                f"{kind} {ep.name!r} is registered twice: by {previous.distribution} "
                f"({previous.target}) and by {info.distribution} ({info.target}); "
                "uninstall one or rename its entry point"
            )
        found[ep.name] = info
    return dict(sorted(found.items()))


def names(kind: str) -> list[str]:
    return list(discover(kind))


def resolve(kind: str, name: str) -> PluginInfo:
    known = discover(kind)
    if name not in known:
        listed = ", ".join(known) or "none"
        raise PluginError(f"unknown {kind} {name!r}; known: {listed}")
    return known[name]


@cache
def load(kind: str, name: str) -> Any:
    """Import and return the object an entry point names (cached)."""
    info = resolve(kind, name)
    ep = metadata.EntryPoint(name=info.name, value=info.target, group=GROUPS[kind])
    try:
        return ep.load()
    except Exception as exc:  # a broken plug-in must say which one it is
        raise PluginError(f"{kind} {name!r} ({info.target}, from {info.distribution}) failed to load: {exc}") from exc


def load_failure(kind: str, name: str) -> str | None:
    """None if the plug-in loads, else the one-line reason it does not (for listings and skips)."""
    try:
        load(kind, name)
    except PluginError as exc:
        cause = exc.__cause__
        return f"{type(cause).__name__}: {str(cause).splitlines()[0] if str(cause) else ''}".rstrip(": ") \
            if cause is not None else str(exc).splitlines()[0]
    return None


def clear_cache() -> None:
    """Forget discovered and loaded plug-ins (after installing one at run time)."""
    discover.cache_clear()
    load.cache_clear()
