"""The motor torque rows (app/mpc/terms/torque.py)."""

import numpy as np
import pytest
from mpc_terms import dense, horizon, parts, update
from runs import REPO

from app.chain import MpcChain
from app.flight.core import make_cue_source
from app.mpc.terms.torque import TorqueLimit
from app.report.metrics import PLANNER_TORQUE_TOLERANCE
from app.robot import load_robot
from app.scenario import load


def test_the_rows_bound_the_linearised_torque_in_units_of_the_limit():
    rng = np.random.default_rng(15)
    hz = horizon(rng)
    up = update(rng, hz)
    tau_max = rng.uniform(50.0, 500.0, hz.n)
    d = dense(hz, [TorqueLimit(hz, tau_max)], up)
    x = rng.normal(size=hz.N * hz.stage) * 20.0
    a, q_next, v_next = parts(hz, x)[:3]
    q = np.vstack([up.q0, q_next[:-1]])  # each step's start node: q_0 given, v_0 = w_0 + a_0 ΔT/2
    v = np.vstack([up.w0 + hz.v0_per_a0 * a[0], v_next[:-1]])
    lin = up.lin  # τ_k ≈ T^q q_k + T^v v_k + T^a a_k + t_k
    tau = np.einsum("kij,kj->ki", lin.Tq, q) + np.einsum("kij,kj->ki", lin.Tv, v)
    tau += np.einsum("kij,kj->ki", lin.Ta, a) + lin.t
    row = d.inequality @ x
    np.testing.assert_allclose(row - d.lower, ((tau + tau_max) / tau_max).ravel(), atol=1e-12)
    np.testing.assert_allclose(d.upper - row, ((tau_max - tau) / tau_max).ravel(), atol=1e-12)


def test_a_limit_not_above_zero_is_refused():
    hz = horizon(np.random.default_rng(16))
    with pytest.raises(ValueError, match="need τ_max > 0"):
        TorqueLimit(hz, np.zeros(hz.n))


@pytest.mark.slow
def test_a_plan_that_keeps_joints_fast_leaves_the_per_tick_planner_a_step_within_the_torque():
    """The counterexample of docs/planner.md#limits-what-is-proved-and-what-is-tested: the
    aggressive stick flight with the false-cue prior weighed up 6.7 times. With the torque rows in
    q̈ alone the MPC kept A4–A6 at their speed limits until A3's Coriolis and centrifugal torque
    alone passed τ_max: 24 ticks without a step inside the torque rows, the command up to 1.07
    τ_max. With their q and q̇ parts: none, the command within the margin's 0.98 τ_max."""
    robot = load_robot()
    scenario = load(REPO / "scenarios" / "free_flight.toml",
                    ["pilot.input=file:scenarios/sticks/aggressive.csv",
                     "planner.mpc.false_cue_weight=200"])  # fmt: skip
    chain, source, dt = MpcChain(scenario, robot), make_cue_source(scenario), scenario.sample_time_s
    peak = np.zeros(robot.limits.tau_max.size)
    for tick in range(1, scenario.steps + 1):
        command = chain.step(source.step(), source.said(tick, tick * dt)).command
        peak = np.maximum(peak, np.abs(command.tau) / robot.limits.tau_max)
    assert chain.planner.infeasible_steps == 0
    assert peak.max() <= 1.0 + PLANNER_TORQUE_TOLERANCE, peak
