"""Options and parsers shared by every command, core or plug-in: one rule each."""

from __future__ import annotations

from typing import Any

import click

from prism_plan.core.seeds import parse_seeds  # noqa: F401  (the options' seed lists)


def profile_option(help_text: str = "Configuration profile: paper = the paper's budgets; quick = minutes; "
                                     "smoke = seconds.") -> Any:
    """``--profile``, the same choice in every command."""
    from prism_plan.runs.config import PROFILE_NAMES

    return click.option("--profile", type=click.Choice(PROFILE_NAMES), default="paper", show_default=True,
                        help=help_text)


def device_option() -> Any:
    """``--device``, the same default (``auto``) in every command."""
    return click.option("--device", default="auto", show_default=True,
                        help="auto (the GPU when present), cpu, or cuda[:N].")
