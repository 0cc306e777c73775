"""CPU burner processes for the tests that check rows do not depend on the machine's load."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def cpu_burners(n: int | None = None) -> Iterator[list[subprocess.Popen]]:
    """``n`` processes (default: 2 per core) that spin until the block ends; each is ended by its id."""
    n = n if n is not None else 2 * (os.cpu_count() or 1)
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        time.sleep(0.2)  # let them start spinning
        assert all(p.poll() is None for p in procs)
        yield procs
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()
