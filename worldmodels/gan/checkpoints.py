"""GAN checkpoints: safetensors weights (loading never runs code) plus a JSON sidecar.

Two kinds:

* a *generator checkpoint* ``seed-<k>.safetensors`` + ``seed-<k>.json`` — all
  inference needs (the shipped ones live in ``worldmodels/checkpoints/gan/``);
* a *training state* ``state.safetensors`` + ``state.json`` in a run folder —
  both networks and both Adam states of every seed of an ensemble, the epoch
  and batch counters and the loss history, enough to resume exactly.

Every write goes to a temporary file in the same folder and is moved into
place with ``os.replace`` (weights first, sidecar last), so a crash mid-write
never leaves a corrupt checkpoint.  Wrong shapes, unreadable files and missing
files raise :class:`CheckpointError` (a ``ValueError``) naming the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from prism_plan.errors import interrupted
from prism_plan.files import CheckpointError as _CoreCheckpointError
from prism_plan.files import atomic_write, package_version, read_sidecar
from prism_plan.files import write_json as _write_json

FORMAT = "prism-plan-gan-generator/1"
STATE_FORMAT = "prism-plan-gan-train-state/1"
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "checkpoints" / "gan"


class CheckpointError(_CoreCheckpointError):
    """A GAN checkpoint is missing, unreadable or does not fit the configuration."""


def _atomic(path: Path, write) -> None:
    atomic_write(path, write)


def write_json(path: Path, data: dict[str, Any]) -> None:
    _write_json(path, data)


def write_tensors(path: Path, tensors: dict[str, torch.Tensor]) -> None:
    data = {k: v.detach().contiguous().cpu() for k, v in tensors.items()}
    _atomic(Path(path), lambda tmp: save_file(data, tmp))


def read_tensors(path: Path) -> dict[str, torch.Tensor]:
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint file {str(path)!r} does not exist")
    try:
        return load_file(str(path))
    except (SafetensorError, OSError, ValueError, RuntimeError) as exc:
        if interrupted(exc):  # Ctrl-C that torch swallowed mid-load: not a corrupt file
            raise KeyboardInterrupt from None
        raise CheckpointError(f"checkpoint file {str(path)!r} is corrupt or not a safetensors file: {exc}") from None


def read_json(path: Path) -> dict[str, Any]:
    try:
        return read_sidecar(path, what="GAN checkpoint")
    except _CoreCheckpointError as exc:
        raise CheckpointError(str(exc)) from None


def generator_path(directory: str | Path, seed: int) -> Path:
    return Path(directory) / f"seed-{int(seed)}.safetensors"


def save_generator(path: str | Path, params: dict[str, torch.Tensor], meta: dict[str, Any]) -> None:
    """Write ``params`` and the sidecar ``path.with_suffix('.json')`` atomically."""
    path = Path(path)
    write_tensors(path, params)
    write_json(path.with_suffix(".json"), {"format": FORMAT, "package_version": package_version(), **meta})


def load_generator(path: str | Path, expected: dict[str, tuple[int, ...]]) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Weights and sidecar; every tensor's name and shape must match ``expected``."""
    path = Path(path)
    tensors = read_tensors(path)
    meta = read_json(path.with_suffix(".json"))
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"{str(path)!r}: sidecar format {meta.get('format')!r}, expected {FORMAT!r}")
    missing = sorted(set(expected) - set(tensors))
    extra = sorted(set(tensors) - set(expected))
    if missing or extra:
        raise CheckpointError(f"{str(path)!r}: tensors {sorted(tensors)} do not match the generator's "
                              f"{sorted(expected)} (missing {missing}, unexpected {extra})")
    for name, shape in expected.items():
        if tuple(tensors[name].shape) != tuple(shape):
            raise CheckpointError(
                f"{str(path)!r}: tensor {name} has shape {tuple(tensors[name].shape)}, this configuration "
                f"needs {tuple(shape)} (check sensors.lidar and world.size against the checkpoint's "
                f"in_channels={meta.get('in_channels')}, size={meta.get('size')})")
        if tensors[name].dtype != torch.float32:
            raise CheckpointError(f"{str(path)!r}: tensor {name} is {tensors[name].dtype}, expected float32")
    return tensors, meta
