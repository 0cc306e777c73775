"""A time limit on a plug-in call that never returns (a planner stuck in a loop or a sleep).

The limit is a real-time interval timer (``SIGALRM``) whose handler raises
:class:`TimeLimitExceeded` in the calling thread.  It interrupts Python code
and interruptible waits; a C extension that holds the interpreter for the
whole call is interrupted only when it returns, and is then recorded as over
budget all the same.  Signals reach only the main thread, so elsewhere (a
thread pool) the limit is checked after the call, as before.

The deadline cannot be lost: after the first alarm the timer repeats every
:data:`REPEAT_S` until the block ends.  An exception raised where Python
cannot deliver it (a weakref callback or ``__del__``: "Exception ignored") or
caught by the plug-in itself is followed by another, so a planner that hangs
after losing one alarm is still stopped, not only noticed once it returns.
"""

from __future__ import annotations

import math
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


class TimeLimitExceeded(Exception):
    """The guarded call ran past its time limit."""


_armed = False
#: Seconds between the repeats of an alarm that fired while the block still runs.
REPEAT_S = 0.05


def _on_alarm(signum: int, frame: object) -> None:
    if _armed:
        raise TimeLimitExceeded()


def _usable() -> bool:
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


@contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    """Raise :class:`TimeLimitExceeded` inside the block once ``seconds`` have passed."""
    global _armed
    if not (seconds > 0 and math.isfinite(seconds)) or not _usable():
        yield
        return
    if signal.getsignal(signal.SIGALRM) is not _on_alarm:
        previous = signal.signal(signal.SIGALRM, _on_alarm)
        if previous not in (signal.SIG_DFL, signal.SIG_IGN, None, _on_alarm):
            signal.signal(signal.SIGALRM, previous)  # someone else's alarm: leave it, check after the call
            yield
            return
    _armed = True
    signal.setitimer(signal.ITIMER_REAL, seconds, REPEAT_S)
    try:
        yield
    finally:
        _armed = False  # first: a signal arriving now raises nothing
        signal.setitimer(signal.ITIMER_REAL, 0)
