"""Correction limits: whatever the targets, the output stays in the window, at the speed and
acceleration limits; a feasible trajectory passes unchanged; braking comes to rest."""

from __future__ import annotations

import numpy as np
import pytest

from app.plant.rsi.joints import JointMap
from app.plant.rsi.limits import CorrectionLimits, window
from app.plant.trajectory import CosineTrajectory
from app.robot import load_robot

DT = 0.004
ROBOT = load_robot()
LIMITS = ROBOT.limits
SLACK = 1e-9


def _check(qs: np.ndarray, lo: np.ndarray, hi: np.ndarray, q0: np.ndarray) -> None:
    assert np.all(qs >= lo - SLACK) and np.all(qs <= hi + SLACK)
    v = np.diff(qs, axis=0, prepend=[q0]) / DT
    assert np.all(np.abs(v) <= LIMITS.qd_max * (1 + 1e-9))
    a = np.diff(v, axis=0, prepend=[np.zeros(7)]) / DT
    assert np.all(np.abs(a) <= LIMITS.qdd_max * (1 + 1e-6)), np.abs(a).max(axis=0) / LIMITS.qdd_max


def test_the_window_is_the_axiscorr_window_inside_the_robots_range() -> None:
    joints = JointMap((1, -1, 1, 1, 1, 1, 1), (0.0,) * 7)
    q0 = ROBOT.q_home
    lower = np.array([-100.0, -5.0, -10.0, -10.0, -10.0, -10.0, -400.0])
    upper = np.array([100.0, 20.0, 10.0, 10.0, 10.0, 10.0, 400.0])
    lo, hi = window(LIMITS, joints.scale, q0, lower, upper)
    assert lo[0] == pytest.approx(q0[0] - 0.1) and hi[0] == pytest.approx(q0[0] + 0.1)
    assert lo[1] == pytest.approx(q0[1] - np.radians(20)) and hi[1] == pytest.approx(np.radians(5))
    assert lo[6] == LIMITS.q_min[6] and hi[6] == LIMITS.q_max[6]


@pytest.mark.parametrize("seed", range(5))
def test_wild_targets_never_leave_the_limits(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lo, hi = LIMITS.q_min, LIMITS.q_max
    q0 = ROBOT.q_home
    limiter = CorrectionLimits(LIMITS, DT, lo, hi, q0)
    qs = []
    for k in range(3000):
        if k % 400 < 200:  # jumps far outside the range, now and then a non-finite one
            target = lo + (hi - lo) * rng.uniform(-1.0, 2.0, 7)
            if k % 97 == 0:
                target[rng.integers(7)] = np.nan if k % 2 else np.inf
            qs.append(limiter.step(target).copy())
        else:
            qs.append(limiter.step(hi + 1.0, hi + 1.0).copy())
    _check(np.array(qs), lo, hi, q0)
    assert limiter.limited > 0


def test_a_feasible_trajectory_passes_unchanged() -> None:
    q0 = ROBOT.q_home
    trajectory = CosineTrajectory(
        q0, 0.2 * np.ones(7) * [0.5, 1, 0.2, 0.2, 1, 0.2, 2], np.full(7, 1.0)
    )
    assert np.all(trajectory.peak_acceleration < LIMITS.qdd_max)
    limiter = CorrectionLimits(LIMITS, DT, LIMITS.q_min, LIMITS.q_max, q0)
    for k in range(1, 1000):
        q = limiter.step(trajectory.sample(k * DT)[0])
        np.testing.assert_allclose(q, trajectory.sample(k * DT)[0], atol=1e-12)
    assert limiter.limited == 0


def test_settling_on_a_target_that_stopped_brakes_onto_it() -> None:
    q0 = ROBOT.q_home
    limiter = CorrectionLimits(LIMITS, DT, LIMITS.q_min, LIMITS.q_max, q0)
    qs = [limiter.step(q0 + LIMITS.qd_max * DT * k).copy() for k in range(1, 200)]
    target = qs[-1].copy()  # the last command, repeated: the planner's command is late
    qs += [limiter.step(target, target).copy() for _ in range(2000)]
    _check(np.array(qs), LIMITS.q_min, LIMITS.q_max, q0)
    assert limiter.at_rest
    overshoot = np.abs(qs[-1] - target)
    assert np.all(overshoot < 1e-6), overshoot


def test_braking_comes_to_rest_within_the_limits() -> None:
    q0 = ROBOT.q_home
    limiter = CorrectionLimits(LIMITS, DT, LIMITS.q_min, LIMITS.q_max, q0)
    qs = [limiter.step(q0 + 0.5 * LIMITS.qd_max * DT * k).copy() for k in range(1, 300)]
    t_stop = np.max(np.abs(limiter.v) / LIMITS.qdd_max)
    assert t_stop > 0.5
    cycles = 0
    while not limiter.at_rest:
        qs.append(limiter.brake().copy())
        cycles += 1
        assert cycles < 2000
    _check(np.array(qs), LIMITS.q_min, LIMITS.q_max, q0)
    assert cycles * DT == pytest.approx(t_stop, abs=2 * DT)
