"""Vestibular model: the discretised canals and otoliths against their analytic step and
frequency responses, the steady start, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.report.omct import describing_function
from app.report.perception import CANALS, OTOLITH, THRESHOLDS, VestibularModel

DT = 0.004


def _residue_sum(t: np.ndarray, poles: list[float], numerator) -> np.ndarray:
    """Inverse Laplace transform of numerator(s) / Π (s + p) for distinct real poles −p."""
    y = np.zeros_like(t)
    for p in poles:
        others = np.prod([q - p for q in poles if q != p])
        y += numerator(-p) / others * np.exp(-p * t)
    return y


def _step(model: VestibularModel, channel: int, amplitude: float, seconds: float) -> np.ndarray:
    """Response to a step of `amplitude` at sample 1, from rest."""
    n = round(seconds / DT)
    x = np.zeros((n, 6))
    x[1:, channel] = amplitude
    return model.perceive(x[:, :3], x[:, 3:])[:, channel]


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_canal_step_response_is_the_analytic_one(axis: int) -> None:
    """ω̂(t) of a rate step ω0: (ω0/τ_S) · L⁻¹[s / ((s + 1/τ_a)(s + 1/τ_L)(s + 1/τ_S))]."""
    canal, w0 = CANALS[axis], math.radians(10.0)
    y = _step(VestibularModel(DT), 3 + axis, w0, 60.0)[1:]
    t = np.arange(len(y)) * DT + DT / 2  # Tustin: the step is seen half a sample late
    poles = [1 / canal.tau_a_s, 1 / canal.tau_l_s, 1 / canal.tau_s_s]
    expected = w0 / canal.tau_s_s * _residue_sum(t, poles, lambda s: s)
    np.testing.assert_allclose(y, expected, atol=2e-3 * w0)
    assert y.max() > 0.8 * w0, "the onset of a rotation is felt nearly in full"
    assert abs(y[-1]) < 0.1 * w0, "a sustained rotation is no longer felt after 60 s"


def test_otolith_step_response_is_the_analytic_one() -> None:
    """f̂(t) of a step f0: K f0 τ_a/(τ_L τ_S) · L⁻¹[(s + 1/τ_a) / (s (s + 1/τ_L)(s + 1/τ_S))]."""
    o, f0 = OTOLITH, 1.0
    y = _step(VestibularModel(DT), 1, f0, 60.0)[1:]
    t = np.arange(len(y)) * DT + DT / 2
    k = o.gain * f0 * o.tau_a_s / (o.tau_l_s * o.tau_s_s)
    expected = k * _residue_sum(t, [0.0, 1 / o.tau_l_s, 1 / o.tau_s_s], lambda s: s + 1 / o.tau_a_s)
    np.testing.assert_allclose(y, expected, atol=2e-3 * f0)
    assert y[-1] == pytest.approx(o.gain * f0, rel=0.01), "DC gain K"


@pytest.mark.parametrize("omega", [0.05, 0.3, 1.0, 3.0, 10.0])
def test_frequency_responses_are_the_analytic_ones(omega: float) -> None:
    """Gain and phase of a simulated sine against |H(iω)| and arg H(iω) written out."""
    model = VestibularModel(DT)
    period = 2 * math.pi / omega
    settle = max(5 * 30.0, 3 * period)  # the adaptation τ_a = 30 s dies out
    t = np.arange(0.0, settle + 2 * period, DT)
    u = np.sin(omega * t)
    x = np.column_stack([u] * 6)
    y = model.perceive(x[:, :3], x[:, 3:])
    window = t >= settle
    for channel in range(6):
        h = describing_function(t[window], u[window], y[window, channel], omega)
        jw = 1j * omega
        if channel < 3:
            o = OTOLITH
            expected = o.gain * (1 + o.tau_a_s * jw) / ((1 + o.tau_l_s * jw) * (1 + o.tau_s_s * jw))
        else:
            c = CANALS[channel - 3]
            expected = (c.tau_l_s * c.tau_a_s * jw**2) / (
                (1 + c.tau_a_s * jw) * (1 + c.tau_l_s * jw) * (1 + c.tau_s_s * jw)
            )
        assert abs(h) == pytest.approx(abs(expected), rel=2e-3), (channel, omega)
        assert np.angle(h) == pytest.approx(np.angle(expected), abs=2e-3), (channel, omega)


def test_the_mid_band_is_felt_at_unit_gain() -> None:
    """Between 1/τ_L and 1/τ_S both organs pass the motion nearly unchanged (the models' point)."""
    model = VestibularModel(DT)
    for num, den in model.continuous:
        assert abs(np.polyval(num, 1j * 0.8) / np.polyval(den, 1j * 0.8)) == pytest.approx(
            1.0, abs=0.25
        )


def test_a_run_starts_in_the_steady_state_of_its_first_sample() -> None:
    n = 500
    f = np.tile([0.4, 0.0, 9.81], (n, 1))
    w = np.tile([0.0, 0.05, 0.0], (n, 1))
    y = VestibularModel(DT).perceive(f, w)
    np.testing.assert_allclose(y[:, :3], OTOLITH.gain * f, atol=1e-9)
    np.testing.assert_allclose(y[:, 3:], 0.0, atol=1e-7)  # a steady rotation is not felt


def test_thresholds_and_bad_input() -> None:
    assert THRESHOLDS[:3] == (0.063, 0.057, 0.154)
    assert THRESHOLDS[3:] == pytest.approx([math.radians(2.0)] * 3)
    assert VestibularModel(DT).perceive(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0, 6)
    for dt in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="perception sample time"):
            VestibularModel(dt)
