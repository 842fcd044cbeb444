"""Tilt coordination (eqs. 42–48): the felt up is the specific force, heading zero, continuity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.tilt_coordination import TiltCoordination, tilt_euler, tilt_quaternion

RNG = np.random.default_rng(43)
FORCES = [RNG.normal(size=3) * 5.0 for _ in range(50)] + [
    np.array([0.0, 2.94, 9.81]),
    np.array([0.0, 0.0, -9.81]),  # inverted
    np.array([-3.0, 0.0, -9.0]),  # |β| > 90° in pitch-and-roll terms
    np.array([0.0, -9.81, 1e-13]),  # on the side: eq. 42's cos α = 0
]


def _felt_up(q) -> np.ndarray:
    """W's up seen in H: the direction of the gravity reaction the pilot feels."""
    return np.array(quat.rotate(quat.conjugate(q), (0.0, 0.0, 1.0)))


@pytest.mark.parametrize("method", [tilt_quaternion, tilt_euler])
@pytest.mark.parametrize("f", FORCES)
def test_felt_up_is_the_specific_force_and_heading_is_zero(method, f) -> None:
    q = method(f)
    assert abs(np.linalg.norm(q) - 1.0) < 1e-12
    np.testing.assert_allclose(_felt_up(q), f / np.linalg.norm(f), atol=1e-9)
    x_axis = quat.rotate(q, (1.0, 0.0, 0.0))
    assert abs(x_axis[1]) < 1e-9 and x_axis[0] >= -1e-9, f"x axis {x_axis} not heading +x"


@pytest.mark.parametrize("f", FORCES)
def test_quaternion_and_euler_methods_agree(f) -> None:
    assert quat.angle_between(tilt_quaternion(f), tilt_euler(f)) < 1e-7


def test_parallel_and_antiparallel_have_a_rotation() -> None:
    assert quat.angle_between(tilt_quaternion((0.0, 0.0, 9.81)), quat.IDENTITY) == 0.0
    inverted = tilt_quaternion((0.0, 0.0, -9.81))
    assert quat.angle_between(inverted, (0.0, 1.0, 0.0, 0.0)) < 1e-12, "expected roll 180°"


@pytest.mark.parametrize("fz", [9.81, -9.81])
@pytest.mark.parametrize("heading", np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False))
def test_continuous_around_both_degenerate_directions(fz, heading) -> None:
    limit = tilt_quaternion((0.0, 0.0, fz))
    for eps in (1e-3, 1e-6, 1e-10, 1e-14):
        f = (eps * math.cos(heading), eps * math.sin(heading), fz)
        angle = quat.angle_between(tilt_quaternion(f), limit)
        assert angle < 2.0 * eps / 9.81 + 1e-12, f"jump {angle} rad at ε = {eps}"


def test_hold_below_threshold_and_tilt_rate_limit() -> None:
    dt = 0.004
    tilt = TiltCoordination(WashoutConfig(tilt_rate_limit_rad_s=0.5), dt)
    q = tilt.step((0.0, 0.0, 9.81))
    for _ in range(10):
        q_next = tilt.step((0.0, 9.81, 0.0))
        assert quat.angle_between(q, q_next) == pytest.approx(0.5 * dt, rel=1e-6)
        q = q_next
    assert tilt.step((0.0, 0.1, -0.1)) == q, "a vanishing force must hold the tilt"
    free = TiltCoordination(WashoutConfig(), dt)
    assert quat.angle_between(free.step((0.0, 9.81, 0.0)), quat.IDENTITY) == pytest.approx(
        math.pi / 2
    )
