"""Executors: where a study's tasks run.

* :class:`LocalExecutor` (``"local"``, the default): the tasks on this machine's cores, one
  worker process per core, each task batched through the compiled core. The workers leave
  Ctrl-C to the driver, which stops them without waiting for their tasks, and they exit when
  the driver dies, even by ``kill -9`` (:func:`exit_with_parent`).
* :class:`RayExecutor` (``"ray"``, the ``[distributed]`` extra): one Ray task per chunk, one CPU
  each, on a local Ray (``address=None``) or a cluster (``address="auto"`` or
  ``"ray://host:10001"``); a task whose worker dies is retried (``max_retries``).

Both run :func:`fpb_env.studies.work.run_task` on the same tasks, so their rows are equal bit
for bit (only ``wall_time_s`` differs). ``map`` yields each task's result as it completes.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import Any

from .plan import Task
from .work import Context, run_task

__all__ = ["EXECUTORS", "LocalExecutor", "RayExecutor", "make_executor"]


class LocalExecutor:
    """The tasks on this machine (see the module doc).

    Parameters
    ----------
    workers : int, optional
        Worker processes, each running whole tasks on one core (default: the cores this process
        may use). 1: every task in this process. Whole tasks per process, not numba's threads
        within a task: the rows of a task step in lockstep, and on a shared machine threads
        that wait for their time slice at every step stalled all of them (measured on the
        project VM at load 3: 0.32 M bridge-steps/s on 2 threads against 1.6 M on one).
    """

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        if workers is None:
            workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be a positive integer, got {workers!r}")
        self.workers = workers
        self.init_seconds = 0.0

    def map(self, tasks: Iterable[Task], ctx: Context) -> Iterator[dict[str, Any]]:
        """Each task's result (``run_task``), as it completes."""
        tasks = list(tasks)
        n = min(self.workers, len(tasks))
        if n <= 1:
            for t in tasks:
                yield run_task(t, ctx, False)
            return
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        t0 = time.perf_counter()
        # fork where there is one: the workers start with the compiled kernels and the user's
        # script is not re-imported (spawn would re-run a script without a __main__ guard)
        method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
        pool = ProcessPoolExecutor(n, mp_context=mp.get_context(method), initializer=_set_context,
                                   initargs=(ctx, os.getpid()))  # fmt: skip
        futures = [pool.submit(_pool_task, t) for t in tasks]
        self.init_seconds = time.perf_counter() - t0
        finished = False
        try:
            for fut in as_completed(futures):
                yield fut.result()
            finished = True
        finally:
            if finished:
                pool.shutdown(wait=True)
            else:  # Ctrl-C, an error, or the caller stopped: the running tasks are not waited for
                # (no future is cancelled here: the pool's manager thread, finding its workers
                # gone, sets an exception on every pending future, and a cancelled one raised
                # InvalidStateError in that thread on Python 3.11)
                for proc in list((getattr(pool, "_processes", None) or {}).values()):
                    proc.terminate()
                pool.shutdown(wait=False)

    def close(self) -> None:
        """Nothing to release (the pool closes with ``map``)."""


_CONTEXT: Context | None = None
PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _set_context(ctx: Context, driver_pid: int) -> None:
    """A pool worker's start: the study's context, Ctrl-C left to the driver (which stops the
    pool and says how to resume), and an exit when the driver dies (:func:`exit_with_parent`)."""
    global _CONTEXT
    _CONTEXT = ctx
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(driver_pid)


def exit_with_parent(parent_pid: int, poll_s: float = 1.0) -> str:
    """Make this process exit when ``parent_pid`` (its parent) dies, even by ``kill -9``.

    On Linux the kernel sends SIGKILL at the parent's death (``prctl(PR_SET_PDEATHSIG)``);
    elsewhere, or if that call fails, a daemon thread polls ``os.getppid()`` every ``poll_s`` [s]
    and exits the process once it changes (the orphan is re-parented). Without it a killed
    driver left its workers running for minutes, ~170 MB each. Returns the means used
    (``"prctl"`` or ``"thread"``).
    """
    how = "thread"
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                how = "prctl"
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the death signal was armed
        os._exit(1)
    if how == "thread":

        def watch() -> None:
            while os.getppid() == parent_pid:
                time.sleep(poll_s)
            os._exit(1)

        threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
    return how


