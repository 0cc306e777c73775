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
from typing import Any

import click

from prism_plan.cli import commands as _commands
from prism_plan import errors
from prism_plan.contracts import registry


class PluginGroup(click.Group):
    """A group whose plug-in sub-commands are imported only when one is run (or its own help shown).

    ``--help`` lists them from the entry-point metadata alone, so asking for help
    (or ``list``) imports no plug-in module, nor torch.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.lazy: dict[str, str] = {}  # command name -> entry-point name in prism_plan.commands

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*self.commands, *self.lazy})

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands and cmd_name in self.lazy:
            self.add_command(_load_command(self.lazy[cmd_name], cmd_name), cmd_name)
        return self.commands.get(cmd_name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """As click's, but a plug-in command not yet imported shows its entry point, not its help."""
        names = [n for n in self.list_commands(ctx) if n in self.lazy or not self.commands[n].hidden]
        if not names:
            return
        limit = formatter.width - 6 - max(len(n) for n in names)
        rows = []
        for name in names:
            command = self.commands.get(name)
            if command is not None:
                rows.append((name, command.get_short_help_str(limit)))
            else:
                info = registry.resolve("command", self.lazy[name])
                rows.append((name, f"(plug-in: {info.target}; --help for its help)"))
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=PluginGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(package_name="prism-plan")
@click.option("--debug", is_flag=True, help="Show the full traceback of a plug-in failure or internal error.")
def main(debug: bool) -> None:
    """prism-plan: world models x planners for navigation under partial observability.

    `prism-plan compare` with no options runs the PRISM paper's experiment.
    """
    if debug:
        errors.DEBUG["on"] = True


@main.group(cls=PluginGroup)
def train() -> None:
    """Train the learned parts; each learned plug-in registers its own `train NAME`."""


GROUPS: dict[str, PluginGroup] = {"train": train}


def _broken(name: str, reason: str) -> click.Command:
    @click.command(name, help=f"(unavailable: {reason})", context_settings={"ignore_unknown_options": True})
    @click.argument("args", nargs=-1, type=click.UNPROCESSED)
    def command(args: tuple[str, ...]) -> None:
        raise click.ClickException(f"command {name!r} is unavailable: {reason}")

    return command


def _load_command(name: str, leaf: str) -> click.Command:
    """The plug-in command an entry point names, or one that says why it is unavailable."""
    try:
        command = registry.load("command", name)
    except registry.PluginError as exc:
        return _broken(leaf, str(exc))
    if not isinstance(command, click.Command):
        return _broken(leaf, f"entry point {name!r} is not a click command")
    return command


def _register() -> None:
    for info in sorted(pkgutil.iter_modules(_commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{_commands.__name__}.{info.name}")
        command = getattr(module, "command", None)
        if command is not None:
            main.add_command(command)
    for name in registry.names("command"):  # metadata only: imported when run
        group_name, _, leaf = name.rpartition(".")
        group = GROUPS.get(group_name, main) if group_name else main
        group.lazy[leaf] = name


_register()


def run() -> None:  # pragma: no cover - thin wrapper for python -m
    sys.exit(main())
