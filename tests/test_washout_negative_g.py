"""Negative-G compensation (eqs. 53–54, generalised): the share against the cell's gravity, the
paper's k for an upright cell, the decision taken once per push."""

from __future__ import annotations

import numpy as np
import pytest

from app.constants import G0
from app.washout.negative_g import NegativeGCompensation, cancelled_share, compensate_negative_g

UPRIGHT = (0.0, 0.0, 1.0)  # the vertical an upright cell makes felt, in H
INVERTED = (0.0, 0.0, -1.0)


@pytest.mark.parametrize(
    ("f_A", "k"),
    [
        ((0.0, 0.0, G0), 0.0),  # level flight: a = f + g_A = 0, the paper's k = 0
        ((0.0, 0.0, -G0), 2.0),  # −1 g push of an upright aircraft: a_z = −2 g
        ((0.0, 0.0, 2.0 * G0), -1.0),  # 2 g pull
        ((0.0, 3.0, G0), 0.0),  # lateral
    ],
)
def test_for_an_upright_cell_the_share_is_the_papers(f_A, k) -> None:
    """Eq. 53 of an upright aircraft in level flight, −a·g_A/g0² with g_A = (0, 0, −g0)."""
    a_z = f_A[2] - G0
    assert cancelled_share(f_A, UPRIGHT) == pytest.approx(-a_z / G0) == pytest.approx(k)


def test_a_push_is_scaled_to_keep_one_minus_eta_seat_ward() -> None:
    f_A = (1.0, 0.5, -G0)
    f_tilt, compensated = compensate_negative_g(f_A, UPRIGHT, 0.5)
    assert compensated
    assert f_tilt[2] == pytest.approx(0.5 * G0), "the tilt input keeps (1 − η) g seat-ward"
    a, a_tilt = np.subtract(f_A, (0, 0, G0)), np.subtract(f_tilt, (0, 0, G0))
    np.testing.assert_allclose(a_tilt / np.linalg.norm(a_tilt), a / np.linalg.norm(a))


@pytest.mark.parametrize(
    ("f_A", "u"),
    [
        ((0.0, 0.0, -G0), INVERTED),  # the cell turned over with the aircraft (Fig. 8): as it is
        ((0.0, 0.0, 2.0 * G0), UPRIGHT),  # the top of a loop: inverted aircraft, seat-ward force
        ((0.0, 0.0, 2.0 * G0), INVERTED),  # a split S pulling out of inverted flight
        ((0.0, 0.0, 0.6 * G0), UPRIGHT),  # 0.6 g, share 0.4 below η
    ],
)
def test_what_the_cell_shows_as_it_is_is_not_compensated(f_A, u) -> None:
    assert compensate_negative_g(f_A, u, 0.5) == (f_A, False)


def test_the_decision_is_taken_once_as_the_force_leaves_the_seat() -> None:
    """A cell rolling into inverted flight with the aircraft follows the force over: decided
    with the vertical it turns toward, and kept when the roll stops halfway (u still upright)."""
    comp = NegativeGCompensation(0.5)
    push = (0.0, 0.0, -G0)
    assert comp.step(push, UPRIGHT, INVERTED) == (push, False)  # turning over: follows
    assert comp.following is True
    assert comp.step(push, UPRIGHT, UPRIGHT) == (push, False), "the decision holds"
    comp.step((0.0, 0.0, G0), UPRIGHT, UPRIGHT)  # seat-ward again: decided anew next time
    assert comp.following is None
    f_tilt, compensated = comp.step(push, UPRIGHT, UPRIGHT)  # a push of an upright cell
    assert compensated and f_tilt[2] > 0.0
    comp.reset()
    assert comp.following is None
