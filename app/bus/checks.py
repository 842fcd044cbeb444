"""The receive checks of one service and what they count, without the bus (app/bus/service.py).

What arrives is checked in this order, and the first check it fails decides how it is counted;
nothing that fails a check is handed on:

1. its tag (app/bus/auth.py): a sample not from this run's own services is `foreign`;
2. decoding and validation (app.messages): a malformed or out-of-bounds value is `invalid`;
3. its tick (pipeline topics): beyond what the run's pacing allows (`clock.TickExpectation`) is
   `implausible` (and `invalid`), not after the topic's last tick (a replay) is `invalid`;
   its publish stamp (control, stats): not after its sender's last one (a replay) is `invalid`.

Only an accepted tick moves the topic's guard, and only the ticks it skips are `dropped`.
`ServiceShell` checks its inputs with one; so does the recording's writer process, for the
samples the recorder hands it unchecked (app/bus/recording_process.py).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from app import messages as m
from app.bus.auth import RunKey, Signer
from app.bus.clock import ImplausibleTick, RunClock, TickExpectation

LATENCY_WINDOW = 20000
"""Latency samples kept per service (a ring), enough for p99 over a run of minutes."""


@dataclass
class Counters:
    """What a service's checks counted (see the module docstring and `messages.ServiceStats`)."""

    received: int = 0
    dropped: int = 0
    invalid: int = 0
    implausible: int = 0
    foreign: int = 0
    deadline_misses: int = 0
    busy_s: float = 0.0
    """Wall time the service spent in its own steps (core and shell work, not its waits), s:
    added by whatever runs its loop (app/bus/driver.py, the recorder)."""
    extra: dict[str, float] = field(default_factory=dict)


class InputChecks:
    """The checks of the module docstring for one service's inputs, its counters and stats.

    Args:
        name: The service's name (its stats).
        run: The run's name (the key expressions the tags are bound to).
        key: The run's key.
        clock: The run's pacing, which bounds how far ahead a tick can be.
        start_ns: When the run's schedule begins for this service (monotonic ns).
    """

    def __init__(self, name: str, run: str, key: RunKey, clock: RunClock, start_ns: int) -> None:
        self.name = name
        self.run = run
        self.start_ns = start_ns
        self.key = key
        self._signers: dict[str, Signer] = {}
        self._guards: dict[type[m.Header], m.TickGuard | m.StampGuard] = {}
        self.clock = clock
        self.expectation = TickExpectation(clock, start_ns)
        self._wall_minus_monotonic_ns = time.time_ns() - time.monotonic_ns()
        """For hop latencies: publish stamps are wall clock, arrival times monotonic."""
        self.counters = Counters()
        self._latency_us = np.zeros(LATENCY_WINDOW)
        self._latency_n = 0

    def expect(self, cls: type[m.Header]) -> None:
        """Check `cls`'s samples from now on (a subscription)."""
        self._guards[cls] = m.TickGuard() if cls in m.PIPELINE_TYPES else m.StampGuard()
        self.signer(cls.topic)

    def signer(self, topic: str) -> Signer:
        """The tagger of `topic`'s samples (made once)."""
        signer = self._signers.get(topic)
        if signer is None:
            signer = self._signers[topic] = self.key.signer(m.key(self.run, topic))
        return signer

    def accept(
        self, cls: type[m.Header], payload: bytes, tag: bytes, received_ns: int
    ) -> m.Header | None:
        """The checks of the module docstring, in order; the message if it passes them all."""
        c = self.counters
        if not self._signers[cls.topic].genuine(payload, tag):
            c.foreign += 1
            return None
        guard = self._guards[cls]
        ticked = isinstance(guard, m.TickGuard)
        before = guard.last_tick if ticked else -1
        try:
            msg = m.decode(cls, payload)
            if ticked:
                self.expectation.check(msg, received_ns)
            guard.check(msg)  # type: ignore[arg-type]
        except ImplausibleTick:
            c.invalid += 1
            c.implausible += 1
            return None
        except m.InvalidMessage:
            c.invalid += 1
            return None
        if ticked:
            self.expectation.accepted(msg.tick)
            if before >= 0:
                c.dropped += msg.tick - before - 1
            c.received += 1
            latency_ns = received_ns + self._wall_minus_monotonic_ns - msg.stamp_ns
            self._latency_us[self._latency_n % LATENCY_WINDOW] = latency_ns / 1e3
            self._latency_n += 1
        elif isinstance(msg, m.Control):
            self.expectation.control(msg, msg.stamp_ns - self._wall_minus_monotonic_ns)
        return msg

    def stats(self, tick: int, t_s: float, extra: dict[str, float]) -> m.ServiceStats:
        """This service's counters, hop latencies and `extra` figures as of `tick`."""
        n = min(self._latency_n, LATENCY_WINDOW)
        lat = self._latency_us[:n]
        c = self.counters
        return m.ServiceStats(
            tick=tick,
            t_s=t_s,
            stamp_ns=time.time_ns(),
            service=self.name,
            received=c.received,
            dropped=c.dropped,
            invalid=c.invalid,
            implausible=c.implausible,
            foreign=c.foreign,
            deadline_misses=c.deadline_misses,
            latency_us_median=float(np.median(lat)) if n else 0.0,
            latency_us_p99=float(np.percentile(lat, 99)) if n else 0.0,
            counters={"busy_s": c.busy_s, **c.extra, **extra},
        )
