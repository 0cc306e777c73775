"""``prism-plan train dqn``: train the paper's DQN baseline checkpoints.

Registered by the DQN plug-in (entry point ``train.dqn`` in ``prism_plan.commands``).
"""

from __future__ import annotations

import click

from prism_plan.cli.options import device_option, parse_seeds, profile_option
from prism_plan.runs.config import load_config
from prism_plan.errors import UserError, user_errors


@click.command("dqn")
@click.option("--input", "inputs", multiple=True, type=click.Choice(["memory", "no-memory"]),
              default=("memory",), show_default=True,
              help="State input; repeat (--input memory --input no-memory) to train both, interleaved.")
@click.option("--seeds", default="1-5", show_default=True, help="Checkpoint numbers: '1-5', '1,3', '2'.")
@profile_option("Configuration profile (paper = the paper's 2,000 episodes).")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="TOML file with a [dqn] table (and [world], [sensors], [protocol]) overrides.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="runs/dqn/checkpoints",
              show_default=True,
              help="Checkpoint folder (never the installed package by default; point [dqn] checkpoint_dir "
                   "at it to evaluate these checkpoints).")
@click.option("--state-dir", type=click.Path(file_okay=False), default="runs/dqn", show_default=True,
              help="Where resumable training states (optimizer, replay buffer, RNG) are kept.")
@click.option("--resume/--no-resume", default=False, show_default=True,
              help="Continue from the training states in --state-dir.")
@click.option("--threads", type=click.IntRange(1, 256), default=1, show_default=True,
              help="torch CPU threads.")
@click.option("--dtype", type=click.Choice(["float16", "float32"]), default="float16",
              show_default=True, help="Precision of the written checkpoint weights.")
@device_option()
@click.option("--progress/--no-progress", default=True, show_default=True, help="Show a progress bar.")
@click.option("--deadline", default=None, metavar="ISO-TIME",
              help="Start no new round of chunks after this time (e.g. 2026-12-12T10:30Z); "
                   "a STOP file in --state-dir does the same.  Resume later with --resume.")
@user_errors
def command(inputs, seeds, profile, config_path, out_dir, state_dir, resume, threads, dtype,
            progress, deadline, device):
    """Train DQN checkpoints (paper: 2,000 episodes each, five seeds per input)."""
    import datetime as dt

    from planners.dqn.checkpoint_jobs import train_checkpoints

    stop_at = None
    if deadline is not None:
        try:
            stop_at = dt.datetime.fromisoformat(deadline)
        except ValueError:
            raise UserError(f"--deadline must be an ISO time such as 2026-12-12T10:30Z, got {deadline!r}") from None
        if stop_at.tzinfo is None:
            stop_at = stop_at.replace(tzinfo=dt.UTC)
    import torch  # imported here: `prism-plan --help` and other commands start without torch

    torch.set_num_threads(threads)
    config = load_config(profile, config_path)
    seed_list = parse_seeds(seeds)
    paths = train_checkpoints(config, list(dict.fromkeys(inputs)), seed_list,
                              out_dir=out_dir, state_dir=state_dir, resume=resume,
                              dtype=getattr(torch, dtype), progress=progress,
                              deadline=stop_at, device=device)
    for p in paths:
        click.echo(str(p))
