"""µs per washout step (median, p99) over an aerobatic-like cue: roll into inverted flight and
out, a push-over, a turn with a lateral force and noise. Target: p99 ≤ 50 µs.

    .venv/bin/python benchmarks/washout_step.py [--steps 20000]
"""

from __future__ import annotations

import argparse
import datetime
import math
import platform
import time
from pathlib import Path

import numpy as np

from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.core import Washout
from app.washout.negative_g import G0

DT = 0.004


def cpu_model() -> str:
    info = Path("/proc/cpuinfo")
    if info.exists():
        for line in info.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def cues(steps: int) -> list[tuple]:
    """(f_A, omega_A, q_LA, euler, euler_rate) per tick, numpy arrays as the service gives them."""
    rng = np.random.default_rng(0)
    out = []
    for k in range(steps):
        t = k * DT
        roll_rate = math.pi * math.sin(0.4 * t)  # rolls through inverted and back
        roll = -math.pi / 0.4 * math.cos(0.4 * t) + math.pi / 0.4
        pitch = 0.3 * math.sin(0.25 * t)
        pitch_rate = 0.075 * math.cos(0.25 * t)
        euler = np.array([roll % (2 * math.pi), pitch, 0.1 * t])
        rates = np.array([roll_rate, pitch_rate, 0.1])
        q_LA = np.array(quat.from_euler_zyx(*euler))
        g_A = np.array(quat.rotate(quat.conjugate(q_LA), (0.0, 0.0, -G0)))
        push = -2.0 * G0 * max(0.0, math.sin(0.1 * t)) ** 8  # a push-over now and then
        a_A = np.array([0.0, 0.3 * G0 * math.sin(0.2 * t), push]) + rng.normal(scale=0.2, size=3)
        out.append((a_A - g_A, np.array([roll_rate, pitch_rate, 0.1]), q_LA, euler, rates))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    washout = Washout(WashoutConfig(), DT, np.array([2.0, 0.0, 1.6]))
    inputs = cues(args.steps)
    for cue in inputs[:500]:  # warm up
        washout.step(*cue)
    washout.reset()
    times = np.empty(len(inputs))
    clock = time.perf_counter_ns
    for i, cue in enumerate(inputs):
        start = clock()
        washout.step(*cue)
        times[i] = clock() - start
    us = times / 1000.0
    print(
        f"washout step: {len(us)} steps, median {np.median(us):.1f} µs, "
        f"p99 {np.percentile(us, 99):.1f} µs, max {us.max():.1f} µs"
    )
    print(
        f"CPU: {cpu_model()}; Python {platform.python_version()}; "
        f"{datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}"
    )


if __name__ == "__main__":
    main()
