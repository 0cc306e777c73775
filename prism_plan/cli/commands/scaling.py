"""``prism-plan scaling``: the comparison on generated worlds of several sizes, and the scaling page.

For every size it writes a complete configuration (``OUT/inputs/size-<N>.toml``:
the profile and ``--config`` with ``world.size = N``, the size-scaled step cap
``navigation.max_steps = 0`` -> N x N, and the study's episode budget) and runs
``compare`` with it into ``OUT/size-<N>/``, an ordinary run folder: every episode
in SQLite as it finishes, resumed by the same command, refused if the
configuration or plug-in code changed.  Then it writes the scaling page
(:mod:`prism_plan.reporting.scaling`).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import click

from prism_plan.runs import capabilities
from prism_plan.cli.options import profile_option
from prism_plan.runs.config import load_config, to_toml
from prism_plan.errors import UserError, user_errors
from prism_plan.files import atomic_write_text
from prism_plan.runs.scaling import PLANNERS, SIZES, WORLD_MODELS, size_dir

#: Studies of at least this many pending episodes print an estimated time first (as compare does).
ESTIMATE_FROM = 2000


def parse_sizes(value: str) -> list[int]:
    """``"10,16,32"`` -> [10, 16, 32]: integers from 3 to 256, each once, in increasing order."""
    parts = [p.strip() for p in value.split(",") if p.strip()]
    try:
        sizes = [int(p) for p in parts]
    except ValueError:
        raise UserError(f"--sizes {value!r}: expected comma-separated integers, e.g. 10,16,32,64") from None
    if not sizes or any(not 3 <= s <= 256 for s in sizes):
        raise UserError(f"--sizes {value!r}: every size must be an integer from 3 to 256 (cells a side)")
    return sorted(set(sizes))


def _names(value: str, default: tuple[str, ...]) -> list[str]:
    return list(dict.fromkeys(v.strip() for v in value.split(",") if v.strip())) if value else list(default)


@click.command("scaling")
@click.option("--sizes", default=",".join(map(str, SIZES)), show_default=True, metavar="N,M",
              help="Grid sizes (cells a side) of the generated worlds.")
@click.option("--episodes", type=click.IntRange(min=1), default=20, show_default=True,
              help="Episodes per randomness level and estimate at every size.")
@click.option("--estimates", type=click.IntRange(min=1), default=1, show_default=True,
              help="Estimates per condition (checkpoints for learned models).")
@click.option("--world-models", default=",".join(WORLD_MODELS), show_default=True, metavar="A,B",
              help="World models (each must run on every size).")
@click.option("--planners", default=",".join(PLANNERS), show_default=True, metavar="X,Y",
              help="Planners paired with every world model.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("runs/scaling"),
              show_default=True, help="Study folder: one run folder per size; the same folder again resumes.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Worker processes (default: the number of CPUs).")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Base seed (default: protocol.seed = 0).")
@profile_option("Budgets of the plug-ins (e.g. posterior walks); episodes come from --episodes.")
@click.option("--config", "config_file", type=click.Path(path_type=Path), default=None,
              help="TOML file overriding any configuration field (world.size, the step cap and the episode "
                   "budget are the study's).")
@click.option("--size-reports/--no-size-reports", default=True, show_default=True,
              help="Write each size's full run report too.")
@user_errors
def command(sizes: str, episodes: int, estimates: int, world_models: str, planners: str, out: Path,
            workers: int | None, seed: int | None, profile: str, config_file: Path | None,
            size_reports: bool) -> None:
    """Run world models x planners on generated worlds of every size and write the scaling page.

    OUT/size-<N>/ are run folders as compare makes them; OUT/index.html (the scaling
    section: table and figure), OUT/scaling.json and OUT/figures/scaling.png come from
    them.  Ctrl-C keeps every finished episode; the same command resumes.
    """
    from prism_plan.cli.commands import compare
    from prism_plan.runs.harness import build_conditions, pending_units
    from prism_plan.reporting.scaling import write_scaling_report
    from prism_plan.runs.folder import open_run

    size_list = parse_sizes(sizes)
    wms, pls = _names(world_models, WORLD_MODELS), _names(planners, PLANNERS)
    conditions = build_conditions(wms, pls, [])
    named = {"worldmodel": wms, "planner": pls}
    configs = {}
    for size in size_list:  # everything is checked before anything runs
        overrides = {"world": {"size": size}, "navigation": {"max_steps": 0},
                     "protocol": {"episodes_per_level": episodes, "estimates": estimates}}
        if seed is not None:
            overrides["protocol"]["seed"] = seed
        configs[size] = config = load_config(profile, config_file, overrides)
        capabilities.runnable(conditions, config, named, warn=lambda msg: None)
    out.mkdir(parents=True, exist_ok=True)
    (out / "inputs").mkdir(exist_ok=True)
    pending = {}
    for size, config in configs.items():
        store = open_run(size_dir(out, size), config)
        try:
            pending[size] = pending_units(store, conditions, config)
        finally:
            store.close()
    total = sum(len(u.episodes) for units in pending.values() for u in units)
    click.echo(f"scaling: sizes {', '.join(f'{s}x{s}' for s in size_list)}; {len(conditions)} conditions x "
               f"{estimates} estimate(s) x {episodes} episodes per level -> {out} ({total} episodes to run)",
               err=True)
    if total >= ESTIMATE_FROM:
        n = workers or os.cpu_count() or 1
        seconds = sum(compare.estimate_seconds(units, configs[s], n) for s, units in pending.items() if units)
        click.echo(f"scaling: estimated time {compare._duration(seconds)} (a {compare.PILOT_EPISODES}-episode "
                   "pilot per condition, level and size); Ctrl-C keeps what is done and the same command resumes",
                   err=True)
    import torch

    torch.set_num_threads(1)  # as in every worker: one core per episode stream (the per-step times say so)
    started = time.time()
    ctx = click.get_current_context()
    for i, size in enumerate(size_list, 1):
        folder = size_dir(out, size)
        if not pending[size] and (folder / "summary.json").is_file():
            click.echo(f"scaling: {size}x{size} ({i} of {len(size_list)}) is complete in {folder}", err=True)
            continue
        inputs = out / "inputs" / f"{folder.name}.toml"
        atomic_write_text(inputs, to_toml(configs[size]))
        click.echo(f"scaling: {size}x{size} ({i} of {len(size_list)}, step cap "
                   f"{configs[size].navigation.max_steps}) -> {folder}; {time.time() - started:.0f} s so far",
                   err=True)
        ctx.invoke(compare.command, world_models=",".join(wms), planners=",".join(pls), policies=None,
                   no_dqn=True, out=folder, workers=workers, executor=None, ray_address=None, seed=None,
                   profile=profile, config_file=inputs, rerun_stale=False, engine=None, report=size_reports)
    path = write_scaling_report(out)
    click.echo(f"scaling: {time.time() - started:.0f} s; page: {path}", err=True)
    sys.stdout.flush()
