"""Which plug-ins can run on a run's worlds: refused before any episode, with the reason.

Three declared hooks (:data:`prism_plan.contracts.interfaces.HOOKS`) say what a plug-in
can run on, read from the registered class before it is built; absent, a
plug-in runs anywhere except on 8-connected grids:

* ``supports_size``: a classmethod ``(config, height, width) -> bool`` (see
  :mod:`prism_plan.contracts.gridsize`; a network sized for the grid of its checkpoints
  says no to any other); absent, any shape.
* ``world_sources``: the ``[world] source`` values it runs on (a model of the
  paper's generator declares ``("generated",)``); ``None``, any source.
* ``connectivities``: the grid connectivities it accepts, default ``(4,)``: a
  planner or policy that does not declare 8 is refused on 8-connected grids.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

from prism_plan.contracts import gridsize, registry
from prism_plan.errors import UserError
from prism_plan.contracts.interfaces import hook
from prism_plan.runs import worlds as world_source

KIND_NAMES = {"worldmodel": "world model", "planner": "planner", "policy": "policy"}


def _shape(shape: Sequence[int]) -> str:
    """``(rows, cols)`` as MovingAI writes sizes: width x height."""
    return f"{shape[1]}x{shape[0]}"


def refusal(kind: str, name: str, config: Any) -> str | None:
    """Why plug-in ``name`` of ``kind`` cannot run on this configuration's worlds, or None when it can."""
    cls = registry.load(kind, name)
    what = f"{KIND_NAMES.get(kind, kind)} {name!r}"
    world = config.world
    sources = hook(cls, "world_sources")
    if sources is not None and world.source not in tuple(sources):
        note = hook(cls, "world_sources_note")
        return (f"{what} runs only on world source(s) {', '.join(map(str, sources))}, not "
                f"[world] source = {world.source!r}" + (f": {note}" if note else ""))
    shape = world_source.world_source(config).shape
    if not gridsize.supports(kind, name, config, *shape):
        where = (f"the map {world_source.describe(config)['map']}" if world_source.is_fixed_map(config)
                 else f"world.size = {config.world.size}")
        return (f"{what} does not run on {_shape(shape)} grids ({where}): it is tied to another grid size "
                "(its supports_size hook says no, e.g. a network sized for the grid of its checkpoints)")
    if kind in ("planner", "policy"):
        accepted_conn = tuple(int(c) for c in hook(cls, "connectivities"))
        if world.connectivity not in accepted_conn:
            return (f"{what} supports connectivity {' and '.join(map(str, accepted_conn))} only, not "
                    f"[world] connectivity = {world.connectivity}")
    return None


def refusals(conditions: Iterable[Any], config: Any) -> dict[tuple[str, str], str]:
    """Every refused plug-in of the conditions, ``(kind, name) -> reason``, in first-seen order."""
    out: dict[tuple[str, str], str] = {}
    seen: set[tuple[str, str]] = set()
    for c in conditions:
        for key in (("worldmodel", c.world_model), (c.kind, c.decision)):
            if key in seen:
                continue
            seen.add(key)
            reason = refusal(*key, config)
            if reason is not None:
                out[key] = reason
    return out


def refused_conditions(conditions: Iterable[Any], refused: dict[tuple[str, str], str]) -> list[Any]:
    """The conditions that use a refused plug-in."""
    return [c for c in conditions
            if ("worldmodel", c.world_model) in refused or (c.kind, c.decision) in refused]


def runnable(conditions: Sequence[Any], config: Any, named: dict[str, Sequence[str]],
             warn: Callable[[str], Any]) -> list[Any]:
    """The conditions whose plug-ins can run on the configured worlds.

    ``named`` maps a kind ("worldmodel", "planner", "policy") to the names the
    user gave.  A refused plug-in the user named is a :class:`UserError` (one
    line: each one and why; a named policy also answers for the world model it
    reads); one that is only there by default is skipped with one ``warn`` line.
    """
    refused = refusals(conditions, config)  # reads a fixed map's files: a broken one is one line here
    hard = [reason for (kind, name), reason in refused.items() if name in named.get(kind, ())]
    hard += [f"policy {c.decision!r} (it reads the {reason})" for c in conditions
             if c.kind == "policy" and c.decision in named.get("policy", ())
             and (reason := refused.get(("worldmodel", c.world_model)))]
    if hard:
        raise UserError("cannot run on these worlds: " + "; ".join(dict.fromkeys(hard))
                        + "; leave it out of --world-models/--planners/--policies")
    skipped = refused_conditions(conditions, refused)
    for reason in refused.values():
        warn(f"warning: skipping {reason}")
    left = [c for c in conditions if c not in skipped]
    if not left:
        raise UserError("no condition can run on these worlds: " + "; ".join(refused.values()))
    return left
