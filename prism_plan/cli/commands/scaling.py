"""``prism-plan scaling``: the comparison on generated worlds of several sizes, and the scaling page.

The study itself is :func:`prism_plan.api.scaling.scaling_study`; this parses its options.
"""

from __future__ import annotations

from pathlib import Path

import click

from prism_plan.cli.options import profile_option
from prism_plan.errors import user_errors
from prism_plan.runs.scaling import PLANNERS, SIZES, WORLD_MODELS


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
    from prism_plan.api.scaling import scaling_study

    scaling_study(out, sizes=sizes, episodes=episodes, estimates=estimates, world_models=world_models,
                  planners=planners, profile=profile, config=config_file, seed=seed, workers=workers,
                  size_reports=size_reports)
