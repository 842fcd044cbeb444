"""What the pilot feels, from the kinematics of the measured motion (the real robot has no head
IMU on the bus): `plant/state` of an RSI run. No I/O.

From the measured positions of the last three controller cycles q_{k−2}, q_{k−1}, q_k (each
T apart, T from the IPOC stamps) the speed and acceleration are backward differences,

    q̇_k = (q_k − q_{k−1})/T,   q̈_k = (q̇_k − q̇_{k−1})/T,

and Pinocchio gives the head's pose p_WH, q_WH, its angular velocity ω_H (frame velocity, LOCAL)
and its specific force f_H = R_WHᵀ·(a_WH − g) (classical acceleration, LOCAL, minus gravity),
(0, 0, +g) at rest upright as the plant's accelerometer reads (app/plant/imu.py). The
torque is eq. 10's motor torque of that motion (`Robot.motor_torque`), computed, not measured.
A real robot's encoder quantisation makes the second difference noisy: these are the kinematic
figures of the measured positions, stated as such, not an IMU.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from app.robot import Robot


@dataclass(frozen=True)
class MeasuredState:
    """The fields of `messages.PlantState` that come from the measured motion."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tau_demand: np.ndarray
    p_WH: np.ndarray
    q_WH: np.ndarray
    f_H: np.ndarray
    omega_H: np.ndarray


class MeasuredMotion:
    """Backward differences of the measured positions and the head's kinematics (module doc).

    Args:
        robot: The robot model.
        q0: The first measured position (7,), m and rad (taken as at rest).
    """

    def __init__(self, robot: Robot, q0: np.ndarray) -> None:
        self._robot = robot
        self._data = robot.new_pin_data()
        self._q = np.array(q0, dtype=float)
        self._qd = np.zeros_like(self._q)

    def update(self, q: np.ndarray, dt: float) -> MeasuredState:
        """The state at the measured position `q` (7,), `dt` (s) after the last one."""
        robot, model, data = self._robot, self._robot.pin_model, self._data
        q = np.array(q, dtype=float)
        qd = (q - self._q) / dt
        qdd = (qd - self._qd) / dt
        self._q, self._qd = q, qd
        pin.forwardKinematics(model, data, q, qd, qdd)
        frame = robot.head_frame_id
        placement = pin.updateFramePlacement(model, data, frame)
        omega = pin.getFrameVelocity(model, data, frame, pin.LOCAL).angular
        accel = pin.getFrameClassicalAcceleration(model, data, frame, pin.LOCAL).linear
        f_H = accel - placement.rotation.T @ model.gravity.linear
        p_WH, q_WH = robot.head_pose(q)
        tau = robot.motor_torque(data, q, qd, qdd)
        return MeasuredState(q=q, qd=qd, qdd=qdd, tau=tau, tau_demand=np.abs(tau), p_WH=p_WH,
                             q_WH=q_WH, f_H=f_H, omega_H=omega.copy())  # fmt: skip
