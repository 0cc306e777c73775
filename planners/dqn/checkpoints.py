"""DQN checkpoints: safetensors weights + a JSON sidecar, and resumable training states.

A checkpoint is ``<input>-seed-<k>.safetensors`` (the online network's
weights, half precision when shipped) beside ``<input>-seed-<k>.json`` (the
configuration, seed, episodes done, the training curve, and the weights'
SHA-256).  Training states (optimizer, replay buffer, RNG, target network)
live outside the package, under ``runs/``.  Every write is atomic (a temporary
file, then a rename), so an interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load as st_load
from safetensors.torch import save as st_save

from planners.dqn.network import INPUTS, QNetwork
from prism_plan.errors import interrupted
from prism_plan.files import CheckpointError as _CoreCheckpointError
from prism_plan.files import atomic_write_bytes
from prism_plan.files import read_sidecar as _read_sidecar

FORMAT = "prism-plan-dqn-1"
#: Where the shipped checkpoints live (inside the installed package).
DEFAULT_DIR = Path(__file__).resolve().parent.parent / "checkpoints" / "dqn"


class CheckpointError(_CoreCheckpointError):
    """A DQN checkpoint is missing, unreadable or does not fit the configuration."""


def checkpoint_path(directory: str | Path, input_kind: str, seed: int) -> Path:
    if input_kind not in INPUTS:
        raise CheckpointError(f"DQN input must be one of {', '.join(INPUTS)}, got {input_kind!r}")
    return Path(directory) / f"{input_kind}-seed-{int(seed)}.safetensors"


def sidecar_path(path: str | Path) -> Path:
    return Path(path).with_suffix(".json")


def save_checkpoint(path: str | Path, net: QNetwork, meta: dict[str, Any],
                    dtype: torch.dtype = torch.float16) -> Path:
    """Write the weights (cast to ``dtype``) and the sidecar; returns the weights path."""
    path = Path(path)
    tensors = {k: v.detach().to("cpu", dtype).contiguous() for k, v in net.state_dict().items()}
    blob = st_save(tensors, metadata={"format": FORMAT})
    meta = dict(meta, format=FORMAT, dtype=str(dtype).removeprefix("torch."),
                size=net.size, weights_sha256=hashlib.sha256(blob).hexdigest())
    atomic_write_bytes(path, blob)
    atomic_write_bytes(sidecar_path(path), (json.dumps(meta, indent=1) + "\n").encode("utf-8"))
    return path


def read_sidecar(path: str | Path) -> dict[str, Any]:
    try:
        return _read_sidecar(sidecar_path(path), what="DQN checkpoint", fmt=FORMAT,
                             hint="train with `prism-plan train dqn` or restore the .json beside the weights")
    except _CoreCheckpointError as exc:
        raise CheckpointError(str(exc)) from None


def load_checkpoint(path: str | Path) -> tuple[QNetwork, dict[str, Any]]:
    """The network (fp32, eval mode) and its sidecar; :class:`CheckpointError` if anything is wrong."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"DQN checkpoint {str(path)!r} does not exist; train it with "
                              "`prism-plan train dqn --input memory|no-memory --seeds 1-5`")
    meta = read_sidecar(path)
    blob = path.read_bytes()
    if hashlib.sha256(blob).hexdigest() != meta.get("weights_sha256"):
        raise CheckpointError(f"DQN checkpoint {str(path)!r} is corrupt or does not match its "
                              "sidecar (SHA-256 differs); retrain or restore both files")
    try:
        tensors = st_load(blob)
    except (SafetensorError, ValueError, RuntimeError) as exc:
        if interrupted(exc):  # Ctrl-C that torch swallowed mid-load: not a corrupt file
            raise KeyboardInterrupt from None
        raise CheckpointError(f"DQN checkpoint {str(path)!r} is not a readable safetensors file: {exc}") from None
    size = meta.get("size", 10)
    if not isinstance(size, int) or size < 1:
        raise CheckpointError(f"DQN checkpoint sidecar of {str(path)!r} has an invalid size {size!r}")
    net = QNetwork(size)
    expected = {k: tuple(v.shape) for k, v in net.state_dict().items()}
    got = {k: tuple(v.shape) for k, v in tensors.items()}
    if got != expected:
        wrong = sorted(set(expected) ^ set(got)) or sorted(k for k in expected if expected[k] != got[k])
        raise CheckpointError(f"DQN checkpoint {str(path)!r} does not fit the paper's network for "
                              f"{size}x{size} grids (mismatched tensors: {', '.join(wrong)})")
    net.load_state_dict({k: v.to(torch.float32) for k, v in tensors.items()})
    return net.eval(), meta


def save_training_state(path: str | Path, state: dict[str, Any]) -> None:
    buf = io.BytesIO()
    torch.save(state, buf)
    atomic_write_bytes(Path(path), buf.getvalue())


def load_training_state(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no DQN training state at {str(path)!r} to resume from")
    try:
        # Our own file (written by save_training_state): it holds NumPy arrays and RNG states.
        return torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure means a corrupt file
        raise CheckpointError(f"DQN training state {str(path)!r} is corrupt: {exc}") from None
