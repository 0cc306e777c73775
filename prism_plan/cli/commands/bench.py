"""``prism-plan bench``: planners on fully known maps -> OUT/bench.json, .png, .html and a terminal table.

Generated worlds by default; ``--maps FILE.map`` runs a MovingAI map's
scenarios instead (:mod:`prism_plan.runs.mapbench`).
"""

from __future__ import annotations

from pathlib import Path

import click

from prism_plan.cli.options import profile_option
from prism_plan.errors import user_errors


@click.command("bench")
@click.option("--out", "out_dir", type=click.Path(path_type=Path), default=Path("runs/bench"),
              show_default=True, help="Folder for bench.json, bench.png and bench.html.")
@click.option("--planners", "planner_names", default=None,
              help="Comma-separated planner names (default: every registered planner).")
@click.option("--sizes", default="10,32,64", show_default=True, help="World sizes.")
@click.option("--worlds", "worlds_text", default="200,50,20", show_default=True,
              help="Worlds per size (one number for all sizes, or one per size).")
@click.option("--seed", default=0, show_default=True, help="Seed of the benchmark worlds and planners.")
@profile_option("Configuration profile (OMPL budgets, costs).")
@click.option("--config", "config_path", type=click.Path(path_type=Path), default=None,
              help="TOML configuration file applied over the profile.")
@click.option("--astar/--no-astar", "with_astar", default=True, show_default=True,
              help="Also time our A* against networkx and pathfinding.")
@click.option("--astar-only", is_flag=True, help="Only the A* comparison.")
@click.option("--maps", "map_paths", multiple=True, type=click.Path(path_type=Path),
              help="MovingAI .map file(s): run their scenarios instead of generated worlds (repeatable).")
@click.option("--scen", "scen_path", type=click.Path(path_type=Path), default=None,
              help="The .scen file of the one --maps (default: NAME.map.scen or NAME.scen beside it; "
                   "else --scenarios random pairs with A*'s cost as optimal).")
@click.option("--connectivity", type=click.Choice(["4", "8"]), default="4", show_default=True,
              help="Grid moves for --maps: 4 (the paper's) or 8 (MovingAI's: sqrt2 diagonals, no corner cutting).")
@click.option("--scenarios", "scenario_count", default=100, show_default=True, type=click.IntRange(1),
              help="Random scenarios per map when it has no .scen file.")
@user_errors
def command(out_dir: Path, planner_names: str | None, sizes: str, worlds_text: str, seed: int, profile: str,
            config_path: Path | None, with_astar: bool, astar_only: bool, map_paths: tuple[Path, ...],
            scen_path: Path | None, connectivity: str, scenario_count: int) -> None:
    """Benchmark planners on fully known maps: outcomes, time per query, cost over the optimum.

    Generated worlds (cost over A*, and A* against networkx/pathfinding) by
    default; with --maps, a MovingAI map's scenarios (cost over their optimal
    lengths, every disagreeing scenario flagged).
    """
    from prism_plan.api.bench import benchmark

    benchmark(out_dir, planners=planner_names, sizes=sizes, worlds=worlds_text, seed=seed, profile=profile,
              config=config_path, astar=with_astar, astar_only=astar_only, maps=map_paths, scen=scen_path,
              connectivity=connectivity, scenarios=scenario_count)
