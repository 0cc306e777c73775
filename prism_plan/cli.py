"""The ``prism-plan`` command line.

Sub-commands live one per module in :mod:`prism_plan.commands`; each module
exposes ``command`` (a click command) and optionally ``GROUP = "train"`` to sit
under ``prism-plan train``.  User mistakes (:class:`UsageError` and the
library's ``ValueError`` subclasses for bad input) print one line and exit 2.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import click

from prism_plan import commands as _commands


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(package_name="prism-plan")
def main() -> None:
    """prism-plan: world models x planners for navigation under partial observability.

    `prism-plan compare` with no options runs the PRISM paper's experiment.
    """


@main.group()
def train() -> None:
    """Train the learned parts (GAN world model, DQN baselines)."""


def _register() -> None:
    for info in sorted(pkgutil.iter_modules(_commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{_commands.__name__}.{info.name}")
        command = getattr(module, "command", None)
        if command is None:
            continue
        (train if getattr(module, "GROUP", None) == "train" else main).add_command(command)


_register()


def run() -> None:  # pragma: no cover - thin wrapper for python -m
    sys.exit(main())
