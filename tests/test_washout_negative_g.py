"""Negative-G compensation (eqs. 53–54) in our sign (a = f + g, gravity down)."""

from __future__ import annotations

import numpy as np
import pytest

from app.constants import G0
from app.washout.negative_g import cancelled_share, compensate_negative_g

UPRIGHT_G = (0.0, 0.0, -G0)  # gravity in A, aircraft upright
INVERTED_G = (0.0, 0.0, G0)  # gravity in A, aircraft inverted


def test_share_of_gravity_cancelled() -> None:
    assert cancelled_share((0.0, 0.0, 0.0), UPRIGHT_G) == 0.0  # level flight
    assert cancelled_share((0.0, 0.0, -2.0 * G0), UPRIGHT_G) == pytest.approx(2.0)  # −1 g push
    assert cancelled_share((0.0, 0.0, G0), UPRIGHT_G) == pytest.approx(-1.0)  # 2 g pull
    assert cancelled_share((0.0, 3.0, 0.0), UPRIGHT_G) == 0.0  # lateral


def test_push_over_is_scaled_to_the_share_eta() -> None:
    a = (1.0, 0.5, -2.0 * G0)
    limited = compensate_negative_g(a, UPRIGHT_G, 0.5)
    assert cancelled_share(limited, UPRIGHT_G) == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(
        np.array(limited) / np.linalg.norm(limited), np.array(a) / np.linalg.norm(a), atol=1e-12
    )
    felt = np.array(limited) - np.array(UPRIGHT_G)
    assert felt[2] == pytest.approx(0.5 * G0), "the tilt input must keep (1 − η) g seat-ward"


@pytest.mark.parametrize(
    ("a", "g_A"),
    [
        ((0.0, 0.0, 0.0), INVERTED_G),  # inverted 1 g flight: gravity, not a push, is shown
        ((0.0, 2.94, 0.0), UPRIGHT_G),  # sustained lateral force
        ((0.0, 0.0, 3.0 * G0), UPRIGHT_G),  # 4 g pull
        ((0.0, 0.0, -0.4 * G0), UPRIGHT_G),  # 0.6 g push, below η
    ],
)
def test_below_the_threshold_nothing_changes(a, g_A) -> None:
    assert compensate_negative_g(a, g_A, 0.5) == a
