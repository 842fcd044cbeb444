"""Head IMU: gravity at rest, upright and rolled; agreement with Pinocchio kinematics in motion."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from app.plant.config import PlantConfig
from app.plant.core import Plant
from app.plant.trajectory import CosineTrajectory
from app.robot import Robot, load_robot

DT = 0.004
G = 9.81


@pytest.fixture(scope="module")
def robot() -> Robot:
    return load_robot()


def settle(plant: Plant, ticks: int = 50):
    for _ in range(ticks):
        out = plant.step()
    return out


def test_at_rest_in_home_pose_the_head_feels_plus_one_g_on_z(robot: Robot) -> None:
    out = settle(Plant(robot, PlantConfig(), DT))
    np.testing.assert_allclose(out.f_H, [0.0, 0.0, G], atol=0.01)
    np.testing.assert_allclose(out.omega_H, 0.0, atol=1e-6)
    np.testing.assert_allclose(out.q_WH, [1.0, 0.0, 0.0, 0.0], atol=1e-9)


def test_rolled_90_deg_about_x_gravity_appears_on_plus_y(robot: Robot) -> None:
    # A6 turns the cell about its own x axis (the A6 axis is −x of link 6): q6 = −π/2 rolls +90°
    q0 = robot.q_home.copy()
    q0[6] -= np.pi / 2
    _, q_WH = robot.head_pose(q0)
    half = np.sqrt(0.5)
    np.testing.assert_allclose(q_WH, [half, half, 0.0, 0.0], atol=1e-9)  # R_WH = R_x(+90°)
    out = settle(Plant(robot, PlantConfig(), DT, q0))
    # f_H = R_WHᵀ·(0, 0, +g): H's y axis (left) points up
    np.testing.assert_allclose(out.f_H, [0.0, G, 0.0], atol=0.01)


def pinocchio_imu(
    robot: Robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(f_H = R_WHᵀ·(a − g) in m/s², ω_H in rad/s) from Pinocchio kinematics of the head frame."""
    model, data, frame = robot.pin_model, robot.new_pin_data(), robot.head_frame_id
    pin.forwardKinematics(model, data, q, qd, qdd)
    placement = pin.updateFramePlacement(model, data, frame)
    a_H = pin.getFrameClassicalAcceleration(model, data, frame, pin.LOCAL).linear
    omega_H = pin.getFrameVelocity(model, data, frame, pin.LOCAL).angular
    return a_H + placement.rotation.T @ np.array([0.0, 0.0, G]), omega_H


def test_imu_agrees_with_pinocchio_kinematics_of_the_measured_motion(robot: Robot) -> None:
    omega = np.array([1.2, 1.0, 0.9, 0.8, 1.5, 1.4, 1.6])
    trajectory = CosineTrajectory(robot.q_home, 0.3 * robot.limits.qdd_max / omega**2, omega)
    plant = Plant(robot, PlantConfig(), DT)
    outs = [plant.step(*command) for command in zip(*trajectory.commands(500, DT), strict=True)]
    qd = np.array([o.qd for o in outs])
    errors, gyro_errors = [], []
    for k in range(1, len(outs) - 1):
        qdd = (qd[k + 1] - qd[k - 1]) / (2 * DT)  # measured acceleration, central difference
        f_pin, omega_pin = pinocchio_imu(robot, outs[k].q, outs[k].qd, qdd)
        errors.append(outs[k].f_H - f_pin)
        gyro_errors.append(outs[k].omega_H - omega_pin)
    rms = float(np.sqrt(np.mean(np.sum(np.square(errors), axis=1))))
    gyro_rms = float(np.sqrt(np.mean(np.sum(np.square(gyro_errors), axis=1))))
    print(f"f_H error {rms:.5f} m/s² RMS, ω_H error {gyro_rms:.2e} rad/s RMS")
    peak = max(float(np.linalg.norm(o.f_H - [0, 0, G])) for o in outs)
    assert peak > 0.5, f"the trajectory barely moves the head: peak |f_H − g| = {peak:.3f} m/s²"
    assert rms < 0.05, f"IMU vs Pinocchio specific force: {rms:.4f} m/s² RMS, expected < 0.05"
    assert gyro_rms < 1e-6, f"gyro vs Pinocchio: {gyro_rms:.2e} rad/s RMS, expected < 1e-6"
