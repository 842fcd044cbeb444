"""Joint controllers: exact feed-forward on the reference, PD on the error, the demand unclipped
(the motor saturates it: tests/test_plant_core.py), and MuJoCo's motors applying the law's
measured-state part exactly."""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np

from app.plant.config import PlantConfig
from app.plant.controller import JointController
from app.robot import load_robot


def _demand(controller: JointController, q, qd, reference: np.ndarray) -> np.ndarray:
    u = controller.command(reference[None], out=np.zeros((1, 7)))[0]
    return controller.torque(u, q, qd, out=np.zeros(7))


def test_on_the_reference_the_torque_is_the_motor_torque() -> None:
    robot = load_robot()
    controller = JointController(robot, PlantConfig())
    q = robot.q_home + 0.1
    reference = np.stack([q, np.full(7, 0.2), np.full(7, -0.1)])
    tau = _demand(controller, q, reference[1], reference)
    expected = robot.motor_torque(robot.new_pin_data(), *reference)
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))


def test_gains_set_the_bandwidth_and_a_large_error_asks_beyond_the_limit() -> None:
    robot = load_robot()
    config = PlantConfig(bandwidth_hz=5.0, damping_ratio=0.7)
    controller = JointController(robot, config)
    omega = 2 * math.pi * 5.0
    np.testing.assert_allclose(controller.kd / controller.kp, 2 * 0.7 / omega)
    reference = np.stack([robot.q_home, np.zeros(7), np.zeros(7)])
    small = robot.q_home - 1e-4
    tau = _demand(controller, small, np.zeros(7), reference)
    ff = robot.motor_torque(robot.new_pin_data(), *reference)
    np.testing.assert_allclose(tau - ff, controller.kp * 1e-4, rtol=1e-6)
    far = robot.q_home - np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    tau = _demand(controller, far, np.zeros(7), reference)
    assert np.all(np.abs(tau) > robot.limits.tau_max), tau / robot.limits.tau_max


def test_the_driven_motors_apply_the_demand_saturated() -> None:
    """With `drive`, MuJoCo's actuator force at any measured state is the controller's demand
    for that state, clipped to ±τ_max: small errors pass whole, large ones saturate."""
    robot = load_robot()
    controller = JointController(robot, PlantConfig())
    model = copy.deepcopy(robot.mj_model)
    controller.drive(model)
    data = mujoco.MjData(model)
    reference = np.stack([robot.q_home, np.full(7, 0.01), np.zeros(7)])
    u = controller.command(reference[None], out=np.zeros((1, 7)))[0]
    tau_max = robot.limits.tau_max
    for offset, saturated in ((1e-4, False), (0.5, True)):
        q = reference[0] - offset * np.array([1, -1, 1, -1, 1, -1, 1])
        qd = reference[1] + offset
        data.qpos[:], data.qvel[:], data.ctrl[:] = q, qd, u
        mujoco.mj_forward(model, data)
        demand = controller.torque(u, q, qd, out=np.zeros(7))
        assert np.any(np.abs(demand) > tau_max) == saturated, demand / tau_max
        np.testing.assert_allclose(
            data.actuator_force, np.clip(demand, -tau_max, tau_max), rtol=1e-9, atol=1e-6
        )
