"""ModelTerms: Jacobian against finite differences, M and τ_aux against the robot's dynamics."""

import numpy as np
import pinocchio as pin

from app.planner.model_terms import ModelTerms
from app.robot import load_robot

ROBOT = load_robot()
Q = ROBOT.q_home + np.array([0.3, 0.2, -0.1, 0.2, 0.4, -0.3, 0.5])
QD = np.array([0.5, -0.3, 0.2, 0.1, -0.4, 0.6, 0.2])


def test_head_jacobian_matches_finite_differences():
    terms = ModelTerms(ROBOT)
    terms.update(Q, QD)
    p0, R0 = terms.p_WH.copy(), terms.R_WH.copy()
    h = 1e-7
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = h
        terms.update(Q + dq, QD)
        np.testing.assert_allclose((terms.p_WH - p0) / h, terms_J(Q)[:3, j], atol=1e-5)
        np.testing.assert_allclose(pin.log3(terms.R_WH @ R0.T) / h, terms_J(Q)[3:, j], atol=1e-5)


def terms_J(q):
    terms = ModelTerms(ROBOT)
    terms.update(q, QD)
    return terms.J


def test_mass_matrix_and_aux_give_the_motor_torque():
    terms = ModelTerms(ROBOT)
    terms.update(Q, QD)
    qdd = np.array([0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1])
    expected = ROBOT.motor_torque(ROBOT.new_pin_data(), Q, QD, qdd)
    np.testing.assert_allclose(terms.M @ qdd + terms.tau_aux, expected, rtol=1e-10, atol=1e-8)
    np.testing.assert_array_equal(terms.M, terms.M.T)


def test_head_pose_matches_the_robot():
    terms = ModelTerms(ROBOT)
    terms.update(Q, QD)
    p, quat = ROBOT.head_pose(Q)
    np.testing.assert_allclose(terms.p_WH, p, atol=1e-12)
    w, x, y, z = quat
    np.testing.assert_allclose(terms.R_WH, pin.Quaternion(w, x, y, z).matrix(), atol=1e-12)
