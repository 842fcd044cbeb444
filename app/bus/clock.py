"""Pacing of a run (docs/conventions.md#time): headless lockstep or real time.

Headless: the flight service may run at most `window_ticks` ahead of the plant's last state
(credit-based flow control) and nothing depends on wall time, so runs are deterministic.
Real time: the flight service publishes tick k at t0 + k·ΔT of the wall clock; lateness beyond
one period is a deadline miss.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

HEADLESS_WATCHDOG_S = 2.0
"""Headless runs wait on their inputs this long (wall time) before they call an input dead.

In lockstep a slow upstream is not a fault (the machine may be busy), so the planner's real-time
watchdog (planner.watchdog_s) applies only in real-time mode; a vanished liveliness token is
noticed at once in both modes."""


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
