"""Saving and resuming a training run; exporting per-seed generator checkpoints.

A run folder holds ``state.safetensors`` / ``state.json`` (everything needed to
continue: both networks and Adam states of every seed, the counters, the loss
history) and one ``seed-<k>.safetensors`` / ``.json`` generator checkpoint per
seed, rewritten at every save.  Data, shuffles and noise are derived from
(base seed, seed, epoch), so no random-generator state needs saving: a resumed
run equals an uninterrupted one.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import torch

from prism_plan.core.seeds import GAN_TRAIN
from worldmodels.gan.checkpoints import (
    STATE_FORMAT,
    CheckpointError,
    generator_path,
    package_version,
    read_json,
    read_tensors,
    save_generator,
    write_json,
    write_tensors,
)
from worldmodels.gan.training import EnsembleTrainer

STATE = "state"

#: Config fields that may differ between a run and its resumption (not epochs: it sets the
#: instance-noise anneal).
_RESUMABLE = {"checkpoint_every", "checkpoint_dir", "logit_jitter", "goal_clamp", "belief_samples"}


def _plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        return {k: _plain(v) for k, v in dataclasses.asdict(obj).items()}
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (tuple, list)):
        return [_plain(v) for v in obj]
    return obj


def run_meta(tr: EnsembleTrainer) -> dict[str, Any]:
    return {"seeds": tr.seeds, "base_seed": tr.base, "gan": _plain(tr.cfg), "world": _plain(tr.world),
            "sensors": _plain(tr.sensors), "levels": list(tr.levels), "in_channels": tr.in_channels,
            "size": tr.size}


def _opt_tensors(prefix: str, opt: torch.optim.Optimizer, names: list[str]) -> dict[str, torch.Tensor]:
    out = {}
    params = opt.param_groups[0]["params"]
    for name, p in zip(names, params):
        for key, value in opt.state.get(p, {}).items():
            out[f"{prefix}.{name}.{key}"] = torch.as_tensor(value).reshape(-1) if key == "step" else value
    return out


def _load_opt(prefix: str, opt: torch.optim.Optimizer, names: list[str], tensors: dict[str, torch.Tensor]) -> None:
    state = opt.state_dict()
    for i, name in enumerate(names):
        entry = {key.rsplit(".", 1)[1]: t for key, t in tensors.items() if key.startswith(f"{prefix}.{name}.")}
        if entry:
            entry["step"] = entry["step"].reshape(())
            state["state"][i] = entry
    opt.load_state_dict(state)


def save_state(tr: EnsembleTrainer, out: str | Path) -> None:
    """Write the training state and one generator checkpoint per seed into ``out``."""
    out = Path(out)
    tensors = {f"g.{n}": p for n, p in tr.g.items()} | {f"d.{n}": p for n, p in tr.d.items()}
    tensors |= _opt_tensors("opt_g", tr.opt_g, list(tr.g)) | _opt_tensors("opt_d", tr.opt_d, list(tr.d))
    write_tensors(out / f"{STATE}.safetensors", tensors)
    write_json(out / f"{STATE}.json", {"format": STATE_FORMAT, "package_version": package_version(),
                                       "epochs_done": tr.epochs_done, "batch_counter": tr.batch_counter,
                                       "train_time_s": tr.train_time_s, "history": tr.history,
                                       **run_meta(tr)})
    for i, seed in enumerate(tr.seeds):
        export_generator(tr, i, generator_path(out, seed))


def export_generator(tr: EnsembleTrainer, index: int, path: str | Path) -> None:
    seed = tr.seeds[index]
    meta = {"seed": seed, "epochs_done": tr.epochs_done,
            # the whole ensemble's training wall time (all seeds trained together)
            "train_time_s": tr.train_time_s, "trained_with_seeds": list(tr.seeds),
            "data_seed_stream": (f"derive_seed({tr.base}, {GAN_TRAIN!r}, {seed}, 'data', block) "
                                 "for block 0 (initial) and 1.. (refreshes)"),
            "history": tr.history[index], **run_meta(tr)}
    meta["seeds"] = [seed]
    save_generator(path, tr.generator_params(index), meta)


def load_state(tr: EnsembleTrainer, out: str | Path) -> None:
    """Restore ``tr`` (built with the same seeds and configuration) from ``out``."""
    out = Path(out)
    meta = read_json(out / f"{STATE}.json")
    if meta.get("format") != STATE_FORMAT:
        raise CheckpointError(f"{str(out)!r}: not a GAN training state (format {meta.get('format')!r})")
    mine = run_meta(tr)
    for key in ("seeds", "base_seed", "world", "sensors", "levels"):
        if meta.get(key) != mine[key]:
            raise CheckpointError(f"cannot resume {str(out)!r}: its {key} is {meta.get(key)!r}, "
                                  f"this run's is {mine[key]!r}")
    for key, value in mine["gan"].items():
        if key not in _RESUMABLE and meta["gan"].get(key) != value:
            raise CheckpointError(f"cannot resume {str(out)!r}: gan.{key} was {meta['gan'].get(key)!r}, "
                                  f"now {value!r}")
    tensors = read_tensors(out / f"{STATE}.safetensors")
    with torch.no_grad():
        for prefix, params in (("g", tr.g), ("d", tr.d)):
            for name, p in params.items():
                t = tensors.get(f"{prefix}.{name}")
                if t is None or t.shape != p.shape:
                    raise CheckpointError(f"{str(out)!r}: tensor {prefix}.{name} is missing or has the wrong "
                                          f"shape ({None if t is None else tuple(t.shape)} vs {tuple(p.shape)})")
                p.copy_(t)
    _load_opt("opt_g", tr.opt_g, list(tr.g), tensors)
    _load_opt("opt_d", tr.opt_d, list(tr.d), tensors)
    tr.epochs_done = int(meta["epochs_done"])
    tr.batch_counter = int(meta["batch_counter"])
    tr.history = [list(h) for h in meta["history"]]
    tr.train_time_s = meta.get("train_time_s")  # absent in states written before it was recorded
