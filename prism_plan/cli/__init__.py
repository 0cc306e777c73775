"""The ``prism-plan`` command line.

The core's sub-commands live one per module in :mod:`prism_plan.cli.commands`, each
exposing ``command`` (a click command).  Plug-ins add theirs through the
entry-point group ``prism_plan.commands``: ``"train.gan" = "worldmodels.gan.cli:command"``
is ``prism-plan train gan``; a name without a dot is a top-level command.  A
plug-in command that fails to load is listed with the reason instead of
breaking the whole command line.  User mistakes print one line and exit 2.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import click

from prism_plan.cli import commands as _commands
from prism_plan import errors
from prism_plan.contracts import registry


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(package_name="prism-plan")
@click.option("--debug", is_flag=True, help="Show the full traceback of a plug-in failure or internal error.")
def main(debug: bool) -> None:
    """prism-plan: world models x planners for navigation under partial observability.

    `prism-plan compare` with no options runs the PRISM paper's experiment.
    """
    if debug:
        errors.DEBUG["on"] = True


@main.group()
def train() -> None:
    """Train the learned parts; each learned plug-in registers its own `train NAME`."""


GROUPS: dict[str, click.Group] = {"train": train}


def _broken(name: str, reason: str) -> click.Command:
    @click.command(name, help=f"(unavailable: {reason})", context_settings={"ignore_unknown_options": True})
    @click.argument("args", nargs=-1, type=click.UNPROCESSED)
    def command(args: tuple[str, ...]) -> None:
        raise click.ClickException(f"command {name!r} is unavailable: {reason}")

    return command


def _register() -> None:
    for info in sorted(pkgutil.iter_modules(_commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{_commands.__name__}.{info.name}")
        command = getattr(module, "command", None)
        if command is not None:
            main.add_command(command)
    for name in registry.names("command"):
        group_name, _, leaf = name.rpartition(".")
        group = GROUPS.get(group_name, main) if group_name else main
        try:
            command = registry.load("command", name)
        except registry.PluginError as exc:
            command = _broken(leaf, str(exc))
        if not isinstance(command, click.Command):
            command = _broken(leaf, f"entry point {name!r} is not a click command")
        group.add_command(command, leaf)


_register()


def run() -> None:  # pragma: no cover - thin wrapper for python -m
    sys.exit(main())
