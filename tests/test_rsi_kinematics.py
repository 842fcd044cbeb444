"""The measured motion's head figures: gravity at rest, and agreement with the MuJoCo plant's
own head IMU along the same motion."""

from __future__ import annotations

import numpy as np

from app.plant.config import PlantConfig
from app.plant.core import Plant
from app.plant.rsi.kinematics import MeasuredMotion
from app.plant.trajectory import CosineTrajectory
from app.robot import load_robot

DT = 0.004
ROBOT = load_robot()


def test_at_rest_at_home_one_g_upright_no_rotation() -> None:
    motion = MeasuredMotion(ROBOT, ROBOT.q_home)
    state = motion.update(ROBOT.q_home, DT)
    np.testing.assert_allclose(state.f_H, -ROBOT.pin_model.gravity.linear, atol=1e-9)
    np.testing.assert_allclose(state.omega_H, 0.0, atol=1e-12)
    np.testing.assert_allclose(state.q_WH, [1.0, 0.0, 0.0, 0.0], atol=1e-9)


def test_the_kinematics_of_the_plants_motion_give_its_imu() -> None:
    amplitude = np.array([0.2, 0.2, 0.1, 0.1, 0.3, 0.2, 0.5])
    trajectory = CosineTrajectory(ROBOT.q_home, amplitude, np.full(7, 1.5))
    plant = Plant(ROBOT, PlantConfig(), DT)
    q, qd, qdd = trajectory.commands(500, DT)
    motion = MeasuredMotion(ROBOT, ROBOT.q_home)
    errors = []
    for k in range(500):
        out = plant.step(q[k], qd[k], qdd[k])
        state = motion.update(out.q, DT)
        if k > 50:
            errors.append((np.abs(state.f_H - out.f_H).max(),
                           np.abs(state.omega_H - out.omega_H).max()))  # fmt: skip
    f_err, w_err = np.max(errors, axis=0)
    # the plant's accelerometer reads the last substep, the differences span a tick; the motion
    # reaches ~8 m/s² of specific force change at the head (measured: 0.012 m/s², 0.0024 rad/s)
    assert f_err < 0.05, f_err
    assert w_err < 0.01, w_err
