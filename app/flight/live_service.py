"""The flight service with a live cue stream (cue_source 'fgnetfdm'): real time from the first
packet on.

`FGNetFDMFeed` is what `make_core` builds: the UDP socket, bound before the run may start (a
bad address refuses the start), and the pure `LiveCueSource`. After `start`, `fly`:

1. drops what arrived before the start, then reads the socket each base period until the first
   valid packet, for at most `wait_s`;
2. tick k is due at t₀ + D + k·ΔT of the wall clock (t₀ the first packet's arrival, D the
   playout delay `delay_s`): read the socket; if no valid packet came for `timeout_s`, end the
   stream; else publish the cue at t₀ + k·ΔT (late ticks are counted as in every real-time
   run). `pause` stops the cues, `resume` re-anchors the schedule at the present: the cue goes on
   from the sender's present state.

An ended stream is said in the flight's stats (`fgnetfdm_end`, `fgnetfdm_end_t_s`), at once; the
service then stays alive until the run's stop. Without cues the planner's watchdog brakes the
robot to rest; the launcher ends the run as failed with `end_reason`'s line. A refused version
25 packet is said in the log once.
"""

from __future__ import annotations

import logging
import time
from enum import IntEnum
from typing import Protocol

import numpy as np

from app import messages as m
from app.bus.clock import Pacer, RunClock
from app.bus.service import Inputs, ServiceShell
from app.flight.config import FGNetFDMConfig
from app.flight.fgnetfdm import Refusal
from app.flight.live import LiveCueSource
from app.flight.udp import UdpReceiver

log = logging.getLogger("rms.flight")


class StreamEnd(IntEnum):
    """Why a live cue stream ended (`fgnetfdm_end` in the flight's stats)."""

    NO_FIRST_PACKET = 1
    TIMEOUT = 2


class Control(Protocol):
    """The control topic as the flight service sees it (app/flight/service.py)."""

    paused: bool
    stopped: bool
    halted: bool

    def handle(self, msg: m.Header | None) -> None: ...


class FGNetFDMFeed:
    """The socket of `config.listen` and the cue source it feeds.

    Raises:
        OSError: the address cannot be bound.
    """

    def __init__(self, config: FGNetFDMConfig) -> None:
        self.config = config
        self.receiver = UdpReceiver(*config.address)
        self.source = LiveCueSource()
        self._said_version_25 = False

    def take(self) -> None:
        """Everything that has arrived, into the source."""
        for datagram, sender, arrival_s in self.receiver.read():
            refused = self.source.receive(datagram, sender, arrival_s)
            if refused is Refusal.VERSION_25 and not self._said_version_25:
                self._said_version_25 = True
                log.warning(
                    "udp %s: FGNetFDM version 25 packets (552 bytes: FlightGear after 2020.3) "
                    "are refused and counted; this receiver reads version 24 (FlightGear "
                    "2020.3 and earlier, JSBSim)",
                    self.config.listen,
                )


def end_reason(config: FGNetFDMConfig, counters: dict[str, float]) -> str | None:
    """The line that says why the stream of these flight stats counters ended (None: it did not)."""
    end = counters.get("fgnetfdm_end")
    where = f"udp {config.listen}"
    if end == StreamEnd.NO_FIRST_PACKET:
        return f"no FlightGear native-FDM packets on {where} in {config.wait_s:g} s"
    if end == StreamEnd.TIMEOUT:
        return (
            f"no valid FlightGear native-FDM packet on {where} for {config.timeout_s:g} s at "
            f"t = {counters.get('fgnetfdm_end_t_s', 0.0):.2f} s: the cue stream ended"
        )
    return None


def fly(shell: ServiceShell, feed: FGNetFDMFeed, clock: RunClock, control: Control) -> Inputs:
    """The flight service's loop after `start` (see the module docstring)."""
    from app.flight.service import lateness_figures

    config, source = feed.config, feed.source
    lateness = np.zeros(clock.steps)
    timed = 0  # the ticks whose lateness is measured: the published ones and the one that ends
    shell.extra_stats = lambda: {**source.stats(), **lateness_figures(lateness[: max(1, timed)])}
    try:
        feed.receiver.discard()
        deadline = time.monotonic() + config.wait_s
        while source.first_arrival_s is None:
            control.handle((yield clock.dt))
            if control.stopped or control.halted:
                return
            feed.take()
            if source.first_arrival_s is None and time.monotonic() >= deadline:
                _end(shell, StreamEnd.NO_FIRST_PACKET, 0.0)
                return
        pacer = Pacer(clock.dt)
        pacer.t0 = source.first_arrival_s + config.delay_s
        for tick in range(1, clock.steps + 1):
            while True:  # until the tick is due; while paused, read the socket each period
                msg = yield clock.dt if control.paused else max(0.0, pacer.until_due(tick))
                was_paused = control.paused
                control.handle(msg)
                if control.stopped or control.halted:
                    return
                if control.paused:
                    feed.take()
                elif was_paused:
                    pacer.restart(tick)
                elif msg is None:
                    break
            late = max(0.0, -pacer.until_due(tick))
            lateness[tick - 1], timed = late, tick
            if late > clock.dt:
                shell.counters.deadline_misses += 1
            feed.take()
            assert source.last_arrival_s is not None
            if time.monotonic() - source.last_arrival_s > config.timeout_s:
                _end(shell, StreamEnd.TIMEOUT, clock.t_s(tick - 1))
                return
            cue = source.cue_at(pacer.t0 - config.delay_s + tick * clock.dt)
            shell.publish(m.from_core(m.Cue, cue, tick, clock.t_s(tick)))
            shell.last_tick = tick
            shell.maybe_publish_stats(tick, clock.t_s(tick))
    finally:
        feed.receiver.close()


def _end(shell: ServiceShell, end: StreamEnd, t_s: float) -> None:
    shell.counters.extra["fgnetfdm_end"] = float(end)
    shell.counters.extra["fgnetfdm_end_t_s"] = t_s
    shell.maybe_publish_stats(shell.last_tick, t_s, force=True)
