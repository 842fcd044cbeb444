"""Joint reference: the cubic reproduces constant acceleration exactly, stays within the limits of
the commands it follows, re-joins after a hold; the hold brake stops within limits."""

from __future__ import annotations

import numpy as np

from app.plant.reference import JointReference
from app.plant.trajectory import planner_commands, trapezoid_speeds

DT = 0.004
N = 4
BRAKE = np.array([1.0, 2.0, 2.0, 2.0, 4.0, 4.0, 4.0])


def test_follow_reproduces_constant_acceleration_at_every_substep() -> None:
    rng = np.random.default_rng(7)
    p0, v0, a = rng.normal(size=(3, 7)) * np.array([[1.0], [1.0], [3.0]])
    reference = JointReference(p0, DT, N, BRAKE)
    reference.state[:] = [p0, v0, a]
    v1 = v0 + a * DT
    p1 = p0 + v0 * DT + 0.5 * a * DT**2
    reference.follow(p1 + 0.5 * DT * v1, v1)  # the planner's q_k = p1 + ΔT·q̇_k/2 (eq. 11)
    for j in range(N + 1):
        tau = j * DT / N
        expected = [p0 + v0 * tau + 0.5 * a * tau**2, v0 + a * tau, a]
        row = reference.substeps[j] if j < N else reference.state
        np.testing.assert_allclose(row, expected, rtol=1e-9, atol=1e-12)


def test_a_planner_stream_at_the_limits_keeps_the_reference_within_them() -> None:
    qd_max = np.array([2.0, 1.7, 1.4, 1.6, 1.6, 1.7, 2.8])
    qdd_max = np.array([3.0, 1.4, 0.8, 0.6, 3.9, 4.0, 4.5])
    q, qd, qdd = planner_commands(np.zeros(7), trapezoid_speeds(qd_max, qdd_max, DT, 20), DT)
    reference = JointReference(np.zeros(7), DT, N, BRAKE)
    speed, acceleration = np.zeros(7), np.zeros(7)
    previous = np.zeros(7)
    for k in range(len(q)):
        reference.follow(q[k], qd[k])
        speed = np.maximum(speed, np.abs(reference.substeps[:, 1]).max(axis=0))
        acceleration = np.maximum(acceleration, np.abs(reference.substeps[:, 2]).max(axis=0))
        np.testing.assert_allclose(reference.substeps[:, 2], np.tile(qdd[k], (N, 1)), atol=1e-9)
        # at the tick's end: the midpoint of the step, at its mean speed
        np.testing.assert_allclose(reference.state[0], 0.5 * (previous + q[k]), atol=1e-12)
        np.testing.assert_allclose(reference.state[1], qd[k], atol=1e-12)
        previous = q[k]
    # both limits are reached and never exceeded beyond rounding (q̈ from positions: ~1e-9)
    assert np.all(speed <= qd_max * (1 + 1e-12)) and np.all(speed >= qd_max * (1 - 1e-12))
    assert np.all(acceleration <= qdd_max * (1 + 1e-8)), acceleration / qdd_max - 1
    assert np.all(acceleration >= qdd_max * (1 - 1e-8)), acceleration / qdd_max - 1


def test_after_a_hold_follow_rejoins_without_a_jump() -> None:
    reference = JointReference(np.zeros(7), DT, N, BRAKE)
    v = np.full(7, 0.4)
    reference.state[1] = v
    for _ in range(3):
        reference.hold()
    start = reference.state.copy()
    q = start[0] + 1.5 * DT * v  # the planner went on at speed v
    reference.follow(q, v)
    np.testing.assert_array_equal(reference.substeps[0, :2], start[:2])
    np.testing.assert_allclose(reference.state[:2], [q - 0.5 * DT * v, v], atol=1e-12)


def test_hold_from_rest_keeps_the_position() -> None:
    q0 = np.linspace(-1.0, 1.0, 7)
    reference = JointReference(q0, DT, N, BRAKE)
    reference.hold()
    for j in range(N):
        np.testing.assert_array_equal(reference.substeps[j], [q0, np.zeros(7), np.zeros(7)])
    np.testing.assert_array_equal(reference.state[0], q0)


def test_hold_brakes_all_joints_together_within_the_rate() -> None:
    q0 = np.zeros(7)
    v0 = np.array([0.5, -0.3, 0.2, 0.0, 1.0, -1.0, 0.1])
    reference = JointReference(q0, DT, N, BRAKE)
    reference.state[1] = v0
    t_stop = np.max(np.abs(v0) / BRAKE)  # 0.5 s, set by the linear axis
    ticks = int(np.ceil(t_stop / DT)) + 5
    speeds = []
    for _ in range(ticks):
        reference.hold()
        assert np.all(np.abs(reference.substeps[:, 2]) <= BRAKE + 1e-12)
        speeds.append(reference.state[1].copy())
    speeds = np.array(speeds)
    stopped = np.all(speeds == 0.0, axis=1)
    first = int(np.argmax(stopped))
    assert abs(first * DT + DT - t_stop) < DT, f"stopped after {first + 1} ticks, expected {t_stop}"
    assert stopped[first:].all()
    # speeds stay proportional to v0: the joint-space direction of motion is kept
    ratio = speeds[first // 2] / np.where(v0 == 0.0, 1.0, v0)
    np.testing.assert_allclose(ratio[v0 != 0.0], ratio[0], rtol=1e-9)
    np.testing.assert_allclose(reference.state[0], v0 * t_stop / 2.0, atol=1e-12)
