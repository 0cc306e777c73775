"""Where a plug-in's networks run: the ``--device`` choice shared by every learned plug-in."""

from __future__ import annotations

from typing import Any

from prism_plan.errors import UserError

__all__ = ["resolve_device"]


def resolve_device(name: str = "auto") -> Any:
    """A ``torch.device``: ``auto`` is the GPU when one is present, else the CPU."""
    import torch

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name not in ("cpu", "cuda") and not name.startswith("cuda:"):
        raise UserError(f"--device must be auto, cpu or cuda[:N], got {name!r}")
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise UserError(f"--device {name}: no CUDA GPU is available here; use --device cpu or auto")
    return torch.device(name)
