"""µs per washout step (median, p99) over an aerobatic-like cue: roll into inverted flight and
out, a push-over, a turn with a lateral force and noise. Target: p99 ≤ 50 µs.

    .venv/bin/python benchmarks/washout_step.py [--steps 20000] [--quick]

--quick: 200 steps.
"""

from __future__ import annotations

import math
import time

import numpy as np
from _common import header, parser, percentiles

from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.core import Washout
from app.washout.negative_g import G0

DT = 0.004


def cues(steps: int) -> list[tuple]:
    """(f_A, omega_A, q_LA) per tick, numpy arrays as the service gives them."""
    rng = np.random.default_rng(0)
    out = []
    for k in range(steps):
        t = k * DT
        roll_rate = math.pi * math.sin(0.4 * t)  # rolls through inverted and back
        roll = -math.pi / 0.4 * math.cos(0.4 * t) + math.pi / 0.4
        pitch = 0.3 * math.sin(0.25 * t)
        pitch_rate = 0.075 * math.cos(0.25 * t)
        euler = np.array([roll % (2 * math.pi), pitch, 0.1 * t])
        q_LA = np.array(quat.from_euler_zyx(*euler))
        g_A = np.array(quat.rotate(quat.conjugate(q_LA), (0.0, 0.0, -G0)))
        push = -2.0 * G0 * max(0.0, math.sin(0.1 * t)) ** 8  # a push-over now and then
        a_A = np.array([0.0, 0.3 * G0 * math.sin(0.2 * t), push]) + rng.normal(scale=0.2, size=3)
        out.append((a_A - g_A, np.array([roll_rate, pitch_rate, 0.1]), q_LA))
    return out


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--steps", type=int, default=20000)
    args = p.parse_args()
    steps = 200 if args.quick else args.steps
    header(f"washout step: {steps} steps of an aerobatic-like cue after a warm-up of 500")
    washout = Washout(WashoutConfig(), DT, np.array([2.0, 0.0, 1.6]))
    inputs = cues(max(steps, 500))
    for cue in inputs[:500]:  # warm up
        washout.step(*cue)
    washout.reset()
    inputs = inputs[:steps]
    times = np.empty(len(inputs))
    clock = time.perf_counter_ns
    for i, cue in enumerate(inputs):
        start = clock()
        washout.step(*cue)
        times[i] = clock() - start
    percentiles("washout step", times / 1000.0)


if __name__ == "__main__":
    main()
