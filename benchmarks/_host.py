"""What the host and the interpreter did around a real-time run's deadline misses.

`HostWatch` starts a sampler process (this file run as a script) that reads, every `PERIOD_S`,
the machine's CPU counters from /proc/stat (the busy time of all CPUs and the *steal* time: time
the hypervisor gave this VM's CPUs to other guests) and the watched process's own CPU time from
/proc/<pid>/stat, each line stamped with the wall clock (`time.time_ns`, the clock of the
messages' `stamp_ns`). A separate process, so that sampling costs the watched interpreter
nothing. `HostWatch` returns once both child processes say they run (their imports take seconds
on a loaded machine). In the watched process it logs every garbage collection (`gc.callbacks`),
start and end.
Beside it a *canary* process (this file run with `canary`): a real-time loop with nothing in it.
It waits for each tick of the run's ΔT schedule the way the flight service does (a timed lock
wait), computes for `busy_s` (the run's own CPU time per tick, about), and logs every wake-up
more than `CANARY_LOG_S` late. Its deadline misses per minute (late by more than ΔT) are this
machine's floor over the same minutes: what any real-time loop of that duty would miss here.
(This VM makes even such a loop's ticks 4–7 ms late at times, in bursts, with no steal time to
show for it; the canary's stalls and the run's do not fall together, so it is a rate to compare
with, not a cause per stall.)

`attribute` finds the late ticks of a run from its recording (a cue published more than one
period ΔT after its due time t0 + k·ΔT, t0 the earliest stamp − k·ΔT, less the median delay of
a publish), groups consecutive ones
into stalls, and gives each stall the cause that explains at least half of its lateness, in this
order: garbage collection (collections overlapping the stall), host steal time (of all CPUs),
other processes of this machine (the CPU time they took beyond what one CPU fewer than all could
give them: all CPUs' busy time minus the watched process's minus (n − 1)·window, the time they
must have taken from its CPU); otherwise our own code.
The counters tick in jiffies (10 ms), so a window is widened to the samples around it.
"""

from __future__ import annotations

import gc
import itertools
import os
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

PERIOD_S = 0.01
CANARY_LOG_S = 0.001
"""The canary logs its wake-ups later than this."""
READY = b"r"
"""What a child process writes to its standard output once it runs."""
CAUSES = ("garbage collection", "host steal", "other processes", "our code")
_HZ = os.sysconf("SC_CLK_TCK")
_CPUS = os.cpu_count() or 1


@dataclass(frozen=True)
class Stall:
    """Consecutive late ticks: when, how late at worst, what explains it."""

    t_ns: int
    """Due time of the first late tick, wall clock."""
    ticks: int
    lateness_s: float
    gc_s: float
    steal_s: float
    other_s: float
    own_s: float
    cause: str


