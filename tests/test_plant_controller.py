"""Joint controllers: exact feed-forward on the reference, PD on the error, the demand unclipped
(the motor saturates it: tests/test_plant_core.py)."""

from __future__ import annotations

import math

import numpy as np

from app.plant.config import PlantConfig
from app.plant.controller import JointController
from app.robot import load_robot


def test_on_the_reference_the_torque_is_the_motor_torque() -> None:
    robot = load_robot()
    controller = JointController(robot, PlantConfig())
    q = robot.q_home + 0.1
    reference = np.stack([q, np.full(7, 0.2), np.full(7, -0.1)])
    tau = controller.torque(q, reference[1], reference, out=np.zeros(7))
    expected = robot.motor_torque(robot.new_pin_data(), *reference)
    np.testing.assert_allclose(tau, expected, rtol=1e-12)


def test_gains_set_the_bandwidth_and_a_large_error_asks_beyond_the_limit() -> None:
    robot = load_robot()
    config = PlantConfig(bandwidth_hz=5.0, damping_ratio=0.7)
    controller = JointController(robot, config)
    omega = 2 * math.pi * 5.0
    np.testing.assert_allclose(controller.kd / controller.kp, 2 * 0.7 / omega)
    reference = np.stack([robot.q_home, np.zeros(7), np.zeros(7)])
    small = robot.q_home - 1e-4
    tau = controller.torque(small, np.zeros(7), reference, out=np.zeros(7))
    ff = robot.motor_torque(robot.new_pin_data(), *reference)
    np.testing.assert_allclose(tau - ff, controller.kp * 1e-4, rtol=1e-6)
    far = robot.q_home - np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    tau = controller.torque(far, np.zeros(7), reference, out=np.zeros(7))
    assert np.all(np.abs(tau) > robot.limits.tau_max), tau / robot.limits.tau_max
