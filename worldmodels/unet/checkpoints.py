"""U-Net checkpoints: safetensors weights (loading never runs code) beside a JSON sidecar.

``seed-<k>.safetensors`` holds the network's float32 weights; ``seed-<k>.json``
the architecture (input channels, width, depth), the training configuration,
the steps done, CPU and wall seconds, the loss curve and the weights' SHA-256.
A resumable training state (weights, Adam moments, counters) is a separate
``state-seed-<k>.pt`` in the run folder; it never ships.  Every write is atomic.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load as st_load
from safetensors.torch import save as st_save

from prism_plan.errors import interrupted
from prism_plan.files import CheckpointError as _CoreCheckpointError
from prism_plan.files import atomic_write_bytes, package_version, read_sidecar, write_json
from worldmodels.unet.network import UNet

FORMAT = "prism-plan-unet/1"
STATE_FORMAT = "prism-plan-unet-train-state/1"
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "checkpoints" / "unet"


class CheckpointError(_CoreCheckpointError):
    """A U-Net checkpoint is missing, corrupt, or does not fit the configuration."""


def checkpoint_path(directory: str | Path, seed: int) -> Path:
    return Path(directory) / f"seed-{int(seed)}.safetensors"


def state_path(directory: str | Path, seed: int) -> Path:
    return Path(directory) / f"state-seed-{int(seed)}.pt"


def save_checkpoint(path: str | Path, net: UNet, meta: dict[str, Any]) -> Path:
    """Write the weights and the sidecar (weights first, so a sidecar always has its weights)."""
    path = Path(path)
    blob = st_save({k: v.detach().to("cpu", torch.float32).contiguous() for k, v in net.state_dict().items()},
                   metadata={"format": FORMAT})
    meta = dict(meta, format=FORMAT, package_version=package_version(), in_channels=net.in_channels,
                width=net.width, depth=net.depth, weights_sha256=hashlib.sha256(blob).hexdigest())
    atomic_write_bytes(path, blob)
    write_json(path.with_suffix(".json"), meta)
    return path


def load_checkpoint(path: str | Path, in_channels: int | None = None) -> tuple[UNet, dict[str, Any], str]:
    """(network in eval mode, sidecar, SHA-256 of the weights file); CheckpointError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"U-Net checkpoint {str(path)!r} does not exist; train one with "
                              "`prism-plan train unet --seeds 1-5`")
    try:
        meta = read_sidecar(path.with_suffix(".json"), what="U-Net checkpoint", fmt=FORMAT)
    except _CoreCheckpointError as exc:
        raise CheckpointError(str(exc)) from None
    blob = path.read_bytes()
    sha = hashlib.sha256(blob).hexdigest()
    if sha != meta.get("weights_sha256"):
        raise CheckpointError(f"U-Net checkpoint {str(path)!r} does not match its sidecar (SHA-256 differs)")
    if in_channels is not None and meta.get("in_channels") != in_channels:
        raise CheckpointError(f"U-Net checkpoint {str(path)!r} takes {meta.get('in_channels')} input channels, "
                              f"this configuration encodes {in_channels} (check sensors.lidar)")
    try:
        tensors = st_load(blob)
        net = UNet(int(meta["in_channels"]), int(meta["width"]), int(meta["depth"]))
        net.load_state_dict(tensors)
    except (SafetensorError, KeyError, TypeError, ValueError, RuntimeError) as exc:
        if interrupted(exc):  # Ctrl-C that torch swallowed mid-load: not a corrupt file
            raise KeyboardInterrupt from None
        raise CheckpointError(f"U-Net checkpoint {str(path)!r} does not fit its sidecar's network: {exc}") from None
    return net.eval(), meta, sha


def save_state(path: str | Path, state: dict[str, Any]) -> None:
    buf = io.BytesIO()
    torch.save(dict(state, format=STATE_FORMAT), buf)
    atomic_write_bytes(Path(path), buf.getvalue())


def load_state(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no U-Net training state at {str(path)!r} to resume from")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure means a corrupt file
        raise CheckpointError(f"U-Net training state {str(path)!r} is corrupt: {exc}") from None
    if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
        raise CheckpointError(f"{str(path)!r} is not a U-Net training state")
    return state
