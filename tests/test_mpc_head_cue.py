"""The head cue model of the MPC: against MuJoCo's head IMU, Jacobians by finite differences."""

import mujoco
import numpy as np
import pytest

from app.constants import G0
from app.mpc.head_cue import HeadCue
from app.robot import load_robot

ROBOT = load_robot()


def states(seed: int, count: int):
    rng = np.random.default_rng(seed)
    lo, hi = ROBOT.limits.q_min, ROBOT.limits.q_max
    for _ in range(count):
        q = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
        yield q, rng.uniform(-1, 1, 7) * ROBOT.limits.qd_max, rng.uniform(-1, 1, 7) * 2.0


def mujoco_imu(q, qd, qdd):
    model = ROBOT.mj_model
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(model, data)  # kinematics at the given acceleration
    mujoco.mj_rnePostConstraint(model, data)
    mujoco.mj_sensorAcc(model, data)
    accel, gyro = (model.sensor(name).adr[0] for name in ("head_accel", "head_gyro"))
    return np.concatenate([data.sensordata[accel : accel + 3], data.sensordata[gyro : gyro + 3]])


def assert_jacobian(jac, f, state, which, eps=1e-6):
    """`jac` is ∂f/∂state[which] by central differences of f(q, q̇, q̈)."""
    numeric = np.zeros(jac.shape)
    for j in range(7):
        plus = [s.copy() for s in state]
        minus = [s.copy() for s in state]
        plus[which][j] += eps
        minus[which][j] -= eps
        numeric[:, j] = (f(*plus) - f(*minus)) / (2 * eps)
    np.testing.assert_allclose(jac, numeric, atol=1e-6 * (1 + np.abs(numeric).max()))


def test_at_rest_upright_the_head_feels_one_g_up():
    y = HeadCue(ROBOT).value(ROBOT.q_home, np.zeros(7), np.zeros(7))
    np.testing.assert_allclose(y, [0, 0, G0, 0, 0, 0], atol=1e-9)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_value_is_the_head_imu_mujoco_reads(seed):
    cue = HeadCue(ROBOT)
    for q, qd, qdd in states(seed, 5):
        np.testing.assert_allclose(cue.value(q, qd, qdd), mujoco_imu(q, qd, qdd), atol=1e-8)


@pytest.mark.parametrize("seed", [4, 5])
def test_jacobians_match_finite_differences(seed):
    cue = HeadCue(ROBOT)
    for state in states(seed, 4):
        y = cue.linearize(*state)
        np.testing.assert_allclose(y, cue.value(*state), atol=1e-12)
        for which, jac in enumerate((cue.dy_dq.copy(), cue.dy_dqd.copy(), cue.dy_dqdd.copy())):
            assert_jacobian(jac, cue.value, state, which)


def test_mass_matrix_and_motor_torque_terms_are_the_planners():
    from app.planner.model_terms import ModelTerms

    cue, terms = HeadCue(ROBOT), ModelTerms(ROBOT)
    for q, qd, qdd in states(6, 3):
        cue.linearize(q, qd, qdd)
        terms.update(q, qd)
        np.testing.assert_allclose(cue.M, terms.M, atol=1e-9)
        np.testing.assert_allclose(cue.tau_aux, terms.tau_aux, atol=1e-6)


@pytest.mark.parametrize("seed", [7, 8])
def test_motor_torque_jacobians_match_finite_differences_of_the_motor_torque(seed):
    """∂τ/∂q, ∂τ/∂q̇ of `τ = M q̈ + τ_aux` (the counterbalance's stiffness in ∂τ_2/∂q_2), against
    app/robot.py `motor_torque`, the torque the plant's drives deliver."""
    cue, data = HeadCue(ROBOT), ROBOT.new_pin_data()
    for state in states(seed, 4):
        q, qd, qdd = state
        cue.linearize(q, qd, qdd)
        np.testing.assert_allclose(cue.M @ qdd + cue.tau_aux, ROBOT.motor_torque(data, *state),
                                   rtol=1e-10, atol=1e-8)  # fmt: skip
        for which, jac in ((0, cue.dtau_dq), (1, cue.dtau_dqd)):
            assert_jacobian(jac, lambda *s: ROBOT.motor_torque(data, *s), state, which)


def test_attitude_error_is_the_turn_to_the_reference_and_its_jacobian_is_exact():
    import pinocchio as pin

    from app.mpc.preview import rotation

    cue = HeadCue(ROBOT)
    turn = np.array([0.3, -0.2, 0.5])
    for q, _, _ in states(7, 4):
        R_ref = pin.exp3(turn) @ rotation(ROBOT.head_pose(q)[1])
        e, J = cue.attitude_error(q, R_ref)
        np.testing.assert_allclose(e, turn, atol=1e-9)
        numeric = np.zeros((3, 7))
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = 1e-6
            plus, minus = cue.attitude_error(q + dq, R_ref)[0], cue.attitude_error(q - dq, R_ref)[0]
            numeric[:, j] = (plus - minus) / 2e-6
        np.testing.assert_allclose(J, numeric, atol=1e-6)
