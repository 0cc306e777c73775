"""Whether a run's checkpoints were trained for the run's worlds: a warning each, or an error.

A learned plug-in is only measured fairly on the worlds it was trained for.  Its
sidecar records them: the generator's parameters and the grid size (``world``),
the sensor (``sensors``) and the randomness levels (``levels``; a DQN sidecar
keeps all three under ``config``).  A shape check already refuses a network
sized for another grid; this module catches what loads fine but means something
else: a GAN trained on ``open_prob = 0.3`` run on ``0.25``, a sensor of another
radius, an 8-connected run of a checkpoint trained on 4-connected worlds.

The records read are the run's provenance (:func:`prism_plan.runs.harness.provenance`),
which name each plug-in's checkpoint and sidecar, so any plug-in that records its
checkpoint with :func:`prism_plan.files.checkpoint_provenance` is checked.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import fields
from typing import Any

from prism_plan.errors import UserError
from prism_plan.files import resolve_portable

#: World fields the generator reads (source-independent fields such as the map file are not training settings).
GENERATOR_FIELDS = ("size", "deviation_prob", "path_slippery_prob", "open_prob", "open_slippery_prob",
                    "deviations", "goal_anywhere_at_full_randomness")
#: The connectivity a sidecar without one was trained on: the trainers predate 8-connected grids.
UNRECORDED_CONNECTIVITY = 4


class CheckpointMismatch(UserError):
    """``compare --strict``: a checkpoint was trained for other worlds than the run's."""


def _trained_for(sidecar: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any], list[float] | None]:
    """(world, sensors, levels) a sidecar records, wherever its family keeps them."""
    config = sidecar.get("config") if isinstance(sidecar.get("config"), Mapping) else {}
    world = sidecar.get("world") or config.get("world") or {}
    sensors = sidecar.get("sensors") or config.get("sensors") or {}
    levels = sidecar.get("levels")
    if levels is None:
        levels = next((sec.get("randomness_levels") for sec in config.values()
                       if isinstance(sec, Mapping) and "randomness_levels" in sec), None)
    return dict(world), dict(sensors), None if levels is None else [float(x) for x in levels]


def sidecar_mismatches(sidecar: Mapping[str, Any], config: Any) -> list[str]:
    """Each setting where the sidecar's training worlds differ from ``config``'s, as "what: trained X, run Y"."""
    world, sensors, levels = _trained_for(sidecar)
    run_world = config.world
    out = []
    generated = getattr(run_world, "source", "generated") == "generated"
    # A fixed map's grid is not the generator's: its shape is the supports_size hook's to check.
    for name in GENERATOR_FIELDS if generated else ():
        if name in world and world[name] != getattr(run_world, name):
            out.append(f"world.{name}: trained {world[name]!r}, run {getattr(run_world, name)!r}")
    trained_conn = world.get("connectivity", UNRECORDED_CONNECTIVITY)
    if trained_conn != run_world.connectivity:
        note = "" if "connectivity" in world else " (not recorded: the trainers then knew only 4)"
        out.append(f"world.connectivity: trained {trained_conn!r}{note}, run {run_world.connectivity!r}")
    for f in fields(config.sensors):
        if f.name in sensors and sensors[f.name] != getattr(config.sensors, f.name):
            out.append(f"sensors.{f.name}: trained {sensors[f.name]!r}, run {getattr(config.sensors, f.name)!r}")
    if levels is not None and generated:
        unseen = [lv for lv in config.protocol.randomness_levels if float(lv) not in levels]
        if unseen:
            out.append(f"protocol.randomness_levels: trained on {levels}, run has {unseen} besides")
    return out


def _sidecars(records: Iterable[Mapping[str, Any]]) -> dict[str, str]:
    """{sidecar as recorded: checkpoint as recorded} over the plug-in records of provenance details."""
    out: dict[str, str] = {}
    for detail in records:
        for part in ("world_model", "decision"):
            rec = detail.get(part) or {}
            checkpoint = rec.get("checkpoint")
            if not checkpoint:
                continue
            side = rec.get("sidecar") or (checkpoint.rsplit(".", 1)[0] + ".json")
            out.setdefault(side, checkpoint)
    return out


def mismatches(records: Iterable[Mapping[str, Any]], config: Any) -> list[str]:
    """One line per checkpoint trained for other worlds, from provenance details
    (``{"world_model": {...}, "decision": {...}}`` each, as :func:`prism_plan.runs.harness.provenance`
    or ``ResultsStore.all_provenance()`` give them)."""
    lines = []
    for side, checkpoint in _sidecars(records).items():
        path = resolve_portable(side)
        if path is None or not path.is_file():
            continue  # a missing sidecar is the loader's error to raise, not this check's
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(data, Mapping) and (diff := sidecar_mismatches(data, config)):
            lines.append(f"checkpoint {checkpoint} was trained for other worlds than this run's: " + "; ".join(diff))
    return lines


def check(records: Iterable[Mapping[str, Any]], config: Any, *, strict: bool, warn: Any) -> None:
    """Warn once per mismatching checkpoint; with ``strict``, raise :class:`CheckpointMismatch` instead."""
    lines = mismatches(records, config)
    if lines and strict:
        raise CheckpointMismatch("--strict: " + " | ".join(lines)
                                 + "; train checkpoints for these worlds, or run without --strict")
    for line in lines:
        warn(f"warning: {line}")
