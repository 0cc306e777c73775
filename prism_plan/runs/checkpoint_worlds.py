"""What a learned checkpoint was trained on, what a run tests it on, and refusing a test on training worlds.

A sidecar written by ``prism-plan train unet --worlds FAMILY[,...] --size N``
records under ``worlds`` the families, the size, the split and each family's
seed range (:class:`worldmodels.unet.family_data.FamilyData`).  A sidecar of the
paper's generator records ``world`` (the generator's settings) and ``base_seed``.

What :func:`leaks` can and cannot check, by what the sidecars record:

* **Family worlds.**  A family run plays the family's test split (``tune``:
  validation), never its train split, so a checkpoint whose sidecar says
  ``split = "train"`` cannot meet its own training worlds: this holds by
  construction.  A sidecar recording another split of the run's family
  (say a model trained on ``test``) is refused.
* **The paper's generator.**  Evaluation case (level, episode) is drawn from
  ``world_seed(base seed, level, episode)``; a sidecar whose ``worlds.seed_ranges``
  holds ``generated`` (or ``paper``) lists the protocol base seeds whose worlds it
  trained on, and a run whose base seed falls in that range is refused.  The
  shipped paper checkpoints record no such range: their trainer draws every batch
  from the ``unet-train`` stream (``derive_seed(base, "unet-train", k, "batch",
  step)``), a different stream from the protocol's ``world`` stream, so they never
  saw an evaluation world (up to a 64-bit hash collision) -- but no sidecar field
  says so, and nothing is checked for them.
* **MovingAI maps.**  A sidecar listing ``worlds.maps`` (file names, or records
  with ``name`` and ``sha256``) is refused on a run of one of those maps (by name
  or by content).  No trainer of this project trains on maps yet, so no shipped
  sidecar lists any.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from prism_plan.errors import UserError
from prism_plan.files import resolve_portable


class TrainedOnTestWorlds(UserError):
    """A checkpoint would be evaluated on the seeds or maps it was trained on."""


def trained_on(sidecar: Mapping[str, Any]) -> str:
    """One line: the distribution a checkpoint was trained on, from its sidecar."""
    worlds = sidecar.get("worlds")
    if isinstance(worlds, Mapping) and worlds.get("families"):
        size = worlds.get("size")
        ranges = worlds.get("seed_ranges") or {}
        seeds = "; ".join(f"{f} seeds {lo:,}-{hi - 1:,}" for f, (lo, hi) in ranges.items()) if ranges else ""
        goal = "goal given" if worlds.get("goal_known") else "goal to find"
        return (f"{'+'.join(worlds['families'])} {size}x{size}, {worlds.get('split', '?')} split"
                f"{f' ({seeds})' if seeds else ''}, {goal}")
    world = sidecar.get("world") or (sidecar.get("config") or {}).get("world") or {}
    if world:
        size = world.get("size", "?")
        return (f"the paper's generator {size}x{size} (open_prob {world.get('open_prob', '?')}), batches from the "
                f"unet-train stream of base seed {sidecar.get('base_seed', '?')} (no seed range recorded)")
    return "not recorded in the sidecar"


def tested_on(config: Any) -> str:
    """One line: the distribution a run tests on."""
    world, protocol = config.world, config.protocol
    if world.source == "generated":
        return (f"the paper's generator {world.size}x{world.size} (open_prob {world.open_prob}), "
                f"{protocol.split} split, protocol seed {protocol.seed}")
    if world.source == "movingai":
        return f"MovingAI map {Path(world.map).name or '?'}"
    split = "test" if protocol.split == "test" else "validation"
    goal = "goal given" if getattr(world, "family_goal_known", False) else "goal to find"
    return f"{world.source} {world.size}x{world.size}, {split} split, {goal}"


def in_distribution(sidecar: Mapping[str, Any], config: Any) -> bool:
    """Whether the run's worlds are of the kind (and size) the checkpoint was trained on."""
    world = config.world
    worlds = sidecar.get("worlds")
    if isinstance(worlds, Mapping) and worlds.get("families"):
        return world.source in worlds["families"] and int(world.size) == int(worlds.get("size") or -1)
    trained = sidecar.get("world") or (sidecar.get("config") or {}).get("world") or {}
    return world.source == "generated" and bool(trained) and trained.get("size") == world.size


def _map_ids(path: Path) -> set[str]:
    ids = {path.name}
    if path.is_file():
        ids.add(hashlib.sha256(path.read_bytes()).hexdigest())
    return ids


def leaks(sidecar: Mapping[str, Any], config: Any) -> str | None:
    """Why ``config``'s evaluation worlds include the checkpoint's training worlds (None: they do not)."""
    from prism_plan.core.sources import TUNE_SEED_OFFSET

    world, protocol = config.world, config.protocol
    worlds = sidecar.get("worlds") if isinstance(sidecar.get("worlds"), Mapping) else {}
    ranges = worlds.get("seed_ranges") or {}
    if world.source == "generated":
        base = protocol.seed if protocol.split == "test" else TUNE_SEED_OFFSET + protocol.seed
        for key in ("generated", "paper"):
            if key in ranges:
                lo, hi = (int(x) for x in ranges[key])
                if lo <= base < hi:
                    return (f"it was trained on the paper generator's worlds of protocol base seeds {lo}-{hi - 1}, "
                            f"and this run plays base seed {base}")
        return None
    if world.source == "movingai":
        run_map = Path(world.map)
        ids = _map_ids(run_map)
        for entry in worlds.get("maps") or ():
            names = {entry} if isinstance(entry, str) else {entry.get("name"), entry.get("sha256")}
            if ids & {n for n in names if n}:
                return f"its sidecar lists the map {run_map.name} among its training maps"
        return None
    families = worlds.get("families") or ()
    played = "test" if protocol.split == "test" else "validation"
    if world.source in families and worlds.get("split") == played and int(worlds.get("size") or -1) == world.size:
        return f"it was trained on the {world.source} family's {played} split, which this run plays"
    return None


def _sidecars(records: Iterable[Mapping[str, Any]]) -> dict[str, str]:
    out: dict[str, str] = {}
    for detail in records:
        for part in ("world_model", "decision"):
            rec = detail.get(part) or {}
            if rec.get("checkpoint"):
                out.setdefault(rec.get("sidecar") or rec["checkpoint"].rsplit(".", 1)[0] + ".json", rec["checkpoint"])
    return out


def check(records: Iterable[Mapping[str, Any]], config: Any) -> None:
    """Refuse (:class:`TrainedOnTestWorlds`, one line) a run whose checkpoints were trained on its worlds."""
    for side, checkpoint in _sidecars(records).items():
        path = resolve_portable(side)
        if path is None or not path.is_file():
            continue
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(data, Mapping) and (why := leaks(data, config)):
            raise TrainedOnTestWorlds(f"checkpoint {checkpoint} cannot be evaluated here: {why}; "
                                      "evaluate on other seeds or maps, or train on other ones")


__all__ = ["TrainedOnTestWorlds", "check", "in_distribution", "leaks", "tested_on", "trained_on"]
