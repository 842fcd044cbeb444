"""Plant tick time: µs per `Plant.step` on a smooth trajectory (ΔT = 4 ms, 1 ms substeps).

    .venv/bin/python benchmarks/plant_tick.py [--ticks N] [--quick]

Prints the median, p99 and max over N ticks (after a warm-up of 250). Target: p99 ≤ 150 µs.
--quick: 100 ticks.
"""

from __future__ import annotations

import time

import numpy as np
from _common import header, parser, percentiles

from app.plant.config import PlantConfig
from app.plant.core import Plant
from app.plant.trajectory import CosineTrajectory
from app.robot import load_robot

DT = 0.004
WARMUP = 250


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--ticks", type=int, default=5000)
    args = p.parse_args()
    ticks = 100 if args.quick else args.ticks
    robot = load_robot()
    config = PlantConfig()
    substeps = round(DT / config.timestep_s)
    header(
        f"plant tick, dt = {DT * 1e3:g} ms, {substeps} substeps of "
        f"{config.timestep_s * 1e3:g} ms, {ticks} ticks after {WARMUP} warm-up"
    )
    plant = Plant(robot, config, DT)
    omega = np.array([1.2, 1.0, 0.9, 0.8, 1.5, 1.4, 1.6])
    trajectory = CosineTrajectory(robot.q_home, 0.2 * robot.limits.qdd_max / omega**2, omega)
    elapsed = np.zeros(ticks)
    for k in range(WARMUP + ticks):
        command = trajectory.sample((k + 1) * DT)
        start = time.perf_counter_ns()
        plant.step(*command)
        if k >= WARMUP:
            elapsed[k - WARMUP] = (time.perf_counter_ns() - start) * 1e-3
    percentiles("plant tick", elapsed)


if __name__ == "__main__":
    main()
