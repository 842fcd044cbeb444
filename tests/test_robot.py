"""Tests of app/robot.py: one MJCF, the same robot in MuJoCo and Pinocchio, limits, home pose."""

import itertools

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app.constants import G0
from app.robot import load_robot

STATIC_TORQUE_SHARE = 0.75  # static |tau| <= 75 % of the rating: 25 % left for motion
REL_TOL = 1e-6


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def rel_err(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-12)


def random_poses(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.limits.q_min, robot.limits.q_max, size=(n, 7))


def test_pinocchio_matches_mujoco_at_100_random_poses(robot):
    m = robot.mj_model
    d = mujoco.MjData(m)
    pd = robot.new_pin_data()
    M_mj = np.zeros((7, 7))
    jacp, jacr = np.zeros((3, 7)), np.zeros((3, 7))
    quat_mj = np.zeros(4)
    for q in random_poses(robot, 100):
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M_mj)
        M_pin = pin.crba(robot.pin_model, pd, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        assert rel_err(M_pin, M_mj) < REL_TOL, f"mass matrix at q={q}"

        g_pin = pin.computeGeneralizedGravity(robot.pin_model, pd, q)
        assert rel_err(g_pin, d.qfrc_bias) < REL_TOL, f"gravity at q={q}: {g_pin} vs {d.qfrc_bias}"

        p, quat = robot.head_pose(q)
        mujoco.mju_mat2Quat(quat_mj, d.site_xmat[robot.head_site_id])
        assert rel_err(p, d.site_xpos[robot.head_site_id]) < REL_TOL
        assert 1.0 - abs(quat @ quat_mj) < REL_TOL, f"head orientation {quat} vs {quat_mj}"

        mujoco.mj_jacSite(m, d, jacp, jacr, robot.head_site_id)
        pin.computeJointJacobians(robot.pin_model, pd, q)
        J_pin = pin.getFrameJacobian(
            robot.pin_model, pd, robot.head_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        assert rel_err(J_pin, np.vstack([jacp, jacr])) < REL_TOL, f"head Jacobian at q={q}"


def test_armature_is_in_pinocchio_mass_matrix(robot):
    np.testing.assert_allclose(robot.pin_model.armature, robot.mj_model.dof_armature)
    assert np.all(robot.pin_model.armature > 0.0)
    pd = robot.new_pin_data()
    q = robot.q_home
    qdd = np.linspace(-1.0, 1.0, 7)
    zero = np.zeros(7)
    M = pin.crba(robot.pin_model, pd, q)
    M = np.triu(M) + np.triu(M, 1).T
    inertial = pin.rnea(robot.pin_model, pd, q, zero, qdd) - pin.rnea(
        robot.pin_model, pd, q, zero, zero
    )
    np.testing.assert_allclose(inertial, M @ qdd, rtol=1e-9, atol=1e-6)


def test_home_pose_holds_the_cell_upright(robot):
    p, quat = robot.head_pose(robot.q_home)
    np.testing.assert_allclose(quat, [1.0, 0.0, 0.0, 0.0], atol=1e-12)
    assert p[2] > 1.5, f"head height at home {p[2]:.3f} m"

    m = robot.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.q_home
    zero = np.zeros(7)
    d.ctrl[:] = robot.motor_torque(robot.new_pin_data(), robot.q_home, zero, zero)
    d.qfrc_applied[:] = robot.counterbalance_torque(robot.q_home)  # the drives hold the pose
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.qacc, 0.0, atol=1e-9)
    np.testing.assert_allclose(d.sensor("head_pos").data, p, atol=1e-12)
    np.testing.assert_allclose(abs(d.sensor("head_quat").data @ quat), 1.0, atol=1e-12)
    # at rest the accelerometer reads f = a - g = (0, 0, +g) in H (docs/conventions.md)
    np.testing.assert_allclose(d.sensor("head_accel").data, [0.0, 0.0, G0], atol=1e-9)
    np.testing.assert_allclose(d.sensor("head_gyro").data, 0.0, atol=1e-12)


def test_a6_rolls_the_pilot_about_the_forward_axis_through_the_head(robot):
    m = robot.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = robot.q_home
    mujoco.mj_forward(m, d)
    a6 = m.joint("a6").id
    axis, anchor = d.xaxis[a6], d.xanchor[a6]
    np.testing.assert_allclose(abs(axis), [1.0, 0.0, 0.0], atol=1e-12)
    p_home, _ = robot.head_pose(robot.q_home)
    offset = p_home - anchor
    dist_to_axis = np.linalg.norm(offset - (offset @ axis) * axis)
    assert dist_to_axis < 0.01, f"head is {dist_to_axis:.3f} m off the A6 axis"

    inverted = robot.q_home.copy()
    inverted[6] += np.pi  # a roll into inverted flight (Fig. 8) with A6 alone
    assert robot.limits.q_min[6] <= inverted[6] <= robot.limits.q_max[6]
    p_inv, quat_inv = robot.head_pose(inverted)
    np.testing.assert_allclose(p_inv, p_home, atol=0.01)
    R = pin.Quaternion(quat_inv[0], *quat_inv[1:]).toRotationMatrix()
    np.testing.assert_allclose(R[:, 0], [1.0, 0.0, 0.0], atol=1e-12)  # still facing +x
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, -1.0], atol=1e-12)  # head down


