"""The FIFO that subscription callbacks put samples into and a service thread waits on.

Not `queue.SimpleQueue`: in CPython 3.11 its `get(timeout=t)` can block forever. When its lock
is free while the queue is empty (a `put` released it for an item that was taken without
waiting), `get` takes the lock at once, then recomputes the time left; if the deadline has passed
by a microsecond or more, the time left is negative, and a negative timeout means "wait forever"
to the lock below. With timeouts of a few microseconds (a tick due now), a preemption at that
point is enough: a real-time run's pipeline thread once slept 10 minutes on a 4 µs timeout, and
tests/test_bus_mailbox.py reproduces it. `threading.Lock.acquire(timeout=t)` treats a timeout
that has run out as run out, so the mailbox waits on a lock instead.
"""

from __future__ import annotations

import collections
import threading
import time
from queue import Empty
from typing import Generic, TypeVar

T = TypeVar("T")


class Mailbox(Generic[T]):
    """A FIFO any thread may put into and one thread takes from, with a timeout."""

    def __init__(self) -> None:
        self._items: collections.deque[T] = collections.deque()
        self._news = threading.Lock()
        """Held while nothing new has been put: `put` releases it, a waiting `get` takes it."""
        self._news.acquire()

    def put(self, item: T) -> None:
        self._items.append(item)
        if self._news.locked():
            try:
                self._news.release()
            except RuntimeError:  # another put released it first
                pass

    def empty(self) -> bool:
        return not self._items

    def get_nowait(self) -> T:
        """The oldest item; raises `queue.Empty` when there is none."""
        try:
            return self._items.popleft()
        except IndexError:
            raise Empty from None

    def get(self, timeout: float | None = None) -> T:
        """The oldest item, waiting up to `timeout` s for one (None: forever); raises
        `queue.Empty` when the time is up."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._items:
            if deadline is None:
                self._news.acquire()
                continue
            left = deadline - time.monotonic()
            if left <= 0.0 or not self._news.acquire(timeout=left):
                if self._items:
                    break
                raise Empty
        return self._items.popleft()
