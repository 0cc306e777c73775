"""Turning user mistakes into one-line errors at the command line."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import click

F = TypeVar("F", bound=Callable[..., Any])


class UserError(ValueError):
    """A mistake in what the user asked for; the message says what is accepted."""


def user_errors(fn: F) -> F:
    """Decorate a click command so that bad input exits 2 with one line, no traceback.

    ``ValueError`` (and so ConfigError, PluginError, UserError, InvalidCheckpoint...)
    and ``FileNotFoundError`` are user-facing by convention in this package.
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (ValueError, FileNotFoundError) as exc:
            raise click.UsageError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None

    return wrapper  # type: ignore[return-value]
