"""Rotational channel (eqs. 49–51): onset, washout, eq. 49's axes, continuity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.rotational import RotationalChannel

DT = 0.004


def _run(channel, euler, rates, seconds):
    return [channel.step(euler, rates) for _ in range(int(seconds / DT))]


def test_roll_rate_onset_rolls_the_cell_and_washes_out() -> None:
    channel = RotationalChannel(WashoutConfig(), DT)
    onset = _run(channel, (0.0, 0.0, 0.0), (0.5, 0.0, 0.0), 0.2)
    q, omega = onset[-1]
    rotvec = quat.log(q)
    assert rotvec[0] == pytest.approx(0.5 * (1 - math.exp(-1.5 * 0.2)) / 1.5, rel=0.02)
    assert abs(rotvec[1]) < 1e-12 and abs(rotvec[2]) < 1e-12
    assert omega[0] > 0.3
    channel_rest = _run(channel, (0.0, 0.0, 0.0), (0.5, 0.0, 0.0), 10.0)
    assert abs(channel_rest[-1][1][0]) < 1e-5, "a constant rate must wash out"
    back = _run(channel, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 10.0)
    assert quat.angle_between(back[-1][0], quat.IDENTITY) < 1e-3, "a held roll must wash back"


def test_roll_of_a_pitched_aircraft_turns_about_its_nose() -> None:
    pitch = math.radians(60.0)
    channel = RotationalChannel(WashoutConfig(), DT)
    _, omega = channel.step((0.0, pitch, 0.0), (1.0, 0.0, 0.0))
    nose = np.array([math.cos(pitch), 0.0, -math.sin(pitch)])  # R_y(θ) e_x, ZYX pitch sign
    np.testing.assert_allclose(np.array(omega) / np.linalg.norm(omega), nose, atol=1e-12)


@pytest.mark.parametrize("heading", [0.0, 1.0, 3.0])
def test_aircraft_heading_does_not_turn_the_channel(heading: float) -> None:
    reference = _run(RotationalChannel(WashoutConfig(), DT), (0.0, 0.0, 0.0), (0.0, 0.4, 0.0), 1.0)
    headed = _run(RotationalChannel(WashoutConfig(), DT), (0.0, 0.0, heading), (0.0, 0.4, 0.0), 1.0)
    assert quat.angle_between(reference[-1][0], headed[-1][0]) < 1e-12


def test_fast_roll_through_a_full_turn_is_continuous() -> None:
    channel = RotationalChannel(WashoutConfig(rate_limit_rad_s=50.0), DT)
    previous = quat.IDENTITY
    rate = 4.0 * math.pi  # 720°/s: ∫ω_HP passes π
    for k in range(int(3.0 / DT)):
        q, _ = channel.step(((rate * k * DT) % (2 * math.pi), 0.0, 0.0), (rate, 0.0, 0.0))
        assert np.dot(q, previous) > math.cos(rate * DT), f"jump at step {k}"
        previous = q
    assert max(abs(x) for x in channel._rotvec) > math.pi
