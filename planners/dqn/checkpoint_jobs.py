"""Training several DQN checkpoints in one process: round-robin chunks, checkpoints, resume.

Jobs (input kind × seed) take turns, ``checkpoint_every`` episodes at a time,
so every checkpoint advances at the same pace and an interrupted run leaves
checkpoints with equal, recorded budgets.  After each chunk a job writes its
shipped checkpoint (weights + sidecar) and its full training state.
"""

from __future__ import annotations

import datetime as _dt
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from planners.dqn.algorithm import DQNTrainer, _plain
from planners.dqn.checkpoints import (

    DEFAULT_DIR,
    checkpoint_path,
    load_training_state,
    save_checkpoint,
    save_training_state,
)

if TYPE_CHECKING:
    from prism_plan.runs.config import Config

DEFAULT_STATE_DIR = Path("runs") / "dqn"


def state_path(state_dir: str | Path, input_kind: str, seed: int) -> Path:
    return Path(state_dir) / f"{input_kind}-seed-{int(seed)}.state.pt"


def checkpoint_meta(trainer: DQNTrainer) -> dict[str, Any]:
    cfg = trainer.cfg
    return {
        "input": trainer.input_kind, "seed": trainer.seed, "base_seed": trainer.base_seed,
        "episodes_done": trainer.episodes_done, "episodes_budget": cfg.episodes,
        "paper_budget_complete": trainer.episodes_done >= 2000 and cfg.episodes >= 2000,
        "env_steps": trainer.env_steps, "updates": trainer.updates,
        "train_time_s": round(trainer.train_time_s, 1), "bf16": trainer.use_bf16,
        "config": {"dqn": _plain(asdict(cfg)), "world": asdict(trainer.world_cfg),
                   "sensors": asdict(trainer.sensors)},
        "torch": torch.__version__,
        "written": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "curve": trainer.curve,
    }


def train_checkpoints(config: Config, inputs: Sequence[str], seeds: Sequence[int], *,
                      out_dir: str | Path = DEFAULT_DIR, state_dir: str | Path = DEFAULT_STATE_DIR,
                      resume: bool = False, dtype: torch.dtype = torch.float16,
                      progress: bool = True, deadline: _dt.datetime | None = None,
                      only: Sequence[tuple[str, int]] | None = None,
                      device: str = "auto") -> list[Path]:
    """Train (or resume) every (input, seed) checkpoint to the configured budget.

    With ``deadline`` (an aware datetime), or once a file ``STOP`` appears in
    ``state_dir``, no new round starts: every job then has the same number of
    episodes (a recorded partial budget) and ``--resume`` continues the run.
    ``device``: ``auto`` trains on the GPU when one is present.  ``only`` restricts the jobs to these (input, seed) pairs (e.g. the missing ones).
    """
    cfg = config.dqn
    trainers = []
    for input_kind in inputs:
        for seed in seeds:
            if only is not None and (input_kind, seed) not in set(only):
                continue
            tr = DQNTrainer(cfg, input_kind, seed, base_seed=config.protocol.seed,
                            world=config.world, sensors=config.sensors, device=device)
            sp = state_path(state_dir, input_kind, seed)
            if resume and sp.is_file():
                tr.load_state_dict(load_training_state(sp))
            trainers.append(tr)
    total = sum(cfg.episodes for _ in trainers)
    done = sum(min(t.episodes_done, cfg.episodes) for t in trainers)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=total, initial=done, unit="ep", desc="dqn", dynamic_ncols=True)
    recent: dict[tuple[str, int], deque[bool]] = {(t.input_kind, t.seed): deque(
        t.curve["success"][-100:], maxlen=100) for t in trainers}
    last_post = [0.0]

    def on_episode(tr: DQNTrainer, record: dict[str, Any]) -> None:
        window = recent[(tr.input_kind, tr.seed)]
        window.append(record["success"])
        if bar is not None:
            bar.update(1)
            now = time.monotonic()
            if now - last_post[0] > 1.0:
                last_post[0] = now
                bar.set_postfix_str(f"{tr.input_kind} seed {tr.seed}: success(last 100) "
                                    f"{100 * sum(window) / len(window):.0f}% eps {record['epsilon']:.2f}")

    paths = []
    try:
        while any(t.episodes_done < cfg.episodes for t in trainers):
            if (Path(state_dir) / "STOP").exists() or (
                    deadline is not None and _dt.datetime.now(_dt.UTC) >= deadline):
                break
            for tr in trainers:
                if tr.episodes_done >= cfg.episodes:
                    continue
                tr.train(until=tr.episodes_done + cfg.checkpoint_every, on_episode=on_episode)
                save_training_state(state_path(state_dir, tr.input_kind, tr.seed), tr.state_dict())
                save_checkpoint(checkpoint_path(out_dir, tr.input_kind, tr.seed), tr.online,
                                checkpoint_meta(tr), dtype=dtype)
    finally:
        if bar is not None:
            bar.close()
    for tr in trainers:
        p = checkpoint_path(out_dir, tr.input_kind, tr.seed)
        if not p.is_file():  # a budget of 0 remaining episodes on resume: still write it
            save_checkpoint(p, tr.online, checkpoint_meta(tr), dtype=dtype)
        paths.append(p)
    return paths


def missing_checkpoints(config: Config, inputs: Sequence[str], seeds: Sequence[int],
                        out_dir: str | Path | None = None) -> list[tuple[str, int]]:
    """The (input, seed) checkpoints that are absent from ``out_dir`` (default: the policies' folder)."""
    directory = Path(out_dir or config.dqn.checkpoint_dir or DEFAULT_DIR)
    return [(i, s) for i in inputs for s in seeds if not checkpoint_path(directory, i, s).is_file()]


def estimate_training_seconds(config: Config, checkpoints: int, probe_s: float = 3.0) -> float:
    """Wall time to train ``checkpoints`` checkpoints here, from a short timed probe of updates.

    Assumes every episode runs to the step cap (early in training nearly all do).
    """
    cfg = config.dqn
    tr = DQNTrainer(cfg, "memory", 1, base_seed=config.protocol.seed, world=config.world,
                    sensors=config.sensors)
    t0 = time.perf_counter()
    tr.train(until=1)  # fills a little replay
    per_episode_env = (time.perf_counter() - t0) / max(tr.env_steps, 1)
    t0, n = time.perf_counter(), 0
    while time.perf_counter() - t0 < probe_s:
        tr.update()
        n += 1
    per_update = (time.perf_counter() - t0) / n
    steps = cfg.episodes * cfg.max_steps
    return checkpoints * steps * (per_episode_env + per_update / cfg.train_freq)
