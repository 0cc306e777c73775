"""Options and parsers shared by every command, core or plug-in: one rule each."""

from __future__ import annotations

from typing import Any

import click

from prism_plan.errors import UserError


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """``"1-5"``, ``"1,3,5"`` or ``"1-3,7"`` -> the listed checkpoint numbers (distinct, >= 1), in order."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if lo > hi:
                    raise ValueError
                seeds.extend(range(lo, hi + 1))
            elif part:
                seeds.append(int(part))
        except ValueError:
            raise UserError(f"{option} {text!r}: expected positive integers, ranges and lists such as "
                            "'1-5' or '1,3,5'") from None
    if not seeds or min(seeds) < 1:
        raise UserError(f"{option} {text!r}: expected positive integers such as '1-5' or '1,3,5'")
    if len(set(seeds)) != len(seeds):
        raise UserError(f"{option} {text!r}: a seed is listed twice; list each once")
    return seeds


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
