"""QpSolver: PIQP against quadprog, stacking, failure reported."""

import numpy as np
import quadprog

from app.planner.criteria import NullspaceDamping, Regularization
from app.planner.solve import QpSolver, stack_criteria


def problem(seed):
    rng = np.random.default_rng(seed)
    A, b = rng.standard_normal((9, 7)), rng.standard_normal(9)
    G = rng.standard_normal((7, 7))
    return A, b, G, -np.ones(7), np.ones(7), -0.3 * np.ones(7), 0.3 * np.ones(7)


def test_matches_quadprog_on_constrained_problems():
    solver = QpSolver(np.full(7, 0.5), 7, max_iter=50, eps_abs=1e-10, active_tol=1e-7)
    for seed in range(20):
        A, b, G, h_l, h_u, lower, upper = problem(seed)
        assert solver.solve(A, b, G, h_l, h_u, lower, upper)
        C = np.hstack([G.T, -G.T, np.eye(7), -np.eye(7)])
        d = np.concatenate([h_l, -h_u, lower, -upper])
        expected = quadprog.solve_qp(A.T @ A, A.T @ b, C, d, 0)[0]
        np.testing.assert_allclose(solver.step, expected, atol=1e-6)
        assert np.all(solver.step >= lower) and np.all(solver.step <= upper)


def test_infeasible_problem_is_a_failure():
    solver = QpSolver(np.ones(7), 7, max_iter=30, eps_abs=1e-9, active_tol=1e-7)
    A, b, G, h_l, h_u, lower, upper = problem(0)
    G = np.eye(7)
    h_l = np.full(7, 2.0)  # G Δq ≥ 2 but |Δq| ≤ 0.3
    assert not solver.solve(A, b, G, h_l, h_u + 5.0, lower, upper)


def test_stack_criteria_fills_rows_in_order():
    A, b = np.ones((8, 7)), np.ones(8)
    stack_criteria([NullspaceDamping(0.5), Regularization(2.0)], None, A, b)
    np.testing.assert_array_equal(A[0], [0.5, 0, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(A[1:], 2.0 * np.eye(7))
    assert not b.any()
