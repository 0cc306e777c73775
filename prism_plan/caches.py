"""Where compiled artefacts go: the user cache directory, never the source tree.

numba's ``cache=True`` kernels (:mod:`planners.gridsearch`, :mod:`planners.gridpacked`,
:mod:`planners.dstar_kernels`) write their compiled code beside the source
(``planners/__pycache__/*.nbi``) unless told otherwise.  A non-editable install
into a read-only site-packages then cannot cache, and every process compiles the
kernels again (tens of seconds on a loaded 2-core machine: more than any planner
budget).  :func:`configure` points numba at ``<user cache dir>/prism-plan/numba``
(``platformdirs.user_cache_dir``) before a kernel module is imported; a
``NUMBA_CACHE_DIR`` the user set is kept.  ``PRISM_PLAN_CACHE_DIR`` moves the
whole prism-plan cache (tests use it for an empty cache).

The variable is set in ``os.environ`` so that worker processes (forked or
spawned) inherit it; numba's own configuration is updated too when numba was
already imported by someone else.  numba keys each cache entry by the source
file's path and time stamp, so installs and checkouts side by side never share
an entry.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

#: Overrides the prism-plan cache root (default: platformdirs' user cache dir for "prism-plan").
ROOT_ENV = "PRISM_PLAN_CACHE_DIR"
NUMBA_ENV = "NUMBA_CACHE_DIR"

_chosen: list[Path] = []


def cache_root() -> Path:
    """prism-plan's cache root: ``$PRISM_PLAN_CACHE_DIR`` or the user cache directory."""
    given = os.environ.get(ROOT_ENV, "").strip()
    if given:
        return Path(given).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("prism-plan", appauthor=False))


def numba_cache_dir() -> Path:
    """The directory numba caches compiled kernels in (the user's ``NUMBA_CACHE_DIR`` when set)."""
    given = os.environ.get(NUMBA_ENV, "").strip()
    return Path(given).expanduser() if given else cache_root() / "numba"


def configure() -> Path:
    """Point numba's cache at :func:`numba_cache_dir`; call before the first compiled import.

    Idempotent.  Returns the directory.  Creating it may fail (a read-only home):
    numba then falls back to its own locators and, failing those, compiles
    without caching; nothing here raises for it.
    """
    if _chosen:
        return _chosen[0]
    path = numba_cache_dir()
    os.environ[NUMBA_ENV] = str(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        pass
    numba = sys.modules.get("numba")
    if numba is not None:  # imported before us: its configuration already read the environment
        numba.config.CACHE_DIR = str(path)
    _chosen.append(path)
    return path
