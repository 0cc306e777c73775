"""``prism-plan train unet``: train U-Net world-model checkpoints, one seed after another, resumably."""

from __future__ import annotations

import time
from pathlib import Path

import click

from prism_plan.cli.options import parse_seeds
from prism_plan.contracts.devices import resolve_device
from prism_plan.errors import user_errors


@click.command("unet")
@click.option("--seeds", default="1-5", show_default=True,
              help="Checkpoint seeds: ranges and lists, e.g. 1-5 or 1,3.")
@click.option("--out", default="runs/unet", show_default=True, type=click.Path(file_okay=False),
              help="Run folder (relative to the current directory): training states and seed-<k> checkpoints.")
@click.option("--steps", default=None, type=click.IntRange(1),
              help="Optimiser steps per seed (default: unet.steps of the profile).")
@click.option("--device", default="auto", show_default=True,
              help="Where the network trains: auto (the GPU when present), cpu, or cuda[:N]. "
                   "Data is generated on the CPU.")
@click.option("--profile", default="paper", show_default=True, type=click.Choice(["paper", "quick", "smoke"]),
              help="Configuration profile: paper (the shipped budget), quick or smoke.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="TOML file of overrides, e.g. a [unet] table.")
@click.option("--threads", default=1, show_default=True, type=click.IntRange(1, 64), help="Torch CPU threads.")
@click.option("--worlds", default=None, metavar="FAMILY[,FAMILY...]",
              help="Train on world families (prism_plan.core.families: rooms, maze, random, warehouse, caves), their "
                   "train-split seeds only; default: the paper's generator.")
@click.option("--size", default=None, type=int, help="World side with --worlds (8..256; default 32).")
@click.option("--goal-known/--goal-unknown", default=True, show_default=True,
              help="With --worlds: the goal cell is in memory from the first step (as a MovingAI query states it).")
@user_errors
def command(seeds: str, out: str, steps: int | None, device: str, profile: str, config_path: str | None,
            threads: int, worlds: str | None, size: int | None, goal_known: bool) -> None:
    """Train U-Net world-model checkpoints by cross-entropy against the true world.

    Every step draws a fresh batch of worlds and exploration snapshots.  A seed whose
    state is already in --out resumes from it; a finished seed is skipped.
    """
    import torch

    from prism_plan.runs.config import load_config
    from worldmodels.unet.checkpoints import state_path
    from worldmodels.unet.config import unet_config
    from worldmodels.unet.training import Trainer

    seed_list = parse_seeds(seeds)
    families = _families(worlds, size, goal_known)
    cfg = load_config(profile, config_path)
    ucfg = unet_config(cfg)
    if steps is not None:
        from dataclasses import replace
        ucfg = replace(ucfg, steps=steps)
    torch.set_num_threads(threads)
    device = str(resolve_device(device))
    out_dir = Path(out)
    for seed in seed_list:
        trainer = Trainer(ucfg, seed, cfg.protocol.seed, cfg.protocol.randomness_levels, cfg.world, cfg.sensors,
                          device=device, families=families)
        if state_path(out_dir, seed).exists():
            trainer.resume(out_dir)
        if trainer.steps_done >= ucfg.steps:
            click.echo(f"seed {seed}: {trainer.steps_done} steps already done in {out_dir}", err=True)
            continue
        what = "paper worlds" if families is None else f"{','.join(families.families)} {families.size}x{families.size}"
        click.echo(f"seed {seed}: steps {trainer.steps_done}/{ucfg.steps} ({profile}, {what}), {threads} thread(s), "
                   f"{device} -> {out_dir}", err=True)
        t0 = time.perf_counter()

        def checkpoint(done: int, trainer: Trainer = trainer, seed: int = seed) -> None:
            trainer.save(out_dir)
            last = trainer.history[-1] if trainer.history else trainer.last
            click.echo(f"seed {seed}: step {done}, loss {last.get('loss', float('nan')):.4f} "
                       f"(tile {last.get('tile_ce', float('nan')):.4f}, goal {last.get('goal_ce', float('nan')):.3f}), "
                       f"{trainer.cpu_s:.0f} CPU s", err=True)

        trainer.train(ucfg.steps, checkpoint=checkpoint)
        click.echo(f"seed {seed}: done, {trainer.steps_done} steps, {trainer.cpu_s:.0f} CPU s in all "
                   f"({time.perf_counter() - t0:.0f} s wall this session) -> {out_dir}/seed-{seed}.safetensors",
                   err=True)


def _families(worlds: str | None, size: int | None, goal_known: bool):
    """The family training data of --worlds/--size (None: the paper's generator); bad names exit 2."""
    from prism_plan.errors import UserError
    from worldmodels.unet.family_data import FamilyData

    if worlds is None:
        if size is not None:
            raise UserError("--size needs --worlds (paper worlds take their size from [world] size)")
        return None
    names = tuple(n.strip() for n in worlds.split(",") if n.strip())
    try:
        return FamilyData(names, 32 if size is None else size, goal_known)
    except ValueError as exc:
        raise UserError(f"--worlds/--size: {exc}") from None
