"""Recorder service: subscribes to every topic of the run and writes the MCAP recording.

It records until the run is stopped, then waits briefly for every service's final stats so the
recording holds the run's counters too. It checks and decodes what arrives and makes the JSON of
each message; a process of its own writes the MCAP file (`recording_process.py`).
"""

from __future__ import annotations

import time
from pathlib import Path

from app import messages as m
from app.bus.clock import RunClock
from app.bus.recording_process import RecordingProcess
from app.bus.service import ServiceShell

STATS_GRACE_S = 2.0
BATCH_PERIOD_S = 0.05
"""The recorder wakes 20 times a second and writes what arrived (see ServiceShell.drain)."""


def run(
    shell: ServiceShell,
    path: Path,
    clock: RunClock,
    services: tuple[str, ...],
) -> None:
    writer = RecordingProcess(path)
    for cls in m.MESSAGE_TYPES:
        shell.subscribe(cls)
    shell.ready()
    stopped_at: float | None = None
    final: set[str] = set()
    try:
        while stopped_at is None or (
            final < set(services) and time.monotonic() < stopped_at + STATS_GRACE_S
        ):
            time.sleep(BATCH_PERIOD_S)
            t0 = time.perf_counter()
            for msg in shell.drain():
                writer.write(msg)
                if isinstance(msg, m.Control) and msg.action is m.ControlAction.STOP:
                    stopped_at = stopped_at or time.monotonic()
                elif isinstance(msg, m.ServiceStats) and stopped_at is not None:
                    final.add(msg.service)
                shell.last_tick = max(shell.last_tick, msg.tick)
            writer.flush()
            shell.counters.busy_s += time.perf_counter() - t0
        shell.counters.extra["recorded_messages"] = float(writer.count)
        writer.write(shell.stats(shell.last_tick, clock.t_s(shell.last_tick)))
    finally:
        writer.close()
