"""The plant core: the robot in MuJoCo following joint commands, with a head IMU. No I/O.

One `Plant.step` is one sample time ΔT = n·h of n MuJoCo substeps of h = `timestep_s`:

1. the guard (`guard.py`) accepts the command or refuses it. An accepted command is read as
   eq. 11 defines it (q̇ the mean speed over the tick): the reference (`reference.py`) runs from
   its state to q − ΔT·q̇/2 with speed q̇ at the tick's end, the planner's motion delayed by half
   a tick, within the speed and acceleration limits. No command or a refused one holds (brake to
   standstill within the acceleration limit, then hold the position; docs/conventions.md);
2. the joint controllers (`controller.py`) compute the reference's share of every substep's
   torque demand at once (the feed-forward and the PD's reference terms); at each substep MuJoCo's
   actuators add the PD's measured-state terms and deliver the demand saturated at ±τ_max (the
   actuator's force range), the A2 counterbalance acts as a generalised force at the measured
   position, and MuJoCo integrates one step (`mj_step2`, then `mj_step1` for the new state's
   kinematics and position/velocity sensors);
3. the output is the measured state at the end of the tick, the torque the motors applied in the
   last substep, the largest demand of the tick's substeps (above τ_max: the motor saturated) and
   the head IMU (`imu.py`).

Holds (docs/runtime.md#the-plants-hold-and-the-rejoin): a tick without a command or with a
refused one, while following, starts a hold: `hold_epoch` counts up and `status` goes from
`following` to `braking`, then to `holding` once the reference is at rest at `q_track`. Only an
accepted command ends a hold (`following` again); the shell sees to it that only commands
planned from this hold (the planner's rejoin) reach the core.

The MuJoCo model is the robot's own (`robot/`, the file Pinocchio reads), copied so that setting
the timestep does not change the caller's.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from app.errors import ConfigError
from app.messages import PlantStatus
from app.plant.config import PlantConfig
from app.plant.controller import JointController
from app.plant.guard import CommandGuard
from app.plant.imu import HeadImu
from app.plant.reference import JointReference
from app.robot import A2, Robot


@dataclass(frozen=True)
class PlantOutput:
    """What the robot did in one tick and what the pilot feels, at the end of the tick."""

    q: np.ndarray
    """Measured joint positions (7,): q[0] linear axis m, q[1..6] A1–A6 rad."""
    qd: np.ndarray
    """Measured joint speeds (7,), m/s and rad/s."""
    tau: np.ndarray
    """Motor torques applied in the last substep, after saturation (7,), N and N·m."""
    tau_demand: np.ndarray
    """Largest |torque demand| of each joint's controller over the tick's substeps, before the
    motor's saturation (7,), N and N·m; above τ_max the motor saturated."""
    p_WH: np.ndarray
    """Head position in W (3,), m."""
    q_WH: np.ndarray
    """Head orientation (4,), [w, x, y, z], maps H coordinates into W."""
    f_H: np.ndarray
    """Head accelerometer: specific force a − g in H (3,), m/s²; (0, 0, +9.81) at rest upright."""
    omega_H: np.ndarray
    """Head gyro: angular velocity of H in H (3,), rad/s."""


