"""Where independent jobs run: this machine's cores, or a Dask cluster.

Both are a `concurrent.futures.Executor` (`submit`, `map`, futures for `as_completed`), so the
callers (`rms sweep`, `rms omct`) do not know which one they got:

- by default a `ProcessPoolExecutor` of `workers` processes (default: the machine's cores),
  started by a fork server (a fork of the multi-threaded caller could deadlock in the child);
- with `scheduler` (`tcp://HOST:PORT`) a dask.distributed `Client` of that scheduler, through
  its `concurrent.futures` face (`Client.get_executor`). Its workers need this project installed
  (the jobs are functions of `app`), e.g. `dask worker tcp://HOST:PORT --nworkers 2 --nthreads 1`
  on each machine (docs/sweeps.md#on-a-dask-cluster).

Leaving the context cancels what has not started and waits for what is running; leaving it by an
exception (Ctrl-C, SIGTERM) ends the local workers and what they run at once.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from typing import TYPE_CHECKING

from app.errors import UsageError

if TYPE_CHECKING:  # distributed is imported only for a cluster
    from distributed import Client

CONNECT_TIMEOUT_S = 5.0
"""How long to wait for the scheduler to answer."""
WORKER_TIMEOUT_S = 60.0
"""How long to wait for the cluster's first worker."""
ABANDON_S = 2.0
"""How long a stopped sweep waits for its workers and their trials to end, s (the stop's
deadline, app/interrupt.py, follows half a second later)."""


@contextmanager
def executor(workers: int | None = None, scheduler: str | None = None) -> Iterator[Executor]:
    """The local process pool, or the Dask cluster at `scheduler` (module docstring); a
    UsageError when the scheduler does not answer or has no workers (nothing is started)."""
    if scheduler is None:
        pool = ProcessPoolExecutor(
            max_workers=workers or os.cpu_count() or 1,
            mp_context=multiprocessing.get_context("forkserver"),
            initializer=_leave_ctrl_c_to_the_caller,
        )
        try:
            yield pool
        except BaseException:  # Ctrl-C, SIGTERM, a failure: end what runs, now
            _abandon(pool)
            raise
        pool.shutdown(wait=True)
        return
    client = _connect(scheduler)
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()  # cancels what it still waits for; running tasks end on the cluster


def _leave_ctrl_c_to_the_caller() -> None:
    """In each worker: a Ctrl-C reaches the whole process group, and the caller ends its
    workers itself (`_abandon`), so that no worker goes on to its next job meanwhile."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _abandon(pool: ProcessPoolExecutor) -> None:
    """Cancel the jobs not started, end the workers (SIGTERM; a trial's process ends with its
    worker, closing its recording: app/interrupt.py) and wait up to ABANDON_S for them and for
    what they started."""
    import psutil

    workers = list(pool._processes.values())  # noqa: SLF001 - no public way before Python 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    tree = [p for w in workers for p in _with_children(psutil, w.pid)]
    for w in workers:
        w.terminate()
    psutil.wait_procs(tree, timeout=ABANDON_S)


def _with_children(psutil, pid: int) -> list:
    """The process `pid` and every process below it (none if it has ended already)."""
    try:
        proc = psutil.Process(pid)
        return [proc, *proc.children(recursive=True)]
    except psutil.Error:
        return []


def _connect(scheduler: str) -> Client:
    from distributed import Client

    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        raise UsageError(
            f"--scheduler {scheduler}: no Dask scheduler answered within {CONNECT_TIMEOUT_S:g} s "
            f"({err})"
        ) from None
    try:
        client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
    except TimeoutError:
        client.close()
        raise UsageError(
            f"--scheduler {scheduler}: the scheduler has no workers after {WORKER_TIMEOUT_S:g} s "
            f"(start some: dask worker {scheduler})"
        ) from None
    return client
