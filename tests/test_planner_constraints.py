"""Constraints: each returns the rows the paper gives (eqs. 12–26)."""

import numpy as np

from app.planner.constraints import (
    AccelerationLimit,
    HardwareStopLimit,
    PositionLimit,
    SpeedLimit,
    TorqueLimit,
)
from app.planner.model_terms import ModelTerms
from app.planner.state import TickState
from app.robot import load_robot

ROBOT = load_robot()
LIM = ROBOT.limits
DT = 0.004


def state(q=None, qd=None):
    q = ROBOT.q_home.copy() if q is None else q
    qd = np.zeros(7) if qd is None else qd
    terms = ModelTerms(ROBOT)
    terms.update(q, qd)
    return TickState(dt=DT, q=q, dq=qd * DT, terms=terms)


def bounds(limit, s):
    lower, upper = np.zeros(7), np.zeros(7)
    limit.compute_bounds(s, lower, upper)
    return lower, upper


def test_speed_and_acceleration_bounds():
    s = state(qd=0.5 * LIM.qd_max)
    lower, upper = bounds(SpeedLimit(LIM.qd_max), s)
    np.testing.assert_allclose(upper / DT, LIM.qd_max)
    np.testing.assert_allclose(lower / DT, -LIM.qd_max)
    lower, upper = bounds(AccelerationLimit(LIM.qdd_max), s)
    np.testing.assert_allclose((upper - s.dq) / DT**2, LIM.qdd_max)
    np.testing.assert_allclose((lower - s.dq) / DT**2, -LIM.qdd_max)


def test_position_bounds_reach_the_range():
    s = state()
    lower, upper = bounds(PositionLimit(LIM.q_min, LIM.q_max), s)
    np.testing.assert_allclose(s.q + lower, LIM.q_min)
    np.testing.assert_allclose(s.q + upper, LIM.q_max)


def test_torque_rows_are_the_motor_torque_scaled():
    qd = 0.3 * LIM.qd_max
    s = state(qd=qd)
    limit = TorqueLimit(LIM.tau_max, margin=0.01)
    G, h_l, h_u = np.zeros((7, 7)), np.zeros(7), np.zeros(7)
    limit.compute_rows(s, G, h_l, h_u)
    step = s.dq + np.array([1, -1, 1, -1, 1, -1, 1]) * 1e-6
    tau = limit.predicted_torque(s, step)
    qdd = (step - s.dq) / DT**2
    np.testing.assert_allclose(tau, ROBOT.motor_torque(ROBOT.new_pin_data(), s.q, qd, qdd))
    g = G @ step  # eqs. 12–13: in range exactly when |τ| ≤ 0.99 τ_max
    np.testing.assert_allclose(g - h_l, (tau + 0.99 * LIM.tau_max) / LIM.tau_max, atol=1e-9)
    np.testing.assert_allclose(h_u - g, (0.99 * LIM.tau_max - tau) / LIM.tau_max, atol=1e-9)


def stop_limit(share=0.5):
    return HardwareStopLimit(LIM.q_min, LIM.q_max, LIM.qd_max, LIM.qdd_max, share * LIM.qdd_max)


def test_stop_inactive_far_from_the_stops():
    lower, upper = bounds(stop_limit(), state(qd=0.05 * LIM.qd_max))
    assert np.all(np.isinf(upper)) and np.all(np.isinf(lower))


def test_stop_brakes_at_constant_deceleration_and_never_reaches_the_stop():
    """Joint 0 at full speed toward q_max, every step the largest the bounds allow."""
    limit = stop_limit()
    q = ROBOT.q_home.copy()
    dq = np.zeros(7)
    dq[0] = LIM.qd_max[0] * DT
    positions, braked = [], []
    for _ in range(3000):
        s = state(q=q.copy(), qd=dq / DT)
        lower, upper = bounds(limit, s)
        speed_l, speed_u = bounds(SpeedLimit(LIM.qd_max), s)
        acc_l, acc_u = bounds(AccelerationLimit(LIM.qdd_max), s)
        step = np.minimum.reduce([upper, speed_u, acc_u])
        step[1:] = 0.0
        if limit.braking[0]:
            braked.append((dq[0] - step[0]) / DT**2)
        q, dq = q + step, step
        positions.append(q[0])
    assert max(positions) < LIM.q_max[0], f"{max(positions)} ≥ stop {LIM.q_max[0]}"
    assert dq[0] == 0.0
    a = 0.5 * LIM.qdd_max[0]
    assert len(braked) > 10 and np.allclose(braked[:10], a), "not constant deceleration"


def test_stop_lets_a_joint_at_rest_leave_its_stop():
    q = ROBOT.q_home.copy()
    q[0] = LIM.q_max[0]
    lower, upper = bounds(stop_limit(), state(q=q))
    assert upper[0] == 0.0 and np.isinf(lower[0])