def _pool_task(task: Task) -> dict[str, Any]:
    return run_task(task, _CONTEXT, False)


def _remote_task(task: Task, ctx: Context) -> dict[str, Any]:
    # one CPU per Ray task: the rows on the calling thread
    return run_task(task, ctx, False)


def _remote_warm(ctx: Context, hold_s: float) -> int:
    """Import the package and load the kernels in a Ray worker; held for ``hold_s`` so that the
    warm-up tasks run side by side, one per worker."""
    from .runner import warm_kernels

    warm_kernels(ctx.study.env_id, ctx.records[0])
    time.sleep(hold_s)
    return os.getpid()


class RayExecutor:
    """Ray tasks over the chunks (see the module doc).

    Parameters
    ----------
    address : str, optional
        None: start a local Ray (``num_cpus``); ``"auto"`` or ``"ray://..."``: join a cluster.
        Ignored if Ray is already initialised in this process.
    max_retries : int
        Retries of a task whose worker dies.
    num_cpus : int, optional
        CPUs of a local Ray (default: all).
    warm_workers : bool
        Before the tasks, start one worker per CPU of the cluster and load the compiled kernels
        in each (a worker's first import and cache load take seconds); that time counts as the
        executor's start (``init_seconds``), as ``ray.init`` does.
    """

    name = "ray"

    def __init__(self, address: str | None = None, max_retries: int = 3, num_cpus: int | None = None,
                 warm_workers: bool = True) -> None:  # fmt: skip
        if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
            raise ValueError(f"max_retries must be an integer >= 0, got {max_retries!r}")
        self.address = address
        self.max_retries = max_retries
        self.num_cpus = num_cpus
        self.warm_workers = bool(warm_workers)
        self.init_seconds = 0.0
        self._started = False

    def _init(self) -> Any:
        try:
            import ray
        except ImportError as exc:
            raise ImportError('executor "ray" needs Ray: pip install "fpb_env[distributed]"') from exc
        if not ray.is_initialized():
            kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if self.address is None:
                kw["num_cpus"] = self.num_cpus
            ray.init(address=self.address, **kw)
            self._started = True
        return ray

    def map(self, tasks: Iterable[Task], ctx: Context) -> Iterator[dict[str, Any]]:
        """Each task's result as its Ray task completes (pending tasks are cancelled if the
        caller stops early)."""
        t0 = time.perf_counter()
        ray = self._init()
        ctx_ref = ray.put(ctx)
        if self.warm_workers:
            warm = ray.remote(num_cpus=1, max_retries=self.max_retries)(_remote_warm)
            n = max(1, int(ray.cluster_resources().get("CPU", 1)))
            ray.get([warm.remote(ctx_ref, 0.5) for _ in range(n)])
        self.init_seconds = time.perf_counter() - t0
        remote = ray.remote(num_cpus=1, max_retries=self.max_retries)(_remote_task)
        pending = {remote.remote(t, ctx_ref): t for t in tasks}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    pending.pop(ref)
                    yield ray.get(ref)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def close(self) -> None:
        """Shut down the Ray this executor started (not one it joined)."""
        if self._started:
            import ray

            ray.shutdown()
            self._started = False


EXECUTORS = {"local": LocalExecutor, "ray": RayExecutor}


def make_executor(executor: Any = "local", address: str | None = None, max_retries: int = 3) -> Any:
    """An executor from a name (``"local"``, ``"ray"``) or the object itself."""
    if isinstance(executor, str):
        if executor not in EXECUTORS:
            raise ValueError(f"executor must be one of {sorted(EXECUTORS)}, got {executor!r}")
        if executor == "ray":
            return RayExecutor(address=address, max_retries=max_retries)
        if address is not None:
            raise ValueError(f"address={address!r} is for executor 'ray', not 'local'")
        return LocalExecutor()
    if not hasattr(executor, "map"):
        raise ValueError(f"executor must be 'local', 'ray' or an object with map(tasks, ctx), got {executor!r}")
    return executor
