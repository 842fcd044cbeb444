"""Quaternion helpers against Pinocchio (which stores [x, y, z, w])."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from app.washout import quaternion as quat

RNG = np.random.default_rng(4)


def _random_unit() -> np.ndarray:
    q = RNG.normal(size=4)
    return q / np.linalg.norm(q)


def _pin(q) -> pin.Quaternion:
    return pin.Quaternion(q[0], q[1], q[2], q[3])  # the (w, x, y, z) constructor


def _wxyz(p: pin.Quaternion) -> np.ndarray:
    x, y, z, w = p.coeffs()
    return np.array([w, x, y, z])


@pytest.mark.parametrize("trial", range(20))
def test_multiply_rotate_conjugate_match_pinocchio(trial: int) -> None:
    a, b = _random_unit(), _random_unit()
    v = RNG.normal(size=3)
    np.testing.assert_allclose(quat.multiply(a, b), _wxyz(_pin(a) * _pin(b)), atol=1e-12)
    np.testing.assert_allclose(quat.rotate(a, v), _pin(a).toRotationMatrix() @ v, atol=1e-12)
    np.testing.assert_allclose(quat.conjugate(a), _wxyz(_pin(a).conjugate()), atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1e-8, 0.3, math.pi - 1e-3, math.pi, 4.0, 2 * math.pi])
def test_exp_and_log_match_pinocchio(angle: float) -> None:
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    q = quat.exp(axis * angle)
    np.testing.assert_allclose(
        pin.Quaternion(np.array(q)[[1, 2, 3, 0]]).toRotationMatrix(),
        pin.exp3(axis * angle),
        atol=1e-12,
    )
    wrapped = (angle + math.pi) % (2 * math.pi) - math.pi
    if abs(abs(wrapped) - math.pi) > 1e-6:  # log is unique away from a half turn
        np.testing.assert_allclose(quat.log(q), pin.log3(pin.exp3(axis * angle)), atol=1e-9)


def test_exp_is_smooth_past_half_a_turn() -> None:
    rotvecs = np.linspace(0.0, 3.0 * math.pi, 2001)[:, None] * np.array([[0.0, 0.0, 1.0]])
    qs = np.array([quat.exp(r) for r in rotvecs])
    assert np.max(np.linalg.norm(np.diff(qs, axis=0), axis=1)) < 0.01


def test_euler_zyx_matches_pinocchio_rpy() -> None:
    roll, pitch, yaw = 0.3, -1.1, 2.5
    q = quat.from_euler_zyx(roll, pitch, yaw)
    np.testing.assert_allclose(
        pin.Quaternion(np.array(q)[[1, 2, 3, 0]]).toRotationMatrix(),
        pin.rpy.rpyToMatrix(roll, pitch, yaw),
        atol=1e-12,
    )


def test_slerp_along_the_arc_given_and_angles() -> None:
    a = quat.IDENTITY
    b = quat.from_axis_angle((0.0, 1.0, 0.0), 1.2)
    mid = quat.slerp_arc(a, b, 0.5)
    assert quat.angle_between(a, mid) == pytest.approx(0.6, abs=1e-12)
    assert quat.angle_between(mid, b) == pytest.approx(0.6, abs=1e-12)
    flipped = tuple(-x for x in b)
    assert quat.angle_between(a, flipped) == pytest.approx(1.2, abs=1e-12)
    assert quat.arc_angle(a, b) == pytest.approx(1.2)
    assert quat.arc_angle(a, flipped) == pytest.approx(2.0 * math.pi - 1.2), "the long way"
    long_mid = quat.slerp_arc(a, flipped, 0.5)  # halfway the long way: 2π − 1.2 about y … −y
    assert quat.angle_between(a, long_mid) == pytest.approx(math.pi - 0.6, abs=1e-12)
    assert quat.same_hemisphere(flipped, a) == pytest.approx(b)


@pytest.mark.parametrize("roll", [0.0, 0.7, -2.0, 3.0])
def test_bank_and_felt_vertical_of_a_roll(roll: float) -> None:
    q = quat.from_euler_zyx(roll, 0.0, 0.4)  # the heading does not change either
    assert quat.bank(q) == pytest.approx(roll, abs=1e-12)
    np.testing.assert_allclose(quat.felt_vertical(q), (0.0, math.sin(roll), math.cos(roll)),
                               atol=1e-12)  # fmt: skip
