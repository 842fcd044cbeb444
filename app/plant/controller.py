"""Joint controllers: feed-forward inverse dynamics plus decentralised PD (eq. 10).

    τ = τ_motor(q_r, q̇_r, q̈_r) + K_P·(q_r − q) + K_D·(q̇_r − q̇)

is what the controller asks of the motor; the motor delivers it saturated at ±τ_max (MuJoCo's
actuator `ctrlrange`, set from the robot's limits at load). The plant reports both, so that a
demand beyond the limit shows (`PlantState.tau_demand`) where the saturated output never could.

with `(q_r, q̇_r, q̈_r)` the reference, `(q, q̇)` the measured state and τ_motor the robot model's
motor torque: the rigid-body torque M·q̈ + N + G of eq. 10 (Pinocchio RNEA) minus the A2
counterbalance at q_r (the spring delivers that share). The gains are diagonal and constant, tuned
per joint from the mass matrix at the home pose:

    K_P,i = M_ii(q_home)·ω²,   K_D,i = 2ζω·M_ii(q_home),   ω = 2π·bandwidth_hz

so every joint's error obeys ë + 2ζω·ė + ω²·e ≈ 0 near home, like a robot's position interface.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from app.plant.config import PlantConfig
from app.robot import Robot


class JointController:
    """Motor torques for the 7 joints (N for the linear axis, N·m for A1–A6).

    Args:
        robot: The robot model (Pinocchio dynamics, limits, home pose).
        config: Plant parameters (bandwidth, damping ratio).
    """

    def __init__(self, robot: Robot, config: PlantConfig) -> None:
        self._robot = robot
        self._data = robot.new_pin_data()
        mass = pin.crba(robot.pin_model, robot.new_pin_data(), robot.q_home)
        inertia = np.diag(mass).copy()
        omega = 2.0 * math.pi * config.bandwidth_hz
        self.kp = inertia * omega**2
        self.kd = inertia * 2.0 * config.damping_ratio * omega
        self._error = np.zeros(robot.q_home.size)

    def torque(
        self, q: np.ndarray, qd: np.ndarray, reference: np.ndarray, out: np.ndarray
    ) -> np.ndarray:
        """Write the torque demand (before the motor's saturation) into `out` (7,), return it.

        Args:
            q: Measured position, (7,), m and rad.
            qd: Measured speed, (7,), m/s and rad/s.
            reference: Rows (q_r, q̇_r, q̈_r), shape (3, 7).
        """
        q_r, qd_r, qdd_r = reference
        error = self._error
        out[:] = self._robot.motor_torque(self._data, q_r, qd_r, qdd_r)
        np.subtract(q_r, q, out=error)
        error *= self.kp
        out += error
        np.subtract(qd_r, qd, out=error)
        error *= self.kd
        out += error
        return out
