"""``prism-plan list``: every registered planner, world model and policy; ``--check`` imports each one."""

from __future__ import annotations

import click

from prism_plan.contracts import registry
from prism_plan.errors import user_errors


@click.command("list")
@click.option("--check", is_flag=True,
              help="Import every plug-in and mark one that fails to load BROKEN, with the reason (slower: "
                   "loads torch, numba and OMPL).")
@user_errors
def command(check: bool) -> None:
    """List registered planners, world models and policies, with the distribution of each.

    Read from the installed packages' entry points alone, without importing a
    plug-in.  With --check each one is imported: one that fails to load is
    marked BROKEN with the reason (a default compare skips it; naming it
    explicitly is an error).
    """
    titles = {"worldmodel": "World models", "planner": "Planners", "policy": "Policies (baselines)"}
    broken = []
    for kind, title in titles.items():
        plugins = registry.discover(kind)
        click.echo(f"{title} [{registry.GROUPS[kind]}]:")
        if not plugins:
            click.echo("  (none)")
        width = max((len(n) for n in plugins), default=0)
        for name, info in plugins.items():
            failure = registry.load_failure(kind, name) if check else None
            mark = f"  BROKEN: fails to load ({failure})" if failure else ""
            click.echo(f"  {name:<{width}}  {info.target}  ({info.distribution}){mark}")
            if failure:
                broken.append(f"{kind} {name!r}")
        click.echo("")
    if broken:
        click.echo(f"warning: {len(broken)} plug-in{'s' if len(broken) != 1 else ''} fail{'' if len(broken) != 1 else 's'} "
                   f"to load: {', '.join(broken)}; compare skips {'them' if len(broken) != 1 else 'it'} unless named",
                   err=True)
    elif not check:
        click.echo("(not imported: prism-plan list --check imports each plug-in and flags broken ones)", err=True)
