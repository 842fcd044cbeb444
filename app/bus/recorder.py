"""Recorder service: subscribes to every topic of the run and has the MCAP recording written.

It records until the run is stopped, then waits briefly for every service's final stats so the
recording holds the run's counters too. It hands what arrives on unchecked to a process of its
own (`recording_process.py`), which checks it as this shell would and writes what passes; the
recorder checks only the control and stats samples itself, to know when the run has ended.
"""

from __future__ import annotations

import time
from pathlib import Path

from app import interrupt
from app import messages as m
from app.bus.recording_process import RecordingProcess
from app.bus.service import ServiceShell

STATS_GRACE_S = 2.0
"""How long after the stop the recorder waits for every service's final stats, s."""
INTERRUPTED_GRACE_S = 0.5
"""The same after a stop request (Ctrl-C, SIGTERM: the run must end within 3 s, app/interrupt.py);
a service that got the signal itself may have ended without its final stats."""
BATCH_PERIOD_S = 0.05
"""The recorder wakes 20 times a second and hands on what arrived (ServiceShell.drain_unchecked)."""
_ENDINGS = (m.Control, m.ServiceStats)
"""What the recorder reads itself: the stop, and the final stats it waits for."""


def run(shell: ServiceShell, path: Path, services: tuple[str, ...]) -> None:
    checks = shell.checks
    writer = RecordingProcess(path, checks)
    for cls in m.MESSAGE_TYPES:
        shell.subscribe(cls)
    shell.ready()
    stopped_at: float | None = None
    final: set[str] = set()
    try:
        while stopped_at is None or (
            final < set(services) and time.monotonic() < stopped_at + _grace_s()
        ):
            time.sleep(BATCH_PERIOD_S)
            t0 = time.perf_counter()
            for arrival in shell.drain_unchecked():
                writer.write(*arrival)
                if arrival[0] not in _ENDINGS or (msg := checks.accept(*arrival)) is None:
                    continue
                if isinstance(msg, m.Control) and msg.action is m.ControlAction.STOP:
                    stopped_at = stopped_at or time.monotonic()
                elif isinstance(msg, m.ServiceStats) and stopped_at is not None:
                    final.add(msg.service)
            writer.flush()
            shell.counters.busy_s += time.perf_counter() - t0
    finally:
        writer.close({**shell.counters.extra, "busy_s": shell.counters.busy_s})


def _grace_s() -> float:
    return INTERRUPTED_GRACE_S if interrupt.requested() else STATS_GRACE_S
