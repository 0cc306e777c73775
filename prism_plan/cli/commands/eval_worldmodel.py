"""``prism-plan eval-worldmodel``: Table 2 for any registered world models, to JSON (the work is
:func:`prism_plan.api.evaluation.evaluate_world_models`; this parses its options)."""

from __future__ import annotations

import click

from prism_plan.cli.options import profile_option
from prism_plan.errors import user_errors


@click.command("eval-worldmodel")
@click.option("--out", "out", default="runs/worldmodel-eval", show_default=True, type=click.Path(file_okay=False),
              help="Folder for worldmodel-eval.json.")
@click.option("--world-models", "world_models", default="gan", show_default=True,
              help="Registered world models to evaluate, comma-separated, e.g. gan,unet,posterior.")
@click.option("--checkpoints", "checkpoints", multiple=True,
              help="Checkpoint folder: DIR when one world model is listed, else NAME=DIR (repeatable). "
                   "Default: each model's checkpoint_dir setting, else its shipped checkpoints.")
@click.option("--seeds", default="1-5", show_default=True,
              help="Estimates (checkpoint numbers) per world model: ranges and lists.")
@click.option("--worlds", default=1000, show_default=True, type=click.IntRange(1), help="Held-out worlds (paper: 1,000).")
@click.option("--samples", default=10, show_default=True, type=click.IntRange(1),
              help="GAN samples averaged for Brier/ECE/cross-entropy (paper: 10).")
@profile_option()
@click.option("--config", "config_path", default=None, type=click.Path(dir_okay=False),
              help="TOML file overriding any configuration field.")
@click.option("--threads", default=1, show_default=True, type=click.IntRange(1, 64), help="Torch CPU threads.")
@user_errors
def command(out: str, world_models: str, checkpoints: tuple[str, ...], seeds: str, worlds: int, samples: int,
            profile: str, config_path: str | None, threads: int) -> None:
    """Evaluate world models directly: Table 2 metrics, mean ± SD, reliability, and the trivial-guess rows."""
    from prism_plan.api.evaluation import evaluate_world_models

    evaluate_world_models(out, world_models=world_models, checkpoints=checkpoints, seeds=seeds, worlds=worlds,
                          samples=samples, profile=profile, config=config_path, threads=threads)
