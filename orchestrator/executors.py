"""Where independent jobs run: local worker processes or a Dask distributed cluster.

Generic (nothing of helicopters): :func:`open_executor` gives an object with ``submit(fn,
*args)`` returning a future and ``as_completed(futures)`` yielding them as they finish; a
future's ``result()`` returns the value or raises the job's exception, so one failed job loses
no other.

``process``
    ``concurrent.futures.ProcessPoolExecutor`` with the ``spawn`` start method (a fresh
    interpreter per worker, no inherited FMU state), ``jobs`` workers.
``dask``
    ``dask.distributed.Client`` connected to ``scheduler`` (``tcp://host:port``), or, without
    an address, to a ``LocalCluster`` of ``jobs`` worker processes with one thread each.  The
    functions and their arguments are pickled by reference: every worker needs this package
    installed, and the paths passed (system file, output folder) must be the same on the
    workers (a shared file system).  Needs the ``dask`` extra.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures import as_completed as _cf_as_completed
from contextlib import contextmanager

#: Executor kinds of :func:`open_executor`.
EXECUTORS = ("process", "dask")


class ExecutorError(ValueError):
    """A wrong executor choice or a missing optional dependency (one line)."""


class _ProcessExecutor:
    def __init__(self, pool: ProcessPoolExecutor) -> None:
        self._pool = pool
        self.description = f"{pool._max_workers} local worker process(es)"

    def submit(self, fn: Callable, *args) -> Future:
        return self._pool.submit(fn, *args)

    @staticmethod
    def as_completed(futures: Iterable[Future]) -> Iterator[Future]:
        return _cf_as_completed(list(futures))


class _DaskExecutor:
    def __init__(self, client, description: str) -> None:
        self._client = client
        self.description = description

    def submit(self, fn: Callable, *args):
        # pure=False: a rerun of the same case is a new job, never a cached result
        return self._client.submit(fn, *args, pure=False)

    @staticmethod
    def as_completed(futures):
        from dask.distributed import as_completed

        return as_completed(list(futures))


def import_distributed():
    """``dask.distributed``, or ExecutorError naming the extra to install."""
    try:
        import dask.distributed as distributed
    except ImportError as exc:
        raise ExecutorError(f"--executor dask needs the dask extra: pip install "
                            f"'acsr-cosim[dask]' (or 'dask[distributed]'); {exc}") from None
    return distributed


def check_executor(kind: str, jobs: int, scheduler: str | None) -> None:
    """Validate an executor choice before any job starts (ExecutorError naming the option)."""
    if kind not in EXECUTORS:
        raise ExecutorError(f"executor = {kind!r} is not one of {', '.join(EXECUTORS)}")
    if jobs < 1:
        raise ExecutorError(f"jobs = {jobs} is outside the valid range 1..")
    if kind == "process" and scheduler:
        raise ExecutorError("--scheduler is only used with --executor dask")
    if kind == "dask":
        import_distributed()


@contextmanager
def open_executor(kind: str = "process", jobs: int = 1, scheduler: str | None = None,
                  connect_timeout_s: float = 30.0):
    """Context manager yielding an executor (see the module docstring).

    Parameters
    ----------
    kind : str
        ``process`` or ``dask``.
    jobs : int
        Local worker processes (``process``; ``dask`` without a scheduler), >= 1.
    scheduler : str, optional
        Dask scheduler address (``tcp://host:port``).
    connect_timeout_s : float
        How long to wait for the Dask scheduler [s].
    """
    check_executor(kind, jobs, scheduler)
    if kind == "process":
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
            yield _ProcessExecutor(pool)
        return
    distributed = import_distributed()
    if scheduler:
        try:
            client = distributed.Client(scheduler, timeout=connect_timeout_s)
        except OSError as exc:
            raise ExecutorError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        try:
            yield _DaskExecutor(client, f"Dask scheduler {scheduler}")
        finally:
            client.close()
        return
    cluster = distributed.LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    try:
        yield _DaskExecutor(client, f"Dask LocalCluster of {jobs} worker process(es)")
    finally:
        client.close()
        cluster.close()
