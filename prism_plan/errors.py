"""How failures reach the command line: user mistakes, plug-in failures and internal errors.

- A :class:`UserError` (and its subclasses: ConfigError, PluginError,
  RunFolderError, CheckpointError, ...) is a mistake in what the user asked
  for: one line that says what is accepted, exit 2.
- A plug-in that raises during a run is not the user's mistake: one line that
  names the plug-in and the condition, exit 1.
- Anything else is an internal error: one line naming the exception, exit 1.
- Ctrl-C: "interrupted", exit 130.  So is any error raised while a
  KeyboardInterrupt was being handled (its ``__context__``), or after Ctrl-C
  reached the command: a C extension may swallow the KeyboardInterrupt and
  raise something else instead (torch, inside safetensors while a checkpoint
  loads: "could not determine the shape of object type 'torch.storage.UntypedStorage'",
  which read as a corrupt checkpoint).  Neither is the user's bad input.

``prism-plan --debug COMMAND`` (or ``PRISM_PLAN_DEBUG=1``) shows the traceback
of the last two kinds instead.
"""

from __future__ import annotations

import errno
import functools
import os
import signal
import threading
from collections.abc import Callable
from typing import Any, TypeVar

import click

F = TypeVar("F", bound=Callable[..., Any])

#: Set by ``prism-plan --debug``.
DEBUG = {"on": bool(os.environ.get("PRISM_PLAN_DEBUG"))}


class UserError(ValueError):
    """A mistake in what the user asked for; the message says what is accepted."""


class PluginRaised(RuntimeError):
    """A plug-in raised while it ran (not the user's mistake); the message names the plug-in."""


class Interrupted(click.ClickException):
    """Ctrl-C: the message says what was saved; exit 130."""

    exit_code = 130

    def show(self, file: Any = None) -> None:
        click.echo(f"interrupted: {self.message}", err=True)


def _first_line(exc: BaseException) -> str:
    text = str(exc)
    return text.splitlines()[0] if text else type(exc).__name__


#: OSError codes of a place the user may not write to (``--out`` on a read-only folder or file system).
_NOT_PERMITTED = (errno.EACCES, errno.EPERM, errno.EROFS)


def _not_permitted(exc: OSError) -> str:
    where = f"{exc.filename!r}" if exc.filename is not None else "a path"
    reason = (exc.strerror or type(exc).__name__).lower()
    return (f"{reason}: {where} (a place this user may not write to or read; choose another --out, "
            "or fix the path's permissions)")


#: Whether Ctrl-C (SIGINT) reached this process while a command ran (set by :func:`_on_sigint`).
_SIGINT = {"seen": False}


def _on_sigint(signum: int, frame: Any) -> None:
    """Python's own SIGINT behaviour, remembered: the KeyboardInterrupt may be swallowed below."""
    _SIGINT["seen"] = True
    raise KeyboardInterrupt


def interrupted(exc: BaseException | None = None) -> bool:
    """Whether Ctrl-C reached the running command, or ``exc`` arose while a KeyboardInterrupt was handled."""
    seen: set[int] = set()
    todo = [exc]
    while todo:
        e = todo.pop()
        if e is None or id(e) in seen:
            continue
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        todo += [e.__context__, e.__cause__]
    return _SIGINT["seen"]


def _remember_sigint() -> Callable[[], None]:
    """Install :func:`_on_sigint` for one command (main thread, over Python's default handler only);
    returns the function that puts the default back."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        return lambda: None
    _SIGINT["seen"] = False
    signal.signal(signal.SIGINT, _on_sigint)
    return lambda: signal.signal(signal.SIGINT, signal.default_int_handler)


def _stop_if_interrupted(exc: BaseException) -> None:
    if interrupted(exc):
        raise Interrupted("stopped before finishing") from None


def user_errors(fn: F) -> F:
    """Decorate a click command with the policy above."""
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        restore = _remember_sigint()
        try:
            return fn(*args, **kwargs)
        except (click.ClickException, click.exceptions.Exit, click.exceptions.Abort):
            raise
        except (UserError, FileNotFoundError) as exc:
            _stop_if_interrupted(exc)
            raise click.UsageError(_first_line(exc)) from None
        except PluginRaised as exc:
            _stop_if_interrupted(exc)
            if DEBUG["on"]:
                raise
            raise click.ClickException(f"{_first_line(exc)} (rerun with prism-plan --debug for the traceback)") \
                from None
        except KeyboardInterrupt:
            raise Interrupted("stopped before finishing") from None
        except Exception as exc:
            _stop_if_interrupted(exc)
            if isinstance(exc, OSError) and exc.errno in _NOT_PERMITTED:
                raise click.UsageError(_not_permitted(exc)) from None
            if DEBUG["on"]:
                raise
            raise click.ClickException(f"internal error: {type(exc).__name__}: {_first_line(exc)} "
                                       "(rerun with prism-plan --debug for the traceback)") from None
        finally:
            restore()

    return wrapper  # type: ignore[return-value]