class Plant:
    """The simulated robot: command in, measured state and head IMU out.

    Args:
        robot: The robot model (MuJoCo and Pinocchio models, limits, counterbalance).
        config: Plant parameters.
        dt: Sample time ΔT, s; an integer multiple of `config.timestep_s`.
        q0: Initial joint position (7,), at rest; defaults to `robot.q_home`.

    Raises:
        ConfigError: `dt` is not a whole number of substeps, or `q0` is outside the limits.
    """

    def __init__(
        self, robot: Robot, config: PlantConfig, dt: float, q0: np.ndarray | None = None
    ) -> None:
        substeps = round(dt / config.timestep_s)
        if substeps < 1 or abs(substeps * config.timestep_s - dt) > 1e-9 * dt:
            raise ConfigError(
                f"dt = {dt} s is not a whole number of plant.timestep_s = {config.timestep_s} s"
            )
        limits = robot.limits
        self._robot = robot
        self._model = copy.deepcopy(robot.mj_model)
        self._model.opt.timestep = config.timestep_s
        self._data = mujoco.MjData(self._model)
        self._views = (self._data.qpos, self._data.qvel, self._data.ctrl, self._data.qfrc_applied)
        if np.any(self._model.actuator_gear[:, 0] != 1.0):
            raise ConfigError("the plant drives each joint by a motor of gear 1 (force = torque)")
        self._guard = CommandGuard(limits, dt, config.guard_tolerance)
        self._reference_args = (dt, substeps, config.hold_deceleration * limits.qdd_max)
        self._controller = JointController(robot, config)
        self._controller.drive(self._model)
        self._imu = HeadImu(self._model)
        self._zeros = np.zeros(robot.q_home.size)
        self._control = np.zeros((substeps, robot.q_home.size))
        self._measured = np.zeros((2, substeps, robot.q_home.size))  # q, q̇ at each substep's start
        self._demand = np.zeros((substeps, robot.q_home.size))
        self.status = PlantStatus.FOLLOWING
        self.hold_epoch = 0
        """Holds entered so far."""
        self.hold_reason = ""
        """Why the current (last) hold began: "command_timeout" or "refused_command"."""
        self.start_at(robot.q_home if q0 is None else q0)

    def start_at(self, q0: np.ndarray) -> None:
        """The robot at rest at q0 (7,), m and rad, its reference holding there (the start of a
        run: before the first `step`).

        Raises:
            ConfigError: `q0` is outside the limits or not of shape (7,).
        """
        q0 = np.array(q0, dtype=float)
        limits = self._robot.limits
        if q0.shape != limits.q_min.shape or not np.all(
            (limits.q_min <= q0) & (q0 <= limits.q_max)
        ):
            raise ConfigError(f"q0 = {q0.tolist()} is outside [q_min, q_max] or not of shape (7,)")
        self._data.qpos[:] = q0
        self._data.qvel[:] = 0.0
        mujoco.mj_forward(self._model, self._data)
        self._reference = JointReference(q0, *self._reference_args)

    @property
    def q_track(self) -> np.ndarray:
        """The joint controllers' reference position at the end of the last tick (7,)."""
        return self._reference.state[0]

    @property
    def refused_commands(self) -> int:
        """Commands the guard refused so far (non-finite, wrong shape, or outside the limits)."""
        return self._guard.refused

    def step(
        self,
        q_cmd: np.ndarray | None = None,
        qd_cmd: np.ndarray | None = None,
        qdd_cmd: np.ndarray | None = None,
    ) -> PlantOutput:
        """Advance one sample time ΔT toward the command of this tick (eq. 11).

        The joints track the command delayed by half a tick: at the tick's end the reference is
        at q_cmd − ΔT·qd_cmd/2 with speed qd_cmd (see `reference.py`).

        Args:
            q_cmd: Commanded position at the tick's end (7,), m and rad; None (no fresh command)
                holds (a hold begun this way has the reason "command_timeout").
            qd_cmd: Commanded mean speed over the tick Δq/ΔT (7,), m/s and rad/s; None means zero.
            qdd_cmd: Commanded acceleration (7,), m/s² and rad/s², checked by the guard only;
                None means zero.
        """
        reference = self._reference
        if q_cmd is not None and self._guard.accept(
            q := np.asarray(q_cmd, dtype=float),
            qd := self._zeros if qd_cmd is None else np.asarray(qd_cmd, dtype=float),
            self._zeros if qdd_cmd is None else np.asarray(qdd_cmd, dtype=float),
            reference.state[0],
            reference.state[1],
        ):
            reference.follow(q, qd)
            self.status = PlantStatus.FOLLOWING
        else:
            if self.status is PlantStatus.FOLLOWING:
                self.hold_epoch += 1
                self.hold_reason = "command_timeout" if q_cmd is None else "refused_command"
            reference.hold()
            at_rest = not np.any(reference.state[1])
            self.status = PlantStatus.HOLDING if at_rest else PlantStatus.BRAKING
        model, data = self._model, self._data
        qpos, qvel, ctrl, applied = self._views
        control, (q_meas, qd_meas), demand = self._control, self._measured, self._demand
        counterbalance = self._robot.counterbalance.torque
        self._controller.command(reference.substeps, out=control)
        for j, u in enumerate(control):
            ctrl[:] = u  # the motor adds −K_P·q − K_D·q̇ and saturates
            q_meas[j] = qpos
            qd_meas[j] = qvel
            applied[A2] = counterbalance(qpos[A2])
            mujoco.mj_step2(model, data)
            mujoco.mj_step1(model, data)
        self._controller.torque(control, q_meas, qd_meas, out=demand)
        np.abs(demand, out=demand)
        p_WH, q_WH = self._imu.pose(data)
        return PlantOutput(
            q=data.qpos.copy(),
            qd=data.qvel.copy(),
            tau=data.qfrc_actuator.copy(),
            tau_demand=demand.max(axis=0),
            p_WH=p_WH,
            q_WH=q_WH,
            f_H=self._imu.specific_force(data),
            omega_H=self._imu.angular_velocity(data),
        )
