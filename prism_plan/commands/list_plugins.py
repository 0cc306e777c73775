"""``prism-plan list``: every registered planner, world model and policy."""

from __future__ import annotations

import click

from prism_plan import registry
from prism_plan.errors import user_errors


@click.command("list")
@user_errors
def command() -> None:
    """List registered planners, world models and policies, with the distribution of each."""
    titles = {"worldmodel": "World models", "planner": "Planners", "policy": "Policies (baselines)"}
    for kind, title in titles.items():
        plugins = registry.discover(kind)
        click.echo(f"{title} [{registry.GROUPS[kind]}]:")
        if not plugins:
            click.echo("  (none)")
        width = max((len(n) for n in plugins), default=0)
        for name, info in plugins.items():
            click.echo(f"  {name:<{width}}  {info.target}  ({info.distribution})")
        click.echo("")
