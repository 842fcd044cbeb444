"""The joint map: model q ↔ controller axes, units, signs and offsets."""

from __future__ import annotations

import math

import numpy as np

from app.plant.rsi.joints import JointMap
from app.robot import load_robot


def test_home_maps_to_kukas_readings_with_the_default_map() -> None:
    joints = JointMap((1.0,) * 7, (0.0,) * 7)
    k = joints.to_kuka(load_robot().q_home)
    np.testing.assert_allclose(k, [0.0, 0.0, -60.0, 90.0, 0.0, -30.0, 0.0], atol=1e-9)


def test_sign_and_offset_per_axis_round_trip() -> None:
    joints = JointMap((-1.0, 1.0, -1.0, 1.0, 1.0, 1.0, -1.0), (250.0, 0.0, 90.0, 0, 0, 0, 10.0))
    q = np.array([1.5, 0.1, -1.0, 1.2, 0.3, -0.4, 2.0])
    k = joints.to_kuka(q)
    assert math.isclose(k[0], -1500.0 + 250.0)
    assert math.isclose(k[2], math.degrees(1.0) + 90.0)
    np.testing.assert_allclose(joints.to_model(k), q, atol=1e-12)
    np.testing.assert_allclose(joints.delta_to_model(k - joints.to_kuka(np.zeros(7))), q)