class HostWatch:
    """Samples the host and runs the canary (two child processes), and logs this interpreter's
    collections until `stop`. `period_s`: the canary's schedule, the run's ΔT."""

    def __init__(self, period_s: float, busy_s: float = 0.0) -> None:
        self._file, self._canary_file = (
            tempfile.NamedTemporaryFile(prefix=f"rms-{n}-", suffix=".txt", delete=False)
            for n in ("host", "canary")
        )
        self._file.close()
        self._canary_file.close()
        self.period_s = period_s
        self._proc = _started([str(os.getpid()), self._file.name])
        self.canary = _started(["canary", f"{period_s}", f"{busy_s}", self._canary_file.name])
        self._canary_started = time.monotonic()
        self.collections: list[tuple[int, int]] = []
        """(start, end) of every collection, wall-clock ns."""
        self._started = 0
        gc.callbacks.append(self._on_gc)

    def _on_gc(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._started = time.time_ns()
        else:
            self.collections.append((self._started, time.time_ns()))

    def samples(self) -> np.ndarray:
        """Rows (stamp ns, steal s, busy s of all CPUs, own CPU s) so far."""
        text = Path(self._file.name).read_text()
        rows = [line.split() for line in text.splitlines()]
        return np.array([[float(v) for v in r] for r in rows if len(r) == 4]).reshape(-1, 4)

    def canary_late(self) -> np.ndarray:
        """Rows (due time, wall-clock ns; lateness, s) of the canary's late wake-ups so far."""
        text = Path(self._canary_file.name).read_text()
        rows = [line.split() for line in text.splitlines()]
        return np.array([[float(v) for v in r] for r in rows if len(r) == 2]).reshape(-1, 2)

    def canary_misses_per_minute(self) -> float:
        """The canary's wake-ups late by more than its period, per minute it has run."""
        minutes = (time.monotonic() - self._canary_started) / 60.0
        return float(np.sum(self.canary_late()[:, 1] > self.period_s)) / max(minutes, 1e-9)

    def stop(self) -> None:
        gc.callbacks.remove(self._on_gc)
        for proc in (self._proc, self.canary):
            proc.terminate()
            proc.wait()

    def close(self) -> None:
        for f in (self._file, self._canary_file):
            Path(f.name).unlink(missing_ok=True)


def _started(args: list[str]) -> subprocess.Popen:
    """This file run as a script with `args`, once it says it is running (its imports take
    seconds on a loaded machine; a canary not yet running would log nothing)."""
    proc = subprocess.Popen([sys.executable, __file__, *args], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE)  # fmt: skip
    if proc.stdout.read(1) != READY:
        proc.wait()
        raise RuntimeError(f"benchmarks/_host.py {' '.join(args)}: exit status {proc.returncode}")
    proc.stdout.close()
    return proc


def _ready() -> None:
    """Tell the parent (`_started`) this process runs."""
    sys.stdout.buffer.write(READY)
    sys.stdout.buffer.flush()


def late_ticks(stamp_ns: np.ndarray, ticks: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
    """Lateness (s) of each cue, and the schedule's t0 (ns). A cue is stamped after the flight
    core's step that follows its due time: the median lateness (that step, as a rule) is taken
    off, so that a tick counts as late as the flight service counts it (late before its step)."""
    due = ticks * dt * 1e9
    t0 = float(np.min(stamp_ns - due))
    lateness = (stamp_ns - due - t0) * 1e-9
    return lateness - float(np.median(lateness)), int(t0)


def attribute(
    stamp_ns: np.ndarray,
    ticks: np.ndarray,
    dt: float,
    samples: np.ndarray,
    collections: list[tuple[int, int]],
) -> list[Stall]:
    """The stalls of one run (its cues' publish stamps and ticks), each with its cause."""
    lateness, t0 = late_ticks(stamp_ns, ticks, dt)
    late = np.flatnonzero(lateness > dt)
    stalls: list[Stall] = []
    if late.size == 0:
        return stalls
    groups = np.split(late, np.flatnonzero(np.diff(late) > 1) + 1)
    for g in groups:
        due_first = t0 + ticks[g[0]] * dt * 1e9
        begin, end = due_first - dt * 1e9, stamp_ns[g[-1]]
        worst = float(lateness[g].max())
        gc_s = sum(max(0, min(b, end) - max(a, begin)) for a, b in collections) * 1e-9
        steal_s = busy_s = own_s = 0.0
        if len(samples) > 1:
            i = max(0, int(np.searchsorted(samples[:, 0], begin, side="right")) - 1)
            j = min(len(samples) - 1, int(np.searchsorted(samples[:, 0], end)))
            steal_s, busy_s, own_s = (samples[j, 1:] - samples[i, 1:]).tolist()
        window_s = (samples[j, 0] - samples[i, 0]) * 1e-9 if len(samples) > 1 else 0.0
        other_s = max(0.0, busy_s - own_s - (_CPUS - 1) * window_s)
        explained = {CAUSES[0]: gc_s, CAUSES[1]: steal_s, CAUSES[2]: other_s}
        cause = next((c for c, s in explained.items() if s >= 0.5 * worst), CAUSES[3])
        stalls.append(Stall(int(due_first), len(g), worst, gc_s, steal_s, other_s, own_s, cause))
    return stalls


def _sample(pid: int, path: str) -> None:
    """The sampler process: a line per `PERIOD_S` until the watched process is gone."""
    with open(path, "w") as out:
        _ready()
        while True:
            try:
                with open(f"/proc/{pid}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
                with open("/proc/stat") as f:
                    cpu = [int(v) for v in f.readline().split()[1:9]]
            except OSError:
                return
            own = int(fields[11]) + int(fields[12])  # utime, stime
            busy = sum(cpu[:3]) + sum(cpu[5:7])  # user nice system, irq softirq
            out.write(f"{time.time_ns()} {cpu[7] / _HZ} {busy / _HZ} {own / _HZ}\n")
            out.flush()
            time.sleep(PERIOD_S)


def _canary(period_s: float, busy_s: float, path: str) -> None:
    """The canary process: wait for each tick of a `period_s` schedule as the flight service
    does (a timed lock wait, app/bus/mailbox.py), compute for `busy_s`, log the late wake-ups,
    until terminated."""
    lock = threading.Lock()
    lock.acquire()
    with open(path, "w") as out:
        t0 = time.monotonic()  # the schedule runs from before the parent hears of it
        offset_ns = time.time_ns() - time.monotonic_ns()
        _ready()
        for k in itertools.count(1):
            due = t0 + k * period_s
            while (left := due - time.monotonic()) > 0.0:
                lock.acquire(timeout=left)
            if (late := time.monotonic() - due) > CANARY_LOG_S:
                out.write(f"{round(due * 1e9) + offset_ns} {late}\n")
                out.flush()
            end = time.perf_counter() + busy_s
            while time.perf_counter() < end:
                pass


if __name__ == "__main__":
    if sys.argv[1] == "canary":
        _canary(float(sys.argv[2]), float(sys.argv[3]), sys.argv[4])
    else:
        _sample(int(sys.argv[1]), sys.argv[2])