def test_limits_are_consistent(robot):
    lim = robot.limits
    for name in ("q_min", "q_max", "qd_max", "qdd_max", "tau_max"):
        assert getattr(lim, name).shape == (7,), name
    assert np.all(lim.q_min < lim.q_max)
    assert np.all(lim.qd_max > 0.0) and np.all(lim.qdd_max > 0.0) and np.all(lim.tau_max > 0.0)
    assert np.all(lim.q_min < robot.q_home) and np.all(robot.q_home < lim.q_max)
    np.testing.assert_array_equal(robot.pin_model.lowerPositionLimit, lim.q_min)
    np.testing.assert_array_equal(robot.pin_model.upperPositionLimit, lim.q_max)
    np.testing.assert_array_equal(robot.pin_model.effortLimit, lim.tau_max)
    np.testing.assert_array_equal(robot.pin_model.velocityLimit, lim.qd_max)
    m = robot.mj_model
    np.testing.assert_array_equal(
        m.actuator_ctrlrange, np.column_stack([-lim.tau_max, lim.tau_max])
    )
    np.testing.assert_array_equal(m.actuator_forcerange, m.actuator_ctrlrange)
    assert np.all(m.actuator_ctrllimited == 1) and np.all(m.actuator_forcelimited == 1)
    assert robot.joint_names == ("linear_axis", "a1", "a2", "a3", "a4", "a5", "a6")
    assert tuple(m.actuator(i).name for i in range(m.nu)) == robot.joint_names
    assert np.all(m.dof_damping == 0.0) and np.all(m.dof_frictionloss == 0.0)


def test_payload_within_rating(robot):
    m = robot.mj_model
    payload = sum(m.body(name).mass[0] for name in ("cell_structure", "seat", "pilot"))
    assert m.body("pilot").mass[0] == 100.0
    assert payload <= 500.0, f"payload {payload} kg exceeds the 500 kg rating"


def static_grid(robot, points=9):
    """Poses over the range of A2..A6; q[0] and A1 (vertical) do not change gravity torques."""
    axes = [np.linspace(robot.limits.q_min[i], robot.limits.q_max[i], points) for i in range(2, 7)]
    return np.array([np.r_[0.0, 0.0, c] for c in itertools.product(*axes)])


def test_drives_hold_the_payload_statically_on_a_grid_over_the_range(robot):
    pd = robot.new_pin_data()
    zero = np.zeros(7)
    worst = np.zeros(7)
    for q in static_grid(robot):
        tau = robot.motor_torque(pd, q, zero, zero)
        worst = np.maximum(worst, np.abs(tau) / robot.limits.tau_max)
    assert np.all(worst <= STATIC_TORQUE_SHARE), f"static torque share {worst}"


def test_without_counterbalance_a2_exceeds_its_rating_somewhere(robot):
    pd = robot.new_pin_data()
    share = max(
        abs(pin.computeGeneralizedGravity(robot.pin_model, pd, q)[2]) / robot.limits.tau_max[2]
        for q in static_grid(robot, points=5)
    )
    assert share > 1.0, f"A2 static share without counterbalance {share:.2f}: remove the balancer?"


def test_gravity_torque_does_not_depend_on_linear_axis_or_a1(robot):
    pd = robot.new_pin_data()
    for q in random_poses(robot, 10, seed=1):
        moved = q.copy()
        moved[:2] = 0.0
        g, g_moved = (
            pin.computeGeneralizedGravity(robot.pin_model, pd, x).copy() for x in (q, moved)
        )
        np.testing.assert_allclose(g, g_moved, atol=1e-6)


def test_counterbalance_acts_on_a2_only_and_lifts_the_arm(robot):
    q = robot.q_home.copy()
    q[2] = 0.0  # upper arm horizontal
    tau = robot.counterbalance_torque(q)
    assert np.all(np.delete(tau, 2) == 0.0)
    assert tau[2] == pytest.approx(-robot.counterbalance.torque_horizontal)
    pd = robot.new_pin_data()
    assert tau[2] * pin.computeGeneralizedGravity(robot.pin_model, pd, q)[2] > 0.0
    q[2] = -np.pi / 2  # upper arm vertical
    assert robot.counterbalance_torque(q)[2] == pytest.approx(0.0, abs=1e-9)
    out = np.full(7, np.nan)
    assert robot.counterbalance_torque(q, out=out) is out
    np.testing.assert_allclose(out, 0.0, atol=1e-9)


def test_motor_torque_drives_mujoco_to_the_commanded_acceleration(robot):
    """Plant convention: ctrl = motor_torque, qfrc_applied = counterbalance, gives q̈."""
    m = robot.mj_model
    d = mujoco.MjData(m)
    pd = robot.new_pin_data()
    rng = np.random.default_rng(2)
    lim = robot.limits
    for _ in range(10):
        q = robot.q_home + rng.uniform(-0.3, 0.3, 7)
        qd = rng.uniform(-0.5, 0.5, 7) * lim.qd_max
        qdd = rng.uniform(-0.5, 0.5, 7) * lim.qdd_max
        tau = robot.motor_torque(pd, q, qd, qdd)
        assert np.all(np.abs(tau) < lim.tau_max), "test pose must stay inside the ratings"
        d.qpos[:], d.qvel[:], d.ctrl[:] = q, qd, tau
        d.qfrc_applied[:] = robot.counterbalance_torque(q)
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(d.qacc, qdd, atol=1e-8)
