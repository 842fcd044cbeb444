"""Pacing of a run (docs/conventions.md#time): headless lockstep or real time.

Headless: the flight service may run at most `window_ticks` ahead of the plant's last state
(credit-based flow control) and nothing depends on wall time, so runs are deterministic.
Real time: the flight service publishes tick k at t0 + k·ΔT of the wall clock; lateness beyond
one period is a deadline miss. Paused time counts in neither (`Pacer.restart`, `Pauses`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from app import messages as m

HEADLESS_WATCHDOG_S = 2.0
"""Headless runs wait on their inputs this long (wall time) before they call an input dead.

In lockstep a slow upstream is not a fault (the machine may be busy), so the planner's real-time
watchdog (planner.watchdog_s) applies only in real-time mode; a vanished liveliness token is
noticed at once in both modes."""


RESUME_GRACE_S = 1.0
"""After a resume, the first input of the planner and of the plant may come this much later
than their watchdog and command timeout allow: the flight handles the resume and publishes the
tick due at once, but the control message reaches each process at its own time (a stall of one of
them there is a late resume, not a lost input). After that input the usual timeouts hold again."""


@dataclass(frozen=True)
class RunClock:
    dt: float
    """Base period ΔT, s."""
    steps: int
    """Ticks in the run (tick 1 … steps)."""
    realtime: bool
    window_ticks: int
    """Headless: ticks the flight may lead the plant by."""

    def t_s(self, tick: int) -> float:
        return tick * self.dt

    def input_timeout_s(self, realtime_watchdog_s: float) -> float:
        """How long a reactive service waits for its next input before calling it dead."""
        return realtime_watchdog_s if self.realtime else HEADLESS_WATCHDOG_S


class Pacer:
    """Wall-clock schedule of the real-time flight service: when tick k is due.

    The flight waits for its inputs until then (a wait, never a spin: a spinning thread would
    hold the interpreter lock that the other services of its process need)."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.t0 = time.monotonic()

    def restart(self, tick: int) -> None:
        """Re-anchor after a pause so that `tick` is due now."""
        self.t0 = time.monotonic() - tick * self.dt

    def until_due(self, tick: int) -> float:
        """Seconds until tick `tick` is due; negative: it is late by that much."""
        return self.t0 + tick * self.dt - time.monotonic()


class Pauses:
    """The pauses of a run, from its control messages in order: how many and how long, by the
    wall-clock stamps of the pause and resume messages (so the launcher and the metrics, which
    reads the recording, count the same time).

    A pause counts from the first `pause` until the next `resume`; further pauses while paused
    and resumes while running change nothing."""

    def __init__(self) -> None:
        self.count = 0
        self._paused_ns = 0
        self._since_ns: int | None = None

    @property
    def paused(self) -> bool:
        return self._since_ns is not None

    def see(self, msg: m.Header) -> None:
        if not isinstance(msg, m.Control):
            return
        if msg.action is m.ControlAction.PAUSE and self._since_ns is None:
            self._since_ns = msg.stamp_ns
            self.count += 1
        elif msg.action is m.ControlAction.RESUME and self._since_ns is not None:
            self._paused_ns += max(0, msg.stamp_ns - self._since_ns)
            self._since_ns = None

    def total_s(self, now_ns: int | None = None) -> float:
        """Seconds paused; a pause still open counts until `now_ns` (default: now)."""
        open_ns = 0
        if self._since_ns is not None:
            open_ns = max(0, (time.time_ns() if now_ns is None else now_ns) - self._since_ns)
        return (self._paused_ns + open_ns) * 1e-9
