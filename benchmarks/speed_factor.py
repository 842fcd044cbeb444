"""Headless speed factor: simulated time over wall time of whole runs (app.runtime.run_scenario).

Runs each scenario headless (lockstep, every service over real Zenoh) in both layouts, 'threads'
(one process, one shared session) and 'processes' (one process per service, TCP loopback), and
prints simulated s / wall s, the wall time counted from `start` to the plant's last tick (as
metrics.json's `speed_factor`), that wall time per tick (to hold against the sum of the four
cores' tick times: what the bus, the shells and the scheduling add), and the start-up (cores
built, services ready) separately.
Target: overhead ≥ 20× real time.

    .venv/bin/python benchmarks/speed_factor.py [--scenarios dive roll overhead]
        [--layouts threads processes] [--quick]

--quick: overhead for 1 simulated second, layout 'threads' only.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from _common import REPO, figure, header, parser

from app.runtime import RunOptions, run_scenario
from app.scenario import load


def speed(
    scenario_name: str, layout: str, overrides: tuple[str, ...]
) -> tuple[int, float, float, float]:
    """(ticks, simulated s, wall s from start to the last tick, start-up s) of one headless run."""
    path = REPO / "scenarios" / f"{scenario_name}.toml"
    scenario = load(path, overrides)
    with tempfile.TemporaryDirectory(prefix=f"bench-speed-{scenario_name}-") as out:
        t0 = time.perf_counter()
        result = run_scenario(
            scenario,
            RunOptions(layout=layout, out_dir=Path(out), overrides=overrides, scenario_path=path),
        )
        total = time.perf_counter() - t0
    if result.failures or not result.completed:
        raise RuntimeError(f"{scenario_name} ({layout}) did not complete: {result.failures}")
    return scenario.steps, scenario.duration_s, result.wall_time_s, total - result.wall_time_s


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--scenarios", nargs="+", default=["dive", "roll", "overhead"])
    p.add_argument(
        "--layouts", nargs="+", default=["threads", "processes"], choices=["threads", "processes"]
    )
    args = p.parse_args()
    scenarios, layouts = args.scenarios, args.layouts
    overrides: tuple[str, ...] = ()
    if args.quick:
        scenarios, layouts, overrides = ["overhead"], ["threads"], ("duration_s=1.0",)
    header("headless speed factor: simulated s / wall s (from start to the plant's last tick)")
    for name in scenarios:
        for layout in layouts:
            steps, simulated, wall, startup = speed(name, layout, overrides)
            print(
                f"{name} ({layout}): {simulated:g} s simulated in {wall:.2f} s wall, "
                f"start-up {startup:.2f} s"
            )
            figure(f"speed factor {name} {layout}", simulated / wall, "×")
            figure(f"wall per tick {name} {layout}", wall / steps * 1e6, "µs", fmt=".0f")
            figure(f"start-up {name} {layout}", startup, "s", fmt=".2f")


if __name__ == "__main__":
    main()
