"""benchmarks/_host.py: a run's late ticks grouped into stalls and each stall given its cause;
the canary process logs its own late wake-ups."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

from _host import HostWatch, attribute  # noqa: E402

DT = 0.004
T0_NS = 1_000_000_000_000


def _stamps(delays_s: dict[int, float], ticks: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Publish stamps of `ticks` cues on schedule but for `delays_s` (tick → s late)."""
    tick = np.arange(1, ticks + 1)
    late = np.array([delays_s.get(int(k), 0.0) for k in tick])
    return (T0_NS + (tick * DT + 50e-6 + late) * 1e9).astype(np.int64), tick


def _host(stamp_ns: np.ndarray, others_busy_from_ns: float | None = None) -> np.ndarray:
    """Host samples every 10 ms over the run: no steal; this process's CPU busy all along, and
    from `others_busy_from_ns` on the other CPU and this one's too taken by other processes."""
    t = np.arange(stamp_ns[0] - 20_000_000, stamp_ns[-1] + 20_000_000, 10_000_000)
    own = (t - t[0]) * 1e-9
    busy = own.copy()
    if others_busy_from_ns is not None:
        busy += 2.0 * np.clip(t - others_busy_from_ns, 0.0, None) * 1e-9
    return np.column_stack([t, np.zeros_like(own), busy, own])


def test_a_stall_is_the_collectors_where_one_ran_else_ours_on_a_quiet_host():
    stamp_ns, tick = _stamps({50: 6e-3, 51: 2.5e-3, 150: 5e-3})
    due = T0_NS + 50 * DT * 1e9
    stalls = attribute(stamp_ns, tick, DT, _host(stamp_ns), [(int(due - 1e6), int(due + 6e6))])
    assert [(s.ticks, s.cause) for s in stalls] == [(1, "garbage collection"), (1, "our code")]
    assert stalls[0].lateness_s > DT and stalls[1].lateness_s > DT


def test_a_stall_while_other_processes_took_every_cpu_is_theirs():
    stamp_ns, tick = _stamps({150: 5e-3})
    (stall,) = attribute(stamp_ns, tick, DT, _host(stamp_ns, T0_NS + 100 * DT * 1e9), [])
    assert stall.cause == "other processes"


def test_the_canary_logs_a_stop_of_its_process_as_late_wake_ups_at_that_time():
    watch = HostWatch(DT)  # returns once the canary runs: stopped at once, it is late at once
    try:
        stopped_ns = time.time_ns()
        os.kill(watch.canary.pid, signal.SIGSTOP)
        time.sleep(0.05)
        os.kill(watch.canary.pid, signal.SIGCONT)
        time.sleep(0.2)
        late = watch.canary_late()
        rate = watch.canary_misses_per_minute()
    finally:
        watch.stop()
        watch.close()
    during = late[(late[:, 0] > stopped_ns - 5e6) & (late[:, 0] < stopped_ns + 55e6)]
    assert len(during) >= 5, late  # ≈ 12 ticks were due while it was stopped
    assert during[:, 1].max() > 0.03 and rate > 0.0
