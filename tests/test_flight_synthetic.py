"""Synthetic cues: steps, ramps and sines, and an attitude consistent with the rates."""

import math

import numpy as np
import pytest

from app.constants import G0
from app.flight.config import SyntheticConfig, SyntheticSignal
from app.flight.synthetic import SyntheticCueSource, signal_value
from app.scenario import REPO, load


def run(signals: list[dict], seconds: float, dt_s: float = 0.004):
    source = SyntheticCueSource(SyntheticConfig(signals=signals), dt_s)
    return [source.step() for _ in range(round(seconds / dt_s))]


def test_lateral_step_scenario():
    scenario = load(REPO / "scenarios/lateral_step.toml")
    source = SyntheticCueSource(scenario.synthetic, scenario.sample_time_s)
    cues = [source.step() for _ in range(scenario.steps)]
    f = np.array([c.f_A for c in cues])
    t = scenario.sample_time_s * np.arange(1, scenario.steps + 1)
    assert np.allclose(f[t < 1.0 - 1e-9], [0.0, 0.0, G0])
    assert np.allclose(f[t >= 1.0 + 1e-9], [0.0, 2.0, G0])
    assert all(np.array_equal(c.q_LA, [1.0, 0.0, 0.0, 0.0]) for c in cues)


@pytest.mark.parametrize("shape", ["ramp", "sine"])
def test_derivative_matches_finite_difference(shape):
    sig = SyntheticSignal(
        channel="p", shape=shape, amplitude=0.7, start_s=0.5, duration_s=2.0, frequency_rad_s=3.0
    )
    for t in (0.7, 1.3, 2.2):
        h = 1e-6
        fd = (signal_value(sig, t + h)[0] - signal_value(sig, t - h)[0]) / (2 * h)
        assert signal_value(sig, t)[1] == pytest.approx(fd, rel=1e-5)


def test_roll_rate_rolls_the_attitude():
    cues = run([{"channel": "p", "shape": "step", "amplitude": 0.5}], 2.0)
    assert cues[-1].euler_rad[0] == pytest.approx(1.0, abs=1e-9)  # 0.5 rad/s for 2 s
    assert np.allclose(cues[-1].omega_A, [0.5, 0.0, 0.0])
    assert cues[-1].euler_rate_rad_s[0] == pytest.approx(0.5)


def test_pitch_up_rate_is_negative_omega_y_and_raises_the_nose():
    cues = run([{"channel": "q", "shape": "step", "amplitude": 0.2}], 1.0)
    assert cues[-1].omega_A[1] == -0.2
    assert cues[-1].euler_rad[1] == pytest.approx(0.2, abs=1e-9)


def test_sine_ends_after_its_duration_and_signals_add():
    cues = run(
        [
            {
                "channel": "f_x",
                "shape": "sine",
                "amplitude": 1.0,
                "duration_s": 1.5,
                "frequency_rad_s": math.pi / 2,
            },
            {"channel": "f_x", "shape": "ramp", "amplitude": 3.0, "duration_s": 2.0},
        ],
        3.0,
    )
    assert cues[249].f_A[0] == pytest.approx(1.0 + 1.5, abs=1e-9)  # t = 1 s: sine top + ramp
    assert cues[499].f_A[0] == pytest.approx(3.0)  # t = 2 s: sine over, ramp at its end
