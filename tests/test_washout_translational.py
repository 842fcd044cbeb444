"""Translational channel: wash back, guaranteed excursion, scaling, transformation into W."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.translational import TranslationalChannel

DT = 0.004


def _run(channel: TranslationalChannel, a_A, seconds: float, q=quat.IDENTITY) -> np.ndarray:
    return np.array([channel.step(a_A, q).copy() for _ in range(int(seconds / DT))])


def test_sustained_acceleration_washes_back_to_neutral() -> None:
    channel = TranslationalChannel(WashoutConfig(), DT)
    y = _run(channel, (0.0, 2.94, 0.0), 20.0)
    assert np.max(y[:, 1, 0]) > 0.1, "the onset must move the head"
    assert abs(y[-1, 1, 0]) < 1e-3 and abs(y[-1, 1, 1]) < 1e-3, f"end state {y[-1, 1]}"
    assert np.all(np.abs(y[:, [0, 2], :]) < 1e-12), "a y acceleration moved x or z"


def test_excursion_bound_holds_for_the_worst_input() -> None:
    config = WashoutConfig(max_excursion_m=0.6)
    channel = TranslationalChannel(config, DT)
    # The input that maximises |p| at the last step: ±large, with the sign of the reversed
    # impulse response (bang-bang), saturated by the limiter.
    ad, bd, cd, dd = channel._filter.system
    n = int(30.0 / DT)
    x, h = np.zeros((3, 1)), []
    for k in range(n):
        u = 1.0 if k == 0 else 0.0
        h.append((cd[0] @ x + dd[0] * u).item())
        x = ad @ x + bd * u
    signs = np.sign(h[::-1])
    p = [channel.step((0.0, 0.0, 1e3 * s), quat.IDENTITY)[2, 0] for s in signs]
    assert max(np.abs(p)) <= 0.6, f"excursion {max(np.abs(p)):.4f} m beyond 0.6 m"
    assert max(np.abs(p)) > 0.58, "the bound should be tight for the worst input"


def test_random_hard_inputs_stay_within_the_ball() -> None:
    channel = TranslationalChannel(WashoutConfig(), DT)
    a = np.random.default_rng(7).normal(scale=30.0, size=(5000, 3))
    radius = max(np.linalg.norm(channel.step(ak, quat.IDENTITY)[:, 0]) for ak in a)
    assert radius <= WashoutConfig().max_excursion_m


def test_k_acc_scales_small_inputs_linearly() -> None:
    one = _run(TranslationalChannel(WashoutConfig(k_acc=1.0), DT), (0.02, 0.0, 0.0), 2.0)
    half = _run(TranslationalChannel(WashoutConfig(k_acc=0.5), DT), (0.02, 0.0, 0.0), 2.0)
    np.testing.assert_allclose(half[:, 0, 0], 0.5 * one[:, 0, 0], rtol=1e-3, atol=1e-9)


def test_acceleration_is_shown_in_the_cells_axes() -> None:
    yawed = quat.from_axis_angle((0.0, 0.0, 1.0), math.pi / 2)  # cell faces +y
    y = _run(TranslationalChannel(WashoutConfig(), DT), (0.5, 0.0, 0.0), 1.0, yawed)
    assert np.max(y[:, 1, 0]) > 0.05 and np.max(np.abs(y[:, 0, 0])) < 1e-12


def test_velocity_and_acceleration_are_derivatives_of_position() -> None:
    y = _run(TranslationalChannel(WashoutConfig(), DT), (0.0, 0.0, 1.0), 5.0)
    v_numeric = np.gradient(y[:, 2, 0], DT)
    a_numeric = np.gradient(y[:, 2, 1], DT)
    np.testing.assert_allclose(v_numeric[5:-5], y[5:-5, 2, 1], atol=2e-3)
    np.testing.assert_allclose(a_numeric[5:-5], y[5:-5, 2, 2], atol=2e-2)
    assert y[:, 2, 2].max() == pytest.approx(channel_limit(), rel=0.3)


def channel_limit() -> float:
    """Limited value of a 1 m/s² step, m/s²."""
    limit = TranslationalChannel(WashoutConfig(), DT).acceleration_limit_mps2
    return limit * math.tanh(1.0 / limit)
