"""Compile the planners' kernels once, before any budget starts, with a line while it takes long.

A planner plug-in warms what it needs in ``from_context`` (A* and D* Lite compile
or load their numba kernels there, see :func:`planners.astar.warm_for`), which
every worker runs before its first timed call.  On a fresh clone that is a cold
compilation (about 21 CPU-seconds for A* and D* Lite together: 21 s of wall time on
a 2-core machine at load 1.5, 73 s at load 20-30), and with a pool of workers each
would compile the same kernels at once.
:func:`warm_planners` builds each planner of the run once in the calling process
first: it compiles into numba's cache (:mod:`prism_plan.caches`) and the workers
then only load it.  When that takes more than :data:`NOTICE_AFTER_S`, a progress
line says so; a warm cache loads in well under that and prints nothing.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable
from typing import Any, TextIO

#: Seconds of warming after which the progress line appears (a warm cache loads in about 0.6 CPU s).
NOTICE_AFTER_S = 3.0


def warm_planners(names: Iterable[str], config: Any, *, stream: TextIO | None = None) -> float:
    """Build each named planner plug-in (estimate 0) here: its ``from_context`` warms its kernels.

    Returns the seconds spent.  A planner that fails to build is skipped here: the run reports it where it is used.
    """
    from prism_plan import caches
    from prism_plan.runs.harness import build

    names = list(dict.fromkeys(names))
    if not names:
        return 0.0
    out = stream if stream is not None else sys.stderr
    noticed = threading.Event()

    def notice() -> None:
        noticed.set()
        out.write(f"compiling planner kernels for {', '.join(names)} (a first run only: about 20 CPU-seconds; "
                  f"later runs load them from {caches.numba_cache_dir()}) ...\n")
        out.flush()

    timer = threading.Timer(NOTICE_AFTER_S, notice)
    timer.daemon = True
    t0 = time.perf_counter()
    timer.start()
    try:
        for name in names:
            try:
                build("planner", name, config, 0)  # kept in the harness's cache: the run reuses it
            except Exception:  # noqa: BLE001, S112 - a broken plug-in is reported by the run that uses it
                continue
    finally:
        timer.cancel()
    spent = time.perf_counter() - t0
    if noticed.is_set():
        out.write(f"planner kernels ready in {spent:.1f} s\n")
        out.flush()
    return spent
