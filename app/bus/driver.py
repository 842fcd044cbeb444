"""Running service loops (`service.Inputs`): alone in a thread, or several in one thread.

- `run_alone`: the loop's waits block its thread on its shell's own queue (one service per
  process, `rms service NAME`).
- `Cooperative`: the pipeline services of the embedded layout share one thread and one queue.
  Zenoh hands a sample published in this session to the subscriber's callback synchronously, so
  the cue the flight publishes is in the queue when the flight's loop yields, and the washout
  runs next: no thread switch and no interpreter-lock hand-off per hop (docs/runtime.md#layouts
  has the figures). Samples from other processes arrive on Zenoh's threads into the same queue.
"""

from __future__ import annotations

import time

from app.bus.service import EMPTY, Inputs, Queue, ServiceShell, deliver


def run_alone(shell: ServiceShell, loop: Inputs) -> None:
    """Run `loop` to its end in this thread, its waits blocking on `shell`'s queue."""
    counters = shell.counters
    try:
        timeout = next(loop)
        while True:
            msg = shell.receive(timeout)
            t0 = time.perf_counter()
            try:
                timeout = loop.send(msg)
            finally:
                counters.busy_s += time.perf_counter() - t0
    except StopIteration:
        pass


BURST = 16
"""A loop goes on while it has input, up to this many turns in a row: in lockstep each core then
handles the ticks of the credit window back to back while its code and data are in the caches."""


class Cooperative:
    """Several service loops taking turns in one thread (round robin), in the order added.

    A loop is resumed when its shell has an input ready or its wait has run out; the group's
    thread sleeps on the shared queue while no loop can go on."""

    def __init__(self) -> None:
        self.queue: Queue = Queue()
        self._loops: list[tuple[ServiceShell, Inputs]] = []

    def add(self, shell: ServiceShell, loop: Inputs) -> None:
        """`shell` must have been built with `queue=self.queue`."""
        self._loops.append((shell, loop))

    def run(self) -> None:
        """Run every loop to its end."""
        running = [_Turn(shell, loop) for shell, loop in self._loops]
        for turn in running:
            turn.start()
        running = [t for t in running if not t.done]
        while running:
            deliver(self.queue)
            went_on = False
            for turn in running:
                for _ in range(BURST):
                    if not turn.resume_if_ready():
                        break
                    went_on = True
                    deliver(self.queue)
            if went_on:
                running = [t for t in running if not t.done]
                continue
            wake = min(
                (t for turn in running for t in turn.wake_times() if t is not None),
                default=None,
            )
            deliver(self.queue, wait_s=None if wake is None else max(0.0, wake - time.monotonic()))


class _Turn:
    """One loop of a `Cooperative` group and the end of its current wait (monotonic s)."""

    def __init__(self, shell: ServiceShell, loop: Inputs) -> None:
        self.shell = shell
        self.loop = loop
        self.deadline: float | None = None
        self.done = False

    def start(self) -> None:
        self._go_on(None, first=True)

    def resume_if_ready(self) -> bool:
        msg = self.shell.poll()
        if msg is EMPTY:
            if self.deadline is None or time.monotonic() < self.deadline:
                return False
            msg = None
        self._go_on(msg)
        return True

    def wake_times(self) -> tuple[float | None, float | None]:
        return self.deadline, self.shell.held_until()

    def _go_on(self, msg: object, first: bool = False) -> None:
        t0 = time.perf_counter()
        try:
            timeout = next(self.loop) if first else self.loop.send(msg)  # type: ignore[arg-type]
        except StopIteration:
            self.done = True
            return
        finally:
            self.shell.counters.busy_s += time.perf_counter() - t0
        self.deadline = None if timeout is None else time.monotonic() + timeout
