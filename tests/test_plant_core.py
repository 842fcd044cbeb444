"""Plant core: tracks a smooth command within the torque limits, keeps a planner's stream at the
speed and acceleration limits within them, holds, refuses bad input.

Tracking is measured against the command delayed by half a tick, q − ΔT·q̇/2: where the plant's
reference is at the tick's end (eq. 11, `app/plant/reference.py`).
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from app.messages import PlantStatus
from app.plant.config import PlantConfig
from app.plant.core import Plant
from app.plant.trajectory import CosineTrajectory, planner_commands, trapezoid_speeds
from app.robot import Robot, load_robot

DT = 0.004
OMEGA = np.array([1.2, 1.0, 0.9, 0.8, 1.5, 1.4, 1.6])


@pytest.fixture(scope="module")
def robot() -> Robot:
    return load_robot()


def trajectory(robot: Robot, share: float) -> CosineTrajectory:
    """Raised cosines reaching `share` of every acceleration limit, inside every other limit."""
    limits = robot.limits
    sign = np.where(robot.q_home + 0.5 * (limits.q_max - limits.q_min) < limits.q_max, 1.0, -1.0)
    traj = CosineTrajectory(robot.q_home, sign * share * limits.qdd_max / OMEGA**2, OMEGA)
    span = robot.q_home + 2 * traj.amplitude
    assert np.all((limits.q_min < span) & (span < limits.q_max)), "test trajectory leaves q range"
    assert np.all(traj.peak_speed < limits.qd_max), "test trajectory is too fast"
    return traj


def test_tracks_a_smooth_trajectory_within_the_torque_limits(robot: Robot) -> None:
    traj = trajectory(robot, 0.3)
    plant = Plant(robot, PlantConfig(), DT)
    errors, torques = [], []
    for q, qd, qdd in zip(*traj.commands(750, DT), strict=True):
        out = plant.step(q, qd, qdd)
        errors.append(out.q - (q - 0.5 * DT * qd))
        torques.append(out.tau)
    assert plant.refused_commands == 0
    rms = np.sqrt(np.mean(np.square(errors), axis=0))
    print(
        f"tracking RMS: linear axis {rms[0]:.2e} m, A1–A6 {np.array2string(rms[1:], precision=2)}"
    )
    assert rms[0] < 1e-3, f"linear axis tracking {rms[0]:.2e} m RMS, expected < 1 mm"
    assert np.all(rms[1:] < 1e-3), f"A1–A6 tracking {rms[1:]} rad RMS, expected < 1 mrad"
    peak = np.max(np.abs(torques), axis=0)
    assert np.all(peak <= robot.limits.tau_max), f"torque {peak} above {robot.limits.tau_max}"
    assert np.all(peak > 0.05 * robot.limits.tau_max), f"the motion hardly loads the motors: {peak}"


def test_a_planner_stream_at_the_limits_is_measured_within_them(robot: Robot) -> None:
    """Commands per eq. 11 that run every joint at its acceleration limit, and every joint with
    the room for it at its speed limit (A2 and A3 cannot reach it within their range).

    The joints move one after the other: all of them at their acceleration limits at once would
    need more than τ_max on A3 and A6, a command the planner never sends (eqs. 12–13)."""
    limits = robot.limits
    cruise = 50  # ticks at the peak speed
    up = limits.q_max - robot.q_home >= robot.q_home - limits.q_min
    room = 0.95 * np.where(up, limits.q_max - robot.q_home, robot.q_home - limits.q_min)
    # excursion p²/q̈_max + p·T_cruise (+ one tick at p of rounding) ≤ room
    t = (cruise + 1) * DT
    feasible = 0.5 * limits.qdd_max * (np.sqrt(t**2 + 4 * room / limits.qdd_max) - t)
    peak = np.minimum(limits.qd_max, feasible)
    assert np.sum(peak == limits.qd_max) == 5, f"peaks {peak / limits.qd_max} of q̇_max"
    signed = np.where(up, peak, -peak)
    speeds = np.concatenate(
        [
            trapezoid_speeds(np.where(np.arange(7) == i, signed, 0.0), limits.qdd_max, DT, cruise)
            for i in range(7)
        ]
    )
    q, qd, qdd = planner_commands(robot.q_home, speeds, DT)
    assert np.all((limits.q_min < q) & (q < limits.q_max)), "test stream leaves the q range"
    plant = Plant(robot, PlantConfig(), DT)
    measured, torques = [np.zeros(7)], []
    for k in range(len(q)):
        out = plant.step(q[k], qd[k], qdd[k])
        measured.append(out.qd)
        torques.append(out.tau)
    assert plant.refused_commands == 0
    speed = np.max(np.abs(measured), axis=0) / limits.qd_max
    acceleration = np.max(np.abs(np.diff(measured, axis=0)), axis=0) / DT / limits.qdd_max
    torque = np.max(np.abs(torques), axis=0) / limits.tau_max
    print(
        f"planner stream at the limits, {len(q)} ticks: max |q̇|/q̇_max "
        f"{np.array2string(speed, precision=6)}, max |Δq̇/ΔT|/q̈_max "
        f"{np.array2string(acceleration, precision=4)}, max |τ|/τ_max "
        f"{np.array2string(torque, precision=2)}"
    )
    assert np.all(speed <= 1 + 1e-3), f"measured speed {speed} of q̇_max"
    assert np.all(acceleration <= 1 + 0.05), f"measured acceleration {acceleration} of q̈_max"
    assert np.all(acceleration > 0.95), f"the stream does not reach q̈_max: {acceleration}"


def test_without_commands_it_holds_the_start_position(robot: Robot) -> None:
    q0 = robot.q_home + np.array([0.5, 0.2, -0.1, 0.1, 0.3, 0.2, -0.4])
    plant = Plant(robot, PlantConfig(), DT, q0)
    for _ in range(250):
        out = plant.step()
    np.testing.assert_allclose(out.q, q0, atol=1e-9)
    np.testing.assert_allclose(out.qd, 0.0, atol=1e-9)


def test_when_commands_stop_it_brakes_within_the_limits_and_holds(robot: Robot) -> None:
    traj = trajectory(robot, 0.3)
    plant = Plant(robot, PlantConfig(), DT)
    for command in zip(*traj.commands(150, DT), strict=True):  # 0.6 s: every joint is moving
        out = plant.step(*command)
    assert np.all(np.abs(out.qd) > 0.01), f"not moving at the stop: {out.qd}"
    speeds, positions = [], []
    for _ in range(250):
        out = plant.step()
        assert np.all(np.abs(out.tau) <= robot.limits.tau_max)
        speeds.append(out.qd)
        positions.append(out.q)
    accelerations = np.diff(speeds, axis=0) / DT
    assert np.all(np.abs(accelerations) <= 1.05 * robot.limits.qdd_max), "brakes beyond q̈_max"
    np.testing.assert_allclose(speeds[-1], 0.0, atol=1e-6)
    np.testing.assert_allclose(positions[-1], positions[-50], atol=1e-7)  # holds still


@pytest.mark.parametrize(
    "change",
    [
        lambda q, qd, qdd, lim: q.__setitem__(1, lim.q_max[1] + 0.01),
        lambda q, qd, qdd, lim: qd.__setitem__(2, 1.1 * lim.qd_max[2]),
        lambda q, qd, qdd, lim: qdd.__setitem__(3, -1.1 * lim.qdd_max[3]),
        lambda q, qd, qdd, lim: q.__setitem__(0, q[0] + 0.1),  # a 0.1 m jump within one tick
        lambda q, qd, qdd, lim: qd.__setitem__(4, np.nan),
    ],
    ids=["position", "speed", "acceleration", "jump", "nan"],
)
def test_a_bad_command_is_refused_counted_and_held(robot: Robot, change) -> None:
    plant = Plant(robot, PlantConfig(), DT)
    q, qd, qdd = robot.q_home.copy(), np.zeros(7), np.zeros(7)
    change(q, qd, qdd, robot.limits)
    for _ in range(10):
        out = plant.step(q, qd, qdd)
    assert plant.refused_commands == 10
    np.testing.assert_allclose(out.q, robot.q_home, atol=1e-9)
    plant.step(robot.q_home, np.zeros(7), np.zeros(7))
    assert plant.refused_commands == 10, "a good command after bad ones must be accepted"


def test_construction_checks_its_arguments(robot: Robot) -> None:
    with pytest.raises(ValueError, match="whole number"):
        Plant(robot, PlantConfig(), 0.0045)
    q0 = robot.q_home.copy()
    q0[2] = robot.limits.q_max[2] + 0.1
    with pytest.raises(ValueError, match="outside"):
        Plant(robot, PlantConfig(), DT, q0)


def test_start_at_puts_the_robot_at_rest_there(robot: Robot) -> None:
    plant = Plant(robot, PlantConfig(), DT)
    q0 = robot.q_home + np.array([0.1, 0.05, -0.1, 0.1, 0.2, -0.1, 0.3])
    plant.start_at(q0)
    out = plant.step(q0, np.zeros(7), np.zeros(7))
    assert plant.refused_commands == 0
    np.testing.assert_allclose(out.q, q0, atol=1e-9)
    assert np.abs(out.qd).max() < 1e-6
    np.testing.assert_allclose(robot.head_pose(q0)[0], out.p_WH, atol=1e-6)
    with pytest.raises(ValueError, match="outside"):
        plant.start_at(robot.limits.q_max + 0.1)


def test_a_hold_counts_up_brakes_rests_and_ends_only_on_an_accepted_command(robot: Robot) -> None:
    traj = trajectory(robot, 0.3)
    plant = Plant(robot, PlantConfig(), DT)
    for command in zip(*traj.commands(150, DT), strict=True):
        plant.step(*command)
    assert (plant.status, plant.hold_epoch) == (PlantStatus.FOLLOWING, 0)
    plant.step()  # no command: a hold begins
    assert (plant.status, plant.hold_epoch, plant.hold_reason) == (
        PlantStatus.BRAKING, 1, "command_timeout")  # fmt: skip
    for _ in range(250):
        plant.step()
    assert (plant.status, plant.hold_epoch) == (PlantStatus.HOLDING, 1), "one hold, at rest"
    q_track = plant.q_track.copy()
    plant.step(q_track, np.zeros(7), np.zeros(7))  # from rest where it holds: followed
    assert (plant.status, plant.hold_epoch, plant.refused_commands) == (
        PlantStatus.FOLLOWING, 1, 0)  # fmt: skip
    jump = q_track + np.array([0.1, 0, 0, 0, 0, 0, 0])
    plant.step(jump, np.zeros(7), np.zeros(7))
    assert (plant.status, plant.hold_epoch, plant.hold_reason) == (
        PlantStatus.HOLDING, 2, "refused_command")  # fmt: skip
    plant.step(jump, np.zeros(7), np.zeros(7))  # refused again within the same hold
    assert (plant.hold_epoch, plant.refused_commands) == (2, 2)


def test_a_saturated_motor_shows_in_the_demand_not_in_the_applied_torque(robot: Robot) -> None:
    """With motors of 40 % of the torque limits the arm cannot hold itself at home: the demand
    exceeds the (weak) limit on the joints gravity loads, the applied torque never does."""
    weak_tau = 0.4 * robot.limits.tau_max
    model = copy.deepcopy(robot.mj_model)
    model.actuator_ctrlrange[:] = np.column_stack([-weak_tau, weak_tau])
    model.actuator_forcerange[:] = model.actuator_ctrlrange
    weak = dataclasses.replace(
        robot, mj_model=model, limits=dataclasses.replace(robot.limits, tau_max=weak_tau)
    )
    plant = Plant(weak, PlantConfig(), DT)
    demand, applied = [], []
    for _ in range(50):
        out = plant.step(robot.q_home, np.zeros(7), np.zeros(7))
        demand.append(out.tau_demand)
        applied.append(np.abs(out.tau))
    assert np.all(np.max(applied, axis=0) <= weak_tau * (1 + 1e-12))
    saturated = np.max(demand, axis=0) > weak_tau
    assert saturated.any(), np.max(demand, axis=0) / weak_tau
    at_limit = np.isclose(np.max(applied, axis=0), weak_tau, rtol=1e-9)
    assert np.any(at_limit & saturated), "a saturated motor delivers its limit"
