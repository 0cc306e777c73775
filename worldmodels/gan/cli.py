"""``prism-plan train gan``: train GAN world-model checkpoints (one batched ensemble of seeds).

Registered by the GAN plug-in (entry point ``train.gan`` in ``prism_plan.commands``).
"""

from __future__ import annotations

import time
from pathlib import Path

import click

from prism_plan.cli.options import device_option, parse_seeds, profile_option
from prism_plan.contracts.devices import resolve_device
from prism_plan.errors import UserError, user_errors


@click.command("gan")
@click.option("--seeds", default="1-5", show_default=True, help="Checkpoint seeds: ranges and lists, e.g. 1-5 or 1,3.")
@profile_option()
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="TOML file overriding any configuration field (e.g. a [gan] table).")
@click.option("--out", default="runs/gan", show_default=True, type=click.Path(file_okay=False),
              help="Run folder: training state and seed-<k> generator checkpoints.")
@click.option("--resume", is_flag=True, help="Continue from the run folder's last saved epoch.")
@click.option("--threads", default=1, show_default=True, type=click.IntRange(1, 64), help="Torch CPU threads.")
@device_option()
@user_errors
def command(seeds: str, profile: str, config_path: str | None, out: str, resume: bool, threads: int,
            device: str) -> None:
    """Train GAN generator checkpoints with the paper's procedure (Supplemental Materials).

    All seeds train together as one batched ensemble; each seed's math is independent.
    Checkpoints are written every gan.checkpoint_every epochs, atomically.
    """
    import torch
    from tqdm import tqdm

    from prism_plan.runs.config import load_config
    from worldmodels.gan.run_state import load_state, save_state
    from worldmodels.gan.training import EnsembleTrainer, batches_per_epoch

    seed_list = parse_seeds(seeds)
    cfg = load_config(profile, config_path)
    torch.set_num_threads(threads)
    torch.set_flush_denormal(True)  # denormals in sigmoid/Adam tails cost time and change nothing
    out_dir = Path(out)
    if not resume and (out_dir / "state.json").exists():
        raise UserError(f"{out} already holds a training run; pass --resume to continue it or choose another --out")
    kw = {"levels": cfg.protocol.randomness_levels, "world": cfg.world, "sensors": cfg.sensors}
    device = str(resolve_device(device))
    trainer = EnsembleTrainer(cfg.gan, seed_list, cfg.protocol.seed, device=device, **kw)
    if resume:
        if not (out_dir / "state.json").exists():
            raise UserError(f"--resume: {out} holds no training state (state.json)")
        load_state(trainer, out_dir)
    total = sum(batches_per_epoch(cfg.gan, e) for e in range(cfg.gan.epochs))
    done = sum(batches_per_epoch(cfg.gan, e) for e in range(trainer.epochs_done))
    click.echo(f"training GAN seeds {seed_list} ({profile}), epochs {trainer.epochs_done}/{cfg.gan.epochs}, "
               f"{total} batches per seed, {threads} thread(s), {device} -> {out}", err=True)
    bar = tqdm(total=total, initial=done, unit="batch", mininterval=5.0, dynamic_ncols=True)
    t0 = time.perf_counter()

    def progress(epochs_done: int, stats: list[dict[str, float]]) -> None:
        bar.update(batches_per_epoch(cfg.gan, epochs_done - 1))
        mean = {k: sum(s[k] for s in stats) / len(stats) for k in ("recon_unknown", "recon_known", "adv", "d")}
        bar.set_postfix(epoch=epochs_done, unk=f"{mean['recon_unknown']:.3f}", kn=f"{mean['recon_known']:.3f}",
                        adv=f"{mean['adv']:.3f}", d=f"{mean['d']:.3f}", refresh=False)

    def checkpoint(epochs_done: int) -> None:
        save_state(trainer, out_dir)
        bar.write(f"checkpoint: epoch {epochs_done}, {time.perf_counter() - t0:.0f} s this session -> {out_dir}")

    trainer.train(cfg.gan.epochs, progress=progress, checkpoint=checkpoint)
    bar.close()
    if trainer.epochs_done and not (out_dir / "state.json").exists():
        save_state(trainer, out_dir)
    click.echo(f"done: {trainer.epochs_done} epochs in {time.perf_counter() - t0:.0f} s; "
               f"checkpoints in {out_dir}/seed-<k>.safetensors", err=True)
