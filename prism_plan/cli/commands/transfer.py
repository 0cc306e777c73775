"""``prism-plan transfer``: every U-Net checkpoint selection on every test family (and real maps), paired.

The table itself is :func:`prism_plan.api.transfer.transfer`; this parses its options.
"""

from __future__ import annotations

from pathlib import Path

import click

from prism_plan.errors import user_errors
from prism_plan.cli.options import profile_option


def _names(text: str | None) -> list[str] | None:
    return None if text is None else [n.strip() for n in text.split(",") if n.strip()]


@click.command("transfer")
@click.option("--checkpoints", metavar="A,B", default=None,
              help="[unet] checkpoints selections: paper, general, a family name, or a folder "
                   "(default: every shipped one).")
@click.option("--families", metavar="F,G", default=None,
              help="Test families (default: rooms, maze, random, warehouse, caves).")
@click.option("--maps", multiple=True, type=click.Path(path_type=Path),
              help="A MovingAI .map file (with its .scen beside it) or a folder of them; repeatable.")
@click.option("--size", type=int, default=32, show_default=True, help="Side of the family worlds.")
@click.option("--rule", default=None, help="Fix the learned condition's decision rule (astar-risk or goal-commit; "
              "default: the better of the two per cell).")
@click.option("--episodes", type=click.IntRange(min=1), default=None,
              help="Episodes per level and estimate (default: the profile's).")
@click.option("--estimates", type=click.IntRange(min=1), default=None,
              help="Estimates (checkpoint seeds) per condition (default: the profile's).")
@click.option("--goal-known/--goal-unknown", default=True, show_default=True,
              help="On family worlds the agent knows the goal cell from the start.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("runs/transfer"),
              show_default=True, help="Table folder: one compare run folder per cell; the same folder resumes.")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Worker processes per cell.")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Protocol seed (default 0).")
@profile_option("paper = the paper's budgets (hours for a whole table); quick = minutes a cell; smoke = seconds.")
@click.option("--config", "config_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="TOML file of overrides applied to every cell.")
@user_errors
def command(checkpoints: str | None, families: str | None, maps: tuple[Path, ...], size: int, rule: str | None,
            episodes: int | None, estimates: int | None, goal_known: bool, out: Path, workers: int | None,
            seed: int | None, profile: str, config_file: Path | None) -> None:
    """Write OUT/transfer.json, OUT/transfer.png (a heat map) and OUT/transfer.html."""
    import tomllib

    from prism_plan.api.transfer import transfer
    from prism_plan.errors import UserError

    config: dict = {}
    if config_file is not None:
        try:
            config = tomllib.loads(config_file.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise UserError(f"--config {config_file}: {exc}") from None
    protocol = config.setdefault("protocol", {})
    if episodes is not None:
        protocol["episodes_per_level"] = episodes
    if estimates is not None:
        protocol["estimates"] = estimates
    transfer(out, checkpoints=_names(checkpoints), families=_names(families), maps=maps, size=size,
             profile=profile,
             rule=rule, config=config, seed=seed, workers=workers, goal_known=goal_known)
