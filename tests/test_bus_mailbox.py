"""The mailbox: FIFO order, timeouts, wake-ups from other threads, and no endless wait when a
timeout of microseconds runs out (the `queue.SimpleQueue` failure, see app/bus/mailbox.py)."""

from __future__ import annotations

import threading
import time
from queue import Empty

import pytest

from app.bus.mailbox import Mailbox


def test_items_come_out_in_the_order_they_went_in() -> None:
    box: Mailbox[int] = Mailbox()
    for i in range(5):
        box.put(i)
    assert [box.get(timeout=0.0) for _ in range(5)] == [0, 1, 2, 3, 4]
    assert box.empty()
    with pytest.raises(Empty):
        box.get_nowait()


def test_a_get_waits_its_timeout_then_raises_empty() -> None:
    box: Mailbox[int] = Mailbox()
    t0 = time.monotonic()
    with pytest.raises(Empty):
        box.get(timeout=0.05)
    assert 0.05 <= time.monotonic() - t0 < 0.5


def test_a_put_from_another_thread_wakes_a_waiting_get() -> None:
    box: Mailbox[str] = Mailbox()
    threading.Timer(0.05, box.put, args=("sample",)).start()
    t0 = time.monotonic()
    assert box.get(timeout=5.0) == "sample"
    assert time.monotonic() - t0 < 1.0


def test_timeouts_of_microseconds_never_wait_forever() -> None:
    """Four threads, each: an item in and out (which leaves the lock free), then a get of 1–5 µs
    on the empty box, for 2 s. `queue.SimpleQueue` leaves threads stuck here for good within
    seconds (CPython 3.11, a 2-core machine under load); every mailbox thread must finish."""
    stop = threading.Event()
    gets = [0] * 4

    def hammer(i: int) -> None:
        n = 0
        while not stop.is_set():
            box: Mailbox[int] = Mailbox()
            box.put(1)
            box.get()
            try:
                box.get(timeout=1e-6 * (n % 5 + 1))
            except Empty:
                pass
            n += 1
            gets[i] = n

    threads = [threading.Thread(target=hammer, args=(i,), daemon=True) for i in range(4)]
    for t in threads:
        t.start()
    time.sleep(2.0)
    stop.set()
    for t in threads:
        t.join(2.0)
    assert not any(t.is_alive() for t in threads), f"stuck in get; gets so far {gets}"
    assert min(gets) > 100, gets
