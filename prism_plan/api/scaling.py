"""The scaling study as a library call: the comparison on generated worlds of several sizes.

For every size it writes a complete configuration (``OUT/inputs/size-<N>.toml``:
the profile and ``config`` with ``world.size = N``, the size-scaled step cap
``navigation.max_steps = 0`` -> N x N, and the study's episode budget) and runs
:func:`prism_plan.api.comparisons.compare` with it into ``OUT/size-<N>/``, an ordinary run
folder: every episode in SQLite as it finishes, resumed by the same call,
refused if the configuration or plug-in code changed.  Then it writes the
scaling page (:mod:`prism_plan.reporting.scaling`).  ``prism-plan scaling``
parses its options and calls :func:`scaling_study`.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from prism_plan.api.parts import say
from prism_plan.errors import UserError
from prism_plan.runs.scaling import PLANNERS, SIZES, WORLD_MODELS

#: Studies of at least this many pending episodes print an estimated time first (as compare does).
ESTIMATE_FROM = 2000


def parse_sizes(value: str | Sequence[int]) -> list[int]:
    """``"10,16,32"`` (or ``[10, 16, 32]``) -> [10, 16, 32]: integers from 3 to 256, each once, increasing."""
    parts = [p.strip() for p in value.split(",") if p.strip()] if isinstance(value, str) else list(value)
    try:
        sizes = [int(p) for p in parts]
    except (TypeError, ValueError):
        raise UserError(f"--sizes {value!r}: expected comma-separated integers, e.g. 10,16,32,64") from None
    if not sizes or any(not 3 <= s <= 256 for s in sizes):
        raise UserError(f"--sizes {value!r}: every size must be an integer from 3 to 256 (cells a side)")
    return sorted(set(sizes))


def _names(value: str | Sequence[str] | None, default: tuple[str, ...]) -> list[str]:
    if not value:
        return list(default)
    items = value.split(",") if isinstance(value, str) else list(value)
    return list(dict.fromkeys(v.strip() for v in items if v.strip()))


def scaling_study(out: str | os.PathLike = "runs/scaling", *, sizes: str | Sequence[int] = SIZES,
                  episodes: int = 20, estimates: int = 1, world_models: str | Sequence[str] | None = WORLD_MODELS,
                  planners: str | Sequence[str] | None = PLANNERS, profile: str = "paper", config: Any = None,
                  seed: int | None = None, workers: int | None = None, size_reports: bool = True,
                  progress: bool = True) -> Path:
    """Run world models x planners on generated worlds of every size; the scaling page's path.

    OUT/size-<N>/ are run folders as :func:`~prism_plan.api.comparisons.compare` makes them;
    OUT/index.html, OUT/scaling.json and OUT/figures/scaling.png come from them.
    ``config`` is a TOML file (world.size, the step cap and the episode budget
    are the study's).  Everything is checked before anything runs.
    """
    from prism_plan.runs import capabilities
    from prism_plan.api.comparisons import compare
    from prism_plan.api.parts import PILOT_EPISODES, duration, estimate_seconds
    from prism_plan.runs.config import load_config, to_toml
    from prism_plan.files import atomic_write_text
    from prism_plan.runs.harness import build_conditions, pending_units
    from prism_plan.reporting.scaling import write_scaling_report
    from prism_plan.runs.folder import open_run
    from prism_plan.runs.scaling import size_dir

    note = say if progress else (lambda message: None)
    out = Path(out)
    size_list = parse_sizes(sizes)
    wms, pls = _names(world_models, WORLD_MODELS), _names(planners, PLANNERS)
    conditions = build_conditions(wms, pls, [])
    named = {"worldmodel": wms, "planner": pls}
    configs = {}
    for size in size_list:  # everything is checked before anything runs
        overrides: dict[str, dict[str, Any]] = {
            "world": {"size": size}, "navigation": {"max_steps": 0},
            "protocol": {"episodes_per_level": episodes, "estimates": estimates}}
        if seed is not None:
            overrides["protocol"]["seed"] = seed
        configs[size] = cfg = load_config(profile, config, overrides)
        capabilities.runnable(conditions, cfg, named, warn=lambda msg: None)
    out.mkdir(parents=True, exist_ok=True)
    (out / "inputs").mkdir(exist_ok=True)
    pending = {}
    for size, cfg in configs.items():
        store = open_run(size_dir(out, size), cfg)
        try:
            pending[size] = pending_units(store, conditions, cfg)
        finally:
            store.close()
    total = sum(len(u.episodes) for units in pending.values() for u in units)
    note(f"scaling: sizes {', '.join(f'{s}x{s}' for s in size_list)}; {len(conditions)} conditions x "
         f"{estimates} estimate(s) x {episodes} episodes per level -> {out} ({total} episodes to run)")
    if total >= ESTIMATE_FROM and progress:
        n = workers or os.cpu_count() or 1
        seconds = sum(estimate_seconds(units, configs[s], n) for s, units in pending.items() if units)
        note(f"scaling: estimated time {duration(seconds)} (a {PILOT_EPISODES}-episode "
             "pilot per condition, level and size); Ctrl-C keeps what is done and the same command resumes")
    import torch

    torch.set_num_threads(1)  # as in every worker: one core per episode stream (the per-step times say so)
    started = time.time()
    for i, size in enumerate(size_list, 1):
        folder = size_dir(out, size)
        if not pending[size] and (folder / "summary.json").is_file():
            note(f"scaling: {size}x{size} ({i} of {len(size_list)}) is complete in {folder}")
            continue
        inputs = out / "inputs" / f"{folder.name}.toml"
        atomic_write_text(inputs, to_toml(configs[size]))
        note(f"scaling: {size}x{size} ({i} of {len(size_list)}, step cap "
             f"{configs[size].navigation.max_steps}) -> {folder}; {time.time() - started:.0f} s so far")
        compare(folder, profile=profile, world_models=",".join(wms), planners=",".join(pls), dqn=False,
                config=inputs, workers=workers, report=size_reports, progress=progress)
    path = write_scaling_report(out)
    note(f"scaling: {time.time() - started:.0f} s; page: {path}")
    sys.stdout.flush()
    return Path(path)
