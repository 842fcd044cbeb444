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

import math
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
    thread sleeps on the shared queue while no loop can go on. Inputs first: every loop with an
    input goes on (in order, up to BURST turns each); only when none has, the first loop whose
    wait has run out goes on, judged at one instant for all of them, then the inputs it made.

    That order is what keeps a stall of the thread from looking like a lost input: the loops are
    added upstream first (flight, washout, planner, plant), and an upstream's wait (the flight's
    next tick, ΔT) ends before a downstream's watchdog (25 ms) does. Had each loop been judged at
    the moment its turn came, a stall of the thread between the flight's turn (tick not yet due)
    and the planner's (watchdog run out) would have tripped the planner's watchdog although the
    flight was only late, as one real-time inline run did (tests/test_runtime.py)."""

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
            for turn in running:  # every loop that has an input
                went_on |= _burst(turn, self.queue, first=-math.inf, then=-math.inf)
            if not went_on:  # none: the first whose wait ran out, all judged at one instant
                now = time.monotonic()
                went_on = any(_burst(turn, self.queue, first=now, then=None) for turn in running)
            if went_on:
                running = [t for t in running if not t.done]
                continue
            wake = min(
                (t for turn in running for t in turn.wake_times() if t is not None),
                default=None,
            )
            deliver(self.queue, wait_s=None if wake is None else max(0.0, wake - time.monotonic()))


def _burst(turn: _Turn, queue: Queue, first: float, then: float | None) -> bool:
    """Resume `turn` while it can go on, up to BURST times: its wait judged at the instant
    `first` for the first resumption and `then` for the others (−inf: inputs only; None: the
    clock's time)."""
    went_on = False
    for _ in range(BURST):
        now = first if not went_on else time.monotonic() if then is None else then
        if not turn.resume_if_ready(now):
            break
        went_on = True
        deliver(queue)
    return went_on


class _Turn:
    """One loop of a `Cooperative` group and the end of its current wait (monotonic s)."""

    def __init__(self, shell: ServiceShell, loop: Inputs) -> None:
        self.shell = shell
        self.loop = loop
        self.deadline: float | None = None
        self.done = False

    def start(self) -> None:
        self._go_on(None, first=True)

    def resume_if_ready(self, now: float) -> bool:
        """Go on with the input that is ready, or with None if the wait has run out at `now`."""
        msg = self.shell.poll()
        if msg is EMPTY:
            if self.deadline is None or now < self.deadline:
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
