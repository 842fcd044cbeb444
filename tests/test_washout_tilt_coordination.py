"""Tilt coordination (eqs. 42–48): the felt up is the specific force, heading zero, continuity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.constants import G0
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


def test_hold_below_threshold() -> None:
    tilt = TiltCoordination(WashoutConfig())
    q, strength = tilt.step((0.0, 3.0, 9.81))
    assert quat.angle_between(q, quat.IDENTITY) == pytest.approx(math.atan2(3.0, 9.81))
    assert strength == pytest.approx(math.hypot(3.0, 9.81) / G0)
    assert tilt.step((0.0, 0.1, -0.1))[0] == q, "a vanishing force must hold the tilt"


def test_a_weak_force_far_from_home_leans_toward_home_on_its_own_side() -> None:
    """λ = min(arccos(s²), 60°) toward upright, through the side of the force's own bank; at
    −1 g and near home nothing leans; the felt component along f is cos λ ≥ s²."""
    cap = math.radians(WashoutConfig().max_false_tilt_deg)
    tilt = TiltCoordination(WashoutConfig())
    for s, side in ((0.9, 1.0), (0.6, 1.0), (0.6, -1.0), (0.3, 1.0)):
        tilt.reset()
        f = (0.0, side * 0.2 * s * G0, -s * G0)  # bank of the force: ±(180° − 11°)
        tilt.step((0.0, side * G0, 0.0))  # from the knife edge on that side
        q, strength = tilt.step(f)
        lean = min(cap, math.acos(strength**2))
        target = tilt_quaternion(f)
        assert quat.angle_between(q, target) == pytest.approx(lean, abs=1e-9)
        assert quat.angle_between(q, quat.IDENTITY) == pytest.approx(
            quat.angle_between(target, quat.IDENTITY) - lean, abs=1e-9
        ), "toward home"
        assert quat.bank(q) * side > 0.0, "on the side of the force's own bank"
        felt = np.array(quat.felt_vertical(q))
        along = felt @ np.array(f) / np.linalg.norm(f)
        assert along == pytest.approx(math.cos(lean), abs=1e-9)
        assert along >= strength**2 - 1e-9
    tilt.reset()
    assert quat.angle_between(tilt.step((0.0, 0.0, -G0))[0], (0.0, 1.0, 0.0, 0.0)) < 1e-12
    assert tilt.step((0.0, 0.2 * G0, 0.4 * G0))[0] == tilt_quaternion((0.0, 0.2, 0.4))


def test_the_side_is_kept_near_upside_down() -> None:
    """A force hanging nearly straight down whose lateral part changes sign leans on."""
    tilt = TiltCoordination(WashoutConfig())
    tilt.step((0.0, 0.5 * G0, -0.5 * G0))  # bank +135°: the + side
    for f_y in (0.05, -0.05, -0.1):  # bank ±(180° − 6…11°): within the margin
        q, _ = tilt.step((0.0, f_y * G0, -0.5 * G0))
        assert quat.bank(q) > 0.0, f_y
    q, _ = tilt.step((0.0, -0.5 * G0, -0.5 * G0))  # clearly on the other side
    assert quat.bank(q) < 0.0
