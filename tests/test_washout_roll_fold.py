"""The roll fold: the cell eases into inverted flight with the aircraft and rolls back, not over;
cos of the folded roll matches the aircraft's along the whole roll."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.washout import quaternion as quat
from app.washout.roll_fold import RollFold, fold_slope

DT = 0.004


@pytest.mark.parametrize(
    ("roll_deg", "slope"),
    [(0, 1.0), (90, 1.0), (135, 0.5), (180, 0.0), (225, -0.5), (270, -1.0), (450, -1.0),
     (540, 0.0), (630, 1.0), (720, 1.0), (-135, 0.5), (-180, 0.0), (-270, -1.0)],
)  # fmt: skip
def test_fold_slope(roll_deg: float, slope: float) -> None:
    assert fold_slope(math.radians(roll_deg)) == pytest.approx(slope)


def test_a_full_roll_eases_toward_inverted_and_rolls_back_the_way_it_came() -> None:
    """The aircraft rolls 720° at 180°/s: the onset alone takes the cell to 3π/4 (the tilt
    target, upside down then, does the rest) as the aircraft passes inverted, back to upright,
    unwound, as it comes upright, and the same the other way for the second turn."""
    fold = RollFold()
    rate = math.pi * DT
    cell, q = 0.0, quat.IDENTITY
    cells, aircraft = [], []
    for k in range(round(4.0 / DT)):
        cell += fold.rate(rate, DT)
        q_next = quat.from_axis_angle((1.0, 0.0, 0.0), cell)
        fold.moved(q, q_next)
        q = q_next
        cells.append(cell)
        aircraft.append((k + 1) * rate)
    cells, aircraft = np.array(cells), np.array(aircraft)

    def at(turns: float) -> float:
        return float(cells[np.argmin(np.abs(aircraft - turns * 2.0 * math.pi))])

    assert np.abs(cells).max() == pytest.approx(0.75 * math.pi, abs=0.01)
    assert at(0.25) == pytest.approx(0.5 * math.pi, abs=0.01), "followed for a quarter turn"
    assert at(0.5) == pytest.approx(0.75 * math.pi, abs=0.01)
    assert at(1.0) == pytest.approx(0.0, abs=0.02), "upright and unwound after a full roll"
    assert at(1.5) == pytest.approx(-0.75 * math.pi, abs=0.01), "the second turn the other way"
    assert at(2.0) == pytest.approx(0.0, abs=0.02)
    np.testing.assert_allclose(fold.bank, cells[-1], atol=1e-9)


def test_a_settled_cell_near_upright_unfolds() -> None:
    fold = RollFold()
    fold.roll = 2.0 * math.pi  # after a full roll, seen on the way back
    assert fold.rate(0.0, DT) == 0.0
    assert fold.roll == fold.bank == 0.0
    assert fold.rate(0.01, DT) == pytest.approx(0.01), "the next roll is followed again"
