"""The fallback of a failed tick: the step of least torque excess inside the box (fallback.py).

The state of the counterexample in docs/planner.md#limits-what-is-proved-and-what-is-tested (the
aggressive stick flight with the MPC's false-cue prior weighed up: `τ_aux` of A3 alone 1.34 τ_max
at nearly full speed), where no step inside the limits meets the torque rows.
"""

import numpy as np
import pytest
from scipy.optimize import linprog

from app.messages import PlannerStatus
from app.planner.config import PlannerConfig
from app.planner.core import STOP_FLOOR, Planner
from app.robot import load_robot

DT = 0.004
ROBOT = load_robot()
LIM = ROBOT.limits
OVERLOADED_Q = np.array([-1.453, -0.131, -0.909, 1.267, -1.471, -0.197, 0.886])
OVERLOADED_QD = np.array([1.076, -1.033, 0.094, 0.357, 1.563, -1.703, 2.824])
"""Joint positions (m | rad) and speeds (m/s | rad/s) at 44.368 s of that flight."""


def _planner_at(q: np.ndarray, qd: np.ndarray) -> Planner:
    planner = Planner(ROBOT, PlannerConfig(), DT, q0=q)
    planner.state.dq[:] = qd * DT
    planner._prepare()
    return planner


def _excess(planner: Planner, steps: np.ndarray) -> np.ndarray:
    """Each step's torque beyond the QP's bound per joint, in shares of τ_max, (k, 7)."""
    g = steps @ planner.G.T
    return np.maximum(np.maximum(g - planner.h_u, planner.h_l - g), 0.0)


def _least_worst_excess(planner: Planner) -> tuple[float, np.ndarray]:
    """The least worst joint's excess any step in the box can have, and that step (an LP)."""
    n, G = planner.n, planner.G
    rows = np.block([[G, -np.ones((n, 1))], [-G, -np.ones((n, 1))]])
    bounds = [*zip(planner.lower, planner.upper, strict=True), (0.0, None)]
    lp = linprog(np.r_[np.zeros(n), 1.0], A_ub=rows, b_ub=np.r_[planner.h_u, -planner.h_l],
                 bounds=bounds)  # fmt: skip
    assert lp.success
    return lp.fun, lp.x[:n]


def test_where_no_step_meets_the_torque_rows_the_fallback_asks_the_least_excess():
    planner = _planner_at(OVERLOADED_Q, OVERLOADED_QD)
    worst, minimax = _least_worst_excess(planner)
    assert worst > 1e-3, "the state must ask more than the drives have"
    braking = planner._braking_step()
    step = planner._fallback_step()
    assert np.all(step >= planner.lower - 1e-15) and np.all(step <= planner.upper + 1e-15)
    # no step in the box has a smaller sum of squared excesses: the braking step, the LP's
    # minimax step, the box's corners and points drawn in it
    rng = np.random.default_rng(7)
    others = np.vstack([braking, minimax, planner.lower, planner.upper,
                        rng.uniform(planner.lower, planner.upper, (5000, planner.n))])  # fmt: skip
    ours = float((_excess(planner, step[None]) ** 2).sum())
    assert ours <= (_excess(planner, others) ** 2).sum(axis=1).min() + 1e-9
    # and its worst joint is far under the braking step's (1.45 τ_max on A3 there)
    tau = planner.torque.predicted_torque(planner.state, step) / LIM.tau_max
    tau_braking = planner.torque.predicted_torque(planner.state, braking) / LIM.tau_max
    assert np.abs(tau_braking).max() > 1.4
    assert np.abs(tau).max() < 1.01, (tau, worst)


def test_a_failed_tick_there_commands_the_fallback_inside_every_box_limit():
    planner = _planner_at(OVERLOADED_Q, OVERLOADED_QD)
    q_last = planner.state.q.copy()
    out = planner.follow(q_last - planner.state.dq, q_last, q_last + planner.state.dq)
    assert planner.infeasible_steps == 1 and out.status == PlannerStatus.BRAKING
    assert np.all(np.abs(out.qd) <= LIM.qd_max) and np.all(np.abs(out.qdd) <= LIM.qdd_max)
    assert np.all(out.q >= LIM.q_min) and np.all(out.q <= LIM.q_max)
    np.testing.assert_allclose(out.tau, ROBOT.motor_torque(ROBOT.pin_model.createData(), q_last,
                               OVERLOADED_QD, out.qdd), rtol=1e-9, atol=1e-6)  # fmt: skip
    assert np.all(np.abs(out.tau) <= 1.01 * LIM.tau_max), out.tau / LIM.tau_max


@pytest.mark.parametrize("speed_share", [0.0, 0.3, 0.9])
def test_where_the_braking_step_meets_the_torque_rows_the_fallback_is_the_braking_step(
    speed_share: float,
):
    q = 0.5 * (LIM.q_min + LIM.q_max) + 0.1 * (LIM.q_max - LIM.q_min)
    rng = np.random.default_rng(3)
    planner = _planner_at(q, speed_share * LIM.qd_max * rng.choice([-1.0, 1.0], len(q)))
    braking = planner._braking_step()
    assert _excess(planner, braking[None]).max() == 0.0
    np.testing.assert_allclose(planner._fallback_step(), braking, rtol=0, atol=1e-12)


def test_a_safe_stop_whose_braking_fails_there_slows_every_joint_with_the_least_excess():
    planner = _planner_at(OVERLOADED_Q, OVERLOADED_QD)
    braking = planner._braking_step()
    tau_braking = planner.torque.predicted_torque(planner.state, braking) / LIM.tau_max
    d = planner.state.dq.copy()
    out = planner.safe_stop_step()
    assert planner.infeasible_steps == 1 and out.status == PlannerStatus.SAFE_STOP
    step = out.qd * DT
    slowed = np.abs(d) - np.abs(step)
    assert np.all(step * d >= 0.0), "no joint reverses"
    assert np.all(slowed >= STOP_FLOOR * planner.qdd_brake * DT**2 * (1 - 1e-9)), slowed
    # slowing every joint asks more than the drives have here too, but less than the braking step
    # (1.24 against 1.44 τ_max on A3)
    assert np.abs(out.tau / LIM.tau_max).max() < np.abs(tau_braking).max() - 0.1
    # and the stop ends, inside every box limit, within ten times its braking time
    ticks = int(np.ceil(np.max(np.abs(OVERLOADED_QD) / (STOP_FLOOR * planner.qdd_brake)) / DT))
    for _ in range(ticks):
        out = planner.safe_stop_step()
        assert np.all(np.abs(out.qd) <= LIM.qd_max) and np.all(np.abs(out.qdd) <= LIM.qdd_max)
        assert np.all(out.q >= LIM.q_min) and np.all(out.q <= LIM.q_max)
    assert np.all(out.qd == 0.0), out.qd
