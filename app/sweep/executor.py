"""Where independent jobs run: this machine's cores, or a Dask cluster.

Both are a `concurrent.futures.Executor` (`submit`, `map`, futures for `as_completed`), so the
callers (`rms sweep`, `rms omct`) do not know which one they got:

- by default a `ProcessPoolExecutor` of `workers` processes (default: the machine's cores),
  started by a fork server (a fork of the multi-threaded caller could deadlock in the child);
- with `scheduler` (`tcp://HOST:PORT`) a dask.distributed `Client` of that scheduler, through
  its `concurrent.futures` face (`Client.get_executor`). Its workers need this project installed
  (the jobs are functions of `app`), e.g. `dask worker tcp://HOST:PORT --nworkers 2 --nthreads 1`
  on each machine (docs/sweeps.md#on-a-dask-cluster).

Leaving the context cancels what has not started and waits for what is running.
"""

from __future__ import annotations

import multiprocessing
import os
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


@contextmanager
def executor(workers: int | None = None, scheduler: str | None = None) -> Iterator[Executor]:
    """The local process pool, or the Dask cluster at `scheduler` (module docstring); a
    UsageError when the scheduler does not answer or has no workers (nothing is started)."""
    if scheduler is None:
        pool = ProcessPoolExecutor(
            max_workers=workers or os.cpu_count() or 1,
            mp_context=multiprocessing.get_context("forkserver"),
        )
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    client = _connect(scheduler)
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()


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
