"""Which U-Net checkpoints a run loads: ``[unet] checkpoints = "paper" | "general" | FAMILY | FOLDER``.

A model is worth something only on worlds whose structure it learned, so a run
on a world family should load the checkpoints trained on that family.  The
shipped checkpoints live under ``worldmodels/checkpoints/unet/``:

* ``paper`` -- the top folder itself: trained on the paper's 10 x 10 generator;
* ``<family>`` -- ``<family>-<size>/`` (e.g. ``rooms-32/``) or ``<family>/``:
  trained on that family's train split (``prism-plan train unet --worlds rooms``);
* ``general`` -- ``general-<size>/`` or ``general/``: trained on the union of families.

A selection that names no shipped set is a folder (relative to the working
directory, or absolute) of ``seed-<k>.safetensors``.  Empty (the default)
follows the run's world source: in-family where a shipped set for that family
exists, else ``general`` where it exists, else ``paper``.  The paper's
generator always gets ``paper`` by default, so its rows never move.
``unet.checkpoint_dir`` (the older setting) still names a folder and wins when set.
"""

from __future__ import annotations

import re
from pathlib import Path

from worldmodels.unet.checkpoints import SHIPPED_DIR, CheckpointError

PAPER, GENERAL = "paper", "general"
_SIZED = re.compile(r"^(?P<name>[a-z][a-z0-9_]*)-(?P<size>\d+)$")


def _has_checkpoints(folder: Path) -> bool:
    return folder.is_dir() and any(folder.glob("seed-*.safetensors"))


def shipped(root: Path = SHIPPED_DIR) -> dict[str, list[Path]]:
    """{selection name: its shipped folders, the unsized one last} for every shipped set under ``root``."""
    out: dict[str, list[Path]] = {}
    if _has_checkpoints(root):
        out[PAPER] = [root]
    if root.is_dir():
        for sub in sorted(p for p in root.iterdir() if _has_checkpoints(p)):
            m = _SIZED.match(sub.name)
            name = m.group("name") if m else sub.name
            out.setdefault(name, []).append(sub)
    for folders in out.values():
        folders.sort(key=lambda p: (_SIZED.match(p.name) is None, p.name))
    return out


def _pick(folders: list[Path], size: int) -> Path:
    """The folder trained at the run's size, else the first sized one, else the unsized one."""
    exact = [p for p in folders if p.name.endswith(f"-{size}")]
    return (exact or folders)[0]


def describe_shipped(root: Path = SHIPPED_DIR) -> str:
    """"paper (worldmodels/checkpoints/unet), rooms (rooms-32)" -- what a selection may name."""
    sets = shipped(root)
    return ", ".join(f"{name} ({', '.join(p.name if p != root else 'worldmodels/checkpoints/unet' for p in folders)})"
                     for name, folders in sets.items()) or "none"


def default_selection(source: str, root: Path = SHIPPED_DIR) -> str:
    """The selection an empty ``unet.checkpoints`` means on ``[world] source = source``."""
    if source == "generated":
        return PAPER
    sets = shipped(root)
    if source in sets and source not in (PAPER, GENERAL):
        return source
    return GENERAL if GENERAL in sets else PAPER


def resolve(selection: str, source: str, size: int, root: Path = SHIPPED_DIR) -> Path:
    """The folder of ``seed-<k>.safetensors`` that ``selection`` names for a run on ``source`` at ``size``."""
    name = selection.strip() or default_selection(source, root)
    sets = shipped(root)
    if name in sets:
        return _pick(sets[name], size) if name != PAPER else root
    folder = Path(name).expanduser()
    if _has_checkpoints(folder):
        return folder
    what = ("is not a folder of seed-<k>.safetensors" if folder.is_dir()
            else "names no shipped set and no folder")
    raise CheckpointError(f"unet.checkpoints = {name!r} {what}; shipped: {describe_shipped(root)}; "
                          "or a folder of seed-<k>.safetensors (prism-plan train unet --worlds FAMILY --out DIR)")


def checkpoint_folder(config: object) -> Path:
    """The folder a root ``Config``'s ``unet`` loads from (``checkpoint_dir`` first, then ``checkpoints``)."""
    from worldmodels.unet.config import unet_config

    cfg = unet_config(config)
    if cfg.checkpoint_dir:
        return Path(cfg.checkpoint_dir)
    world = config.world  # type: ignore[attr-defined]
    return resolve(cfg.checkpoints, world.source, int(world.size))


__all__ = ["GENERAL", "PAPER", "checkpoint_folder", "default_selection", "describe_shipped", "resolve", "shipped"]
