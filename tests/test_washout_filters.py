"""Filter design and discretisation: edge frequency, steady states, ℓ1 gain, the sigmoid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.washout.filters import LinearFilter, high_pass_third_order, sigmoid_limit

DT = 0.004
OMEGA = 1.5


def _gain_db(filt: LinearFilter, omega: float, output: int = 0) -> float:
    """Steady-state amplitude ratio of a simulated sine, in dB."""
    t = np.arange(int(60.0 / DT)) * DT
    y = np.array([filt.step([math.sin(omega * tk)])[0, output] for tk in t])
    tail = t > 40.0
    return 20.0 * math.log10(np.max(np.abs(y[tail])))


def test_high_pass_is_minus_3_db_at_omega_hp() -> None:
    gain = _gain_db(LinearFilter(*high_pass_third_order(OMEGA), DT, channels=1), OMEGA)
    assert gain == pytest.approx(-3.0, abs=0.5), f"high-pass gain at ω_HP: {gain:.2f} dB"


def test_high_pass_stops_low_and_passes_high_frequencies() -> None:
    design = high_pass_third_order(OMEGA)
    assert _gain_db(LinearFilter(*design, DT, 1), OMEGA / 10) < -55.0  # 3rd order: −60 dB/dec
    assert _gain_db(LinearFilter(*design, DT, 1), OMEGA * 10) > -0.1


def _low_pass() -> tuple[np.ndarray, np.ndarray]:
    """ω / (s + ω), a proper filter of DC gain 1 for the state-space checks."""
    return np.array([OMEGA]), np.array([1.0, OMEGA])


def test_reset_to_steady_state_holds_a_constant_input() -> None:
    low = LinearFilter(*_low_pass(), DT, channels=3)
    low.reset([1.0, -2.0, 9.81])
    for _ in range(100):
        y = low.step([1.0, -2.0, 9.81])
    np.testing.assert_allclose(y[:, 0], [1.0, -2.0, 9.81], atol=1e-12)
    low.reset()
    assert np.all(low.step([0.0, 0.0, 0.0]) == 0.0)


def test_impulse_l1_norm_of_a_low_pass_is_its_dc_gain() -> None:
    low = LinearFilter(*_low_pass(), DT, channels=1)
    assert low.impulse_l1_norm(0, 40.0) == pytest.approx(1.0, abs=1e-9)


def test_sigmoid_limit_keeps_direction_and_bound() -> None:
    small = sigmoid_limit((0.01, -0.02, 0.0), 2.0)
    np.testing.assert_allclose(small, (0.01, -0.02, 0.0), rtol=1e-4)
    big = np.array(sigmoid_limit((300.0, 400.0, 0.0), 2.0))
    assert np.linalg.norm(big) <= 2.0
    assert np.linalg.norm(big) == pytest.approx(2.0, rel=1e-9)
    np.testing.assert_allclose(big / np.linalg.norm(big), (0.6, 0.8, 0.0), atol=1e-12)
    assert sigmoid_limit((0.0, 0.0, 0.0), 2.0) == (0.0, 0.0, 0.0)
