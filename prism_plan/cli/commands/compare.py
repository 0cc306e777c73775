"""``prism-plan compare``: every world model x planner, plus the DQN baselines, on the paper's protocol.

The comparison itself is :func:`prism_plan.api.comparisons.compare`; this parses its options.
"""

from __future__ import annotations

from pathlib import Path

import click

from prism_plan.cli.options import profile_option
from prism_plan.errors import user_errors
from prism_plan.core.settings import ENGINES, EXECUTORS


@click.command("compare")
@click.option("--world-models", metavar="A,B", help="World models to compare (default: every registered one).")
@click.option("--planners", metavar="X,Y", help="Planners to pair with every world model (default: every registered one).")
@click.option("--policies", metavar="P,Q", help="Learned-policy baselines (default: every registered one).")
@click.option("--no-dqn", is_flag=True, help="Skip the learned-policy (DQN) baselines.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Run folder (default: runs/<profile>). Rerunning with the same folder resumes.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Parallel worker processes (default: the number of CPUs).")
@click.option("--executor", type=click.Choice(EXECUTORS), default=None,
              help="Where units run: processes (a local pool), local (this process) or ray "
                   "(default: [harness] executor, processes).")
@click.option("--ray-address", metavar="ADDR", default=None,
              help="With --executor ray: the cluster to join (auto = the running one); "
                   "default: start a local Ray instance with --workers CPUs.")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Base seed (default: protocol.seed = 0).")
@profile_option("paper = the paper's protocol; quick = minutes; smoke = seconds.")
@click.option("--config", "config_file", type=click.Path(path_type=Path), default=None,
              help="TOML file overriding any configuration field.")
@click.option("--rerun-stale", is_flag=True,
              help="Discard and rerun stored episodes made from other checkpoints or plug-in code than the "
                   "current ones (without it such a folder is refused).")
@click.option("--engine", type=click.Choice(ENGINES), default=None,
              help="lockstep: a unit's episodes step together, world models and policies called once per "
                   "step for all (default, [harness] engine); sequential: one episode after another. "
                   "A run folder never mixes engines.")
@click.option("--report/--no-report", default=True, show_default=True, help="Write the HTML report at the end.")
@click.option("--worlds", metavar="SOURCE", default=None,
              help="World source ([world] source): generated (the paper's), a family (rooms, maze, random, "
                   "warehouse, caves), movingai or a plug-in's (prism-plan list).")
@click.option("--size", type=click.IntRange(min=3), default=None, help="Grid side ([world] size) of generated worlds.")
@click.option("--split", type=click.Choice(["test", "tune"]), default=None,
              help="[protocol] split: test (the evaluation worlds, default) or tune (worlds for choosing settings).")
@click.option("--strict", is_flag=True, help="Refuse checkpoints trained for other worlds (generator settings, "
              "sensor, connectivity, size) than the run's, instead of warning.")
@user_errors
def command(world_models: str | None, planners: str | None, policies: str | None, no_dqn: bool,
            out: Path | None, workers: int | None, executor: str | None, ray_address: str | None,
            seed: int | None, profile: str, config_file: Path | None, rerun_stale: bool, engine: str | None,
            report: bool, worlds: str | None, size: int | None, split: str | None, strict: bool) -> None:
    """Run the comparison and store every episode in OUT/results.sqlite.

    Writes OUT/config.toml (resolved configuration), OUT/summary.json (mean and
    SD across estimates, overall and per randomness level), OUT/run.json and
    the report OUT/index.html.
    """
    from prism_plan.api.comparisons import compare

    compare(out, profile=profile, world_models=world_models, planners=planners, policies=policies, dqn=not no_dqn,
            config=config_file, seed=seed, workers=workers, executor=executor, engine=engine, report=report,
            ray_address=ray_address, rerun_stale=rerun_stale, worlds=worlds, size=size, split=split,
            strict=strict)
