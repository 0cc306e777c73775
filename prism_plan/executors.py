"""Where units of work run: this process, a local process pool, or a Ray cluster.

Every backend is a :class:`concurrent.futures.Executor` (``submit`` returns a
``Future``), so :func:`execute` drives them all the same way: a bounded number
of units in flight, rows handed to the caller as each unit finishes, and only
the caller (the driver) writing the results database.  A unit is a pure
function of its inputs, so every backend gives the same rows.

- ``local``: in this process, one unit at a time.
- ``processes``: a pool of spawned processes on this machine.  Each worker exits
  when the driver dies (Linux parent-death signal, and a watcher thread that
  polls the parent's pid everywhere), so a killed ``compare`` leaves no orphans.
- ``ray``: Ray tasks (optional extra, ``pip install -e ".[ray]"``, imported only
  here).  With no address a local Ray instance is started for the run; ``auto``
  joins the running cluster; anything else is passed to ``ray.init(address=...)``.
  A task whose worker process dies is retried by Ray (``RAY_TASK_RETRIES``
  times); a unit's rows reach the driver once, from the attempt that finished.

Workers run episodes on one torch thread: the learned models are small, and on
a busy machine intra-op threads stalled episodes by up to 10x.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from multiprocessing import get_context
from typing import TYPE_CHECKING, Any

from prism_plan.errors import UserError
from prism_plan.settings import EXECUTORS

if TYPE_CHECKING:
    from prism_plan.config import Config
    from prism_plan.harness import WorkUnit

__all__ = ["EXECUTORS", "LocalExecutor", "RayExecutor", "execute", "open_executor"]

#: Retries of a Ray task whose worker process died (Ray's own default is 3 as well).
RAY_TASK_RETRIES = 3
#: How often a pool worker checks that its parent is still alive.
PARENT_POLL_S = 0.5


class LocalExecutor(Executor):
    """Runs each submitted call at once, in this process; the returned Future is already done."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:  # KeyboardInterrupt and SystemExit propagate at once
            fut.set_exception(exc)
        return fut


def _one_torch_thread() -> None:
    # Set through the environment, which torch reads when a plug-in first imports it:
    # importing torch here would cost every worker seconds even for plug-ins without it.
    os.environ["OMP_NUM_THREADS"] = "1"
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def _exit_with_parent(parent_pid: int) -> None:
    """End this process when ``parent_pid`` is no longer its parent (the driver died).

    Linux's parent-death signal fires when the *thread* that started the worker
    ends; the pool starts workers from the thread that submits (the driver's main
    thread in ``compare``).  The watcher thread covers other platforms and callers.
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal

            pr_set_pdeathsig = 1
            ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the watcher still runs
            pass

    def watch() -> None:
        while os.getppid() == parent_pid:
            threading.Event().wait(PARENT_POLL_S)
        os._exit(1)

    if os.getppid() != parent_pid:  # the driver died before this worker got here
        os._exit(1)
    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _worker_init(parent_pid: int | None = None) -> None:
    """Initializer of a pool worker: one torch thread, and exit when the driver dies."""
    _one_torch_thread()
    if parent_pid is not None:
        _exit_with_parent(parent_pid)


def _ray_call(fn: Callable[..., Any], *args: Any) -> Any:
    """The body of every Ray task: one torch thread in the worker, then the call."""
    _one_torch_thread()
    return fn(*args)


class RayExecutor(Executor):
    """Submits calls as Ray tasks; ``Future``s come from the tasks' object refs."""

    def __init__(self, workers: int, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise UserError('--executor ray needs Ray, which is not installed: pip install -e ".[ray]"') from None
        self._ray = ray
        self._started = False
        if not ray.is_initialized():
            common = {"include_dashboard": False, "logging_level": "WARNING", "log_to_driver": False}
            try:
                if address is None:
                    ray.init(address="local", num_cpus=workers,
                             runtime_env={"env_vars": {"OMP_NUM_THREADS": "1"}}, **common)
                else:
                    ray.init(address=address, **common)
            except ConnectionError as exc:
                raise UserError(f"--ray-address {address}: no Ray cluster to join ({exc}); start one with "
                                "`ray start --head`, or leave --ray-address out to start a local instance") from None
            self._started = True
        self._task = ray.remote(_ray_call).options(num_cpus=1, max_retries=RAY_TASK_RETRIES,
                                                   retry_exceptions=False)

    @property
    def cpus(self) -> int:
        """CPUs of the cluster (each task takes one)."""
        return max(1, int(self._ray.cluster_resources().get("CPU", 1)))

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        if kwargs:
            raise TypeError("RayExecutor.submit takes positional arguments only")
        return self._task.remote(fn, *args).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()
            self._started = False


@contextmanager
def open_executor(name: str, workers: int, ray_address: str | None = None) -> Iterator[tuple[Executor, int]]:
    """The executor called ``name`` and how many units to keep in flight on it; shut down on exit."""
    if name not in EXECUTORS:
        raise UserError(f"unknown executor {name!r}; accepted: {', '.join(EXECUTORS)}")
    if ray_address is not None and name != "ray":
        raise UserError(f"--ray-address needs --executor ray (the executor is {name})")
    if name == "local":
        import torch

        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            yield LocalExecutor(), 1
        finally:
            torch.set_num_threads(threads)
    elif name == "processes":
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                                 initializer=_worker_init, initargs=(os.getpid(),)) as pool:
            yield pool, 2 * workers
    else:
        ray_pool = RayExecutor(workers, ray_address)
        try:
            yield ray_pool, 2 * ray_pool.cpus
        finally:
            ray_pool.shutdown()


def execute(units: Sequence[WorkUnit], config: Config, workers: int,
            on_rows: Callable[[WorkUnit, list[dict[str, Any]]], None], *,
            executor: str | None = None, ray_address: str | None = None) -> None:
    """Run units on ``executor``; hand each unit's rows to ``on_rows`` as it finishes.

    ``executor`` None means the configured one (``harness.executor``, by default ``processes``); ``processes`` with one worker or one
    unit runs in this process (a pool of one gains nothing).  At most two units per worker (per Ray CPU) are in flight,
    so rows reach the store as units finish, not at the end.
    """
    from prism_plan.harness import run_unit

    executor = executor or getattr(config.harness, "executor", None) or "processes"
    if executor == "processes" and (workers <= 1 or len(units) <= 1):
        executor = "local"
    with open_executor(executor, workers, ray_address) as (pool, in_flight):
        queue: Iterator[WorkUnit] = iter(units)
        running: dict[Future, WorkUnit] = {}

        def top_up() -> None:
            while len(running) < in_flight:
                unit = next(queue, None)
                if unit is None:
                    return
                running[pool.submit(run_unit, unit, config)] = unit

        top_up()
        while running:
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                unit = running.pop(fut)
                on_rows(unit, fut.result())
            top_up()
