"""Joint controllers: feed-forward inverse dynamics plus decentralised PD (eq. 10).

    τ = τ_motor(q_r, q̇_r, q̈_r) + K_P·(q_r − q) + K_D·(q̇_r − q̇)

is what the controller asks of the motor; the motor delivers it saturated at ±τ_max (MuJoCo's
actuator `forcerange`, set from the robot's limits at load). The plant reports both, so that a
demand beyond the limit shows (`PlantState.tau_demand`) where the saturated output never could.

with `(q_r, q̇_r, q̈_r)` the reference, `(q, q̇)` the measured state and τ_motor the robot model's
motor torque: the rigid-body torque M·q̈ + N + G of eq. 10 (Pinocchio RNEA) minus the A2
counterbalance at q_r (the spring delivers that share). The gains are diagonal and constant, tuned
per joint from the mass matrix at the home pose:

    K_P,i = M_ii(q_home)·ω²,   K_D,i = 2ζω·M_ii(q_home),   ω = 2π·bandwidth_hz

so every joint's error obeys ë + 2ζω·ė + ω²·e ≈ 0 near home, like a robot's position interface.

The law is split where it is evaluated. The part that depends on the reference only,

    u = τ_motor(q_r, q̇_r, q̈_r) + K_P·q_r + K_D·q̇_r                     (`command`)

is computed for all of a tick's substeps at once; the part that depends on the measured state,
−K_P·q − K_D·q̇, is MuJoCo's own: `drive` makes each motor an affine actuator of force
u − K_P·q − K_D·q̇ (gain 1, bias (0, −K_P, −K_D)), evaluated at every substep's state inside
`mj_step` and saturated there by the actuator's `forcerange`. The integrator is explicit
(Euler), so the velocity term acts exactly as the explicit PD did.
"""

from __future__ import annotations

import math

import mujoco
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
        self._feedback = np.zeros(robot.q_home.size)

    def drive(self, model: mujoco.MjModel) -> None:
        """Make `model`'s motors apply u − K_P·q − K_D·q̇ for the control u, saturated at their
        `forcerange` (the control itself unlimited): the PD's measured-state part in MuJoCo."""
        model.actuator_gaintype[:] = mujoco.mjtGain.mjGAIN_FIXED
        model.actuator_gainprm[:] = 0.0
        model.actuator_gainprm[:, 0] = 1.0
        model.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_AFFINE
        model.actuator_biasprm[:] = 0.0
        model.actuator_biasprm[:, 1] = -self.kp
        model.actuator_biasprm[:, 2] = -self.kd
        model.actuator_ctrllimited[:] = 0
        model.actuator_forcelimited[:] = 1

    def command(self, reference: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write the controls u = τ_motor + K_P·q_r + K_D·q̇_r of each reference row into `out`.

        Args:
            reference: Rows (q_r, q̇_r, q̈_r) of each substep, shape (n, 3, 7).
            out: The controls, shape (n, 7), N and N·m.
        """
        self._robot.motor_torques(self._data, reference, out)
        out += self.kp * reference[:, 0]
        out += self.kd * reference[:, 1]
        return out

    def torque(self, u: np.ndarray, q: np.ndarray, qd: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write the torque demand u − K_P·q − K_D·q̇ (before the motor's saturation) into `out`.

        Args:
            u: Controls from `command`, shape (…, 7).
            q: Measured positions, shape (…, 7), m and rad.
            qd: Measured speeds, shape (…, 7), m/s and rad/s.
        """
        np.multiply(self.kp, q, out=out)
        out += self.kd * qd
        np.subtract(u, out, out=out)
        return out
