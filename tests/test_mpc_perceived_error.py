"""The perception state space of the MPC: the vestibular model of the metrics, on the error."""

import numpy as np
import pytest

from app.mpc.perceived_error import PerceivedError
from app.report.perception import VestibularModel

DT = 0.004


def run(pe, e, step):
    a_d, b_d = pe.discrete(step)
    xi = pe.steady_state(e[0])
    out = np.zeros_like(e)
    for k in range(len(e)):
        xi = a_d @ xi + b_d @ e[k]
        out[k] = pe.C @ xi
    return out


def test_it_perceives_an_error_as_the_metrics_model_does():
    rng = np.random.default_rng(0)
    e = np.cumsum(rng.normal(0.0, 0.05, (4000, 6)), axis=0)  # 16 s of a random walk per channel
    pe = PerceivedError()
    ours = run(pe, e, DT)
    theirs = VestibularModel(DT).perceive(e[:, :3], e[:, 3:])
    scale = np.abs(theirs).max(axis=0)
    # zero-order hold here, Tustin there: they differ by a fraction of a tick's change
    np.testing.assert_array_less(np.abs(ours - theirs).max(axis=0), 0.02 * scale)


def test_the_perceived_error_of_a_difference_is_the_difference_of_perceptions():
    rng = np.random.default_rng(1)
    y, r = rng.normal(0.0, 1.0, (2, 500, 6))
    model = VestibularModel(DT)
    diff = model.perceive((y - r)[:, :3], (y - r)[:, 3:])
    apart = model.perceive(y[:, :3], y[:, 3:]) - model.perceive(r[:, :3], r[:, 3:])
    np.testing.assert_allclose(diff, apart, atol=1e-9)  # linear: why one state space suffices


def test_a_long_step_is_a_whole_number_of_ticks():
    pe = PerceivedError()
    a_tick, b_tick = pe.discrete(DT)
    a_step, b_step = pe.discrete(12 * DT)
    np.testing.assert_allclose(np.linalg.matrix_power(a_tick, 12), a_step, atol=1e-12)
    b_sum = sum(np.linalg.matrix_power(a_tick, k) @ b_tick for k in range(12))
    np.testing.assert_allclose(b_sum, b_step, atol=1e-12)


def test_steady_state_perceives_the_dc_gains():
    pe = PerceivedError()
    e = np.ones(6)
    np.testing.assert_allclose(pe.C @ pe.steady_state(e), [0.4, 0.4, 0.4, 0, 0, 0], atol=1e-9)


@pytest.mark.parametrize("step", [0.048, 0.1])
def test_terminal_cost_is_the_free_responses_cost(step):
    pe = PerceivedError()
    w = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    xi0 = pe.steady_state(np.array([0.3, -0.2, 0.1, 0.05, -0.02, 0.01]))
    a_d, _ = pe.discrete(step)
    total, xi = 0.0, xi0.copy()
    for _ in range(int(400 / step)):  # 400 s: the slowest mode (30 s) has died out
        total += float((pe.C @ xi) ** 2 @ w)
        xi = a_d @ xi
    np.testing.assert_allclose(xi0 @ pe.terminal_cost(step, w) @ xi0, total, rtol=1e-6)
