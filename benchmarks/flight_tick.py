"""µs per tick of the flight core: JSBSim step + maneuver autopilot + cue extraction.

Flies scenarios/overhead.toml (40 s, 10,000 ticks of 4 ms) and prints median, p99 and max of the
per-tick wall time. Target: p99 <= 100 µs.

    .venv/bin/python benchmarks/flight_tick.py [scenario.toml] [--quick]

--quick: the first 250 ticks.
"""

import time

import numpy as np
from _common import REPO, header, parser, percentiles

from app.flight.core import JSBSimCueSource
from app.scenario import load

QUICK_TICKS = 250


def main() -> None:
    p = parser(__doc__)
    p.add_argument("scenario", nargs="?", default=REPO / "scenarios/overhead.toml")
    args = p.parse_args()
    scenario = load(args.scenario)
    steps = QUICK_TICKS if args.quick else scenario.steps
    header(f"flight tick ({scenario.name}, {steps} ticks of {scenario.sample_time_s * 1e3:g} ms)")
    source = JSBSimCueSource(scenario)
    times = np.empty(steps)
    clock = time.perf_counter_ns
    for k in range(steps):
        start = clock()
        source.step()
        times[k] = (clock() - start) * 1e-3
    percentiles("flight tick", times)


if __name__ == "__main__":
    main()
