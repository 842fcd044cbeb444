"""µs per tick of the flight core: JSBSim step + maneuver autopilot + cue extraction.

Flies scenarios/overhead.toml (40 s, 10,000 ticks of 4 ms) and prints median, p99 and max of the
per-tick wall time, with the CPU model and the date. Target: p99 <= 100 µs.

    .venv/bin/python benchmarks/flight_tick.py [scenario.toml]
"""

import datetime
import platform
import sys
import time
from pathlib import Path

import numpy as np

from app.flight.core import JSBSimCueSource
from app.scenario import load

REPO = Path(__file__).resolve().parent.parent


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main() -> None:
    path = sys.argv[1] if len(sys.argv) > 1 else REPO / "scenarios/overhead.toml"
    scenario = load(path)
    source = JSBSimCueSource(scenario)
    times = np.empty(scenario.steps)
    clock = time.perf_counter_ns
    for k in range(scenario.steps):
        start = clock()
        source.step()
        times[k] = (clock() - start) * 1e-3
    print(
        f"flight tick ({scenario.name}, {scenario.steps} ticks): median "
        f"{np.median(times):.1f} µs, p99 {np.percentile(times, 99):.1f} µs, max "
        f"{times.max():.1f} µs"
    )
    print(
        f"CPU {cpu_model()}, {datetime.date.today().isoformat()}, Python "
        f"{platform.python_version()}"
    )


if __name__ == "__main__":
    main()
