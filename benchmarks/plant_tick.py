"""Plant tick time: µs per `Plant.step` on a smooth trajectory (ΔT = 4 ms, 1 ms substeps).

    .venv/bin/python benchmarks/plant_tick.py [--ticks N]

Prints the median and p99 over N ticks (after a warm-up of 250), with the CPU model and date.
Target: p99 ≤ 150 µs.
"""

from __future__ import annotations

import argparse
import datetime
import platform
import time

import numpy as np

from app.plant.config import PlantConfig
from app.plant.core import Plant
from app.plant.trajectory import CosineTrajectory
from app.robot import load_robot

DT = 0.004


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (else the platform's processor string)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=5000)
    args = parser.parse_args()
    robot = load_robot()
    config = PlantConfig()
    plant = Plant(robot, config, DT)
    omega = np.array([1.2, 1.0, 0.9, 0.8, 1.5, 1.4, 1.6])
    trajectory = CosineTrajectory(robot.q_home, 0.2 * robot.limits.qdd_max / omega**2, omega)
    warmup = 250
    elapsed = np.zeros(args.ticks)
    for k in range(warmup + args.ticks):
        command = trajectory.sample((k + 1) * DT)
        start = time.perf_counter_ns()
        plant.step(*command)
        if k >= warmup:
            elapsed[k - warmup] = (time.perf_counter_ns() - start) * 1e-3
    substeps = round(DT / config.timestep_s)
    print(
        f"plant tick, dt = {DT * 1e3:g} ms, {substeps} substeps of {config.timestep_s * 1e3:g} ms, "
        f"{args.ticks} ticks: median {np.median(elapsed):.1f} µs, "
        f"p99 {np.percentile(elapsed, 99):.1f} µs, max {elapsed.max():.1f} µs"
    )
    print(f"{cpu_model()}, {datetime.date.today().isoformat()}, Python {platform.python_version()}")


if __name__ == "__main__":
    main()
