"""The MPC's weight on the attitude prior near a gross false cue (app/mpc/horizon_qp.py)."""

import numpy as np
import pytest

from app.mpc.horizon_qp import RISK_FROM_DEG, false_cue_risk
from app.report.gross_false_cues import MAX_ANGLE_DEG, MIN_FORCE_MPS2


def _turned(angle_deg: float, size: float) -> np.ndarray:
    a = np.radians(angle_deg)
    return size * np.array([[0.0, np.sin(a), np.cos(a)]])


@pytest.mark.parametrize(
    ("angle_deg", "risk"),
    [(0.0, 0.0), (RISK_FROM_DEG, 0.0), (75.0, 0.5), (MAX_ANGLE_DEG, 1.0), (150.0, 1.0)],
)
def test_the_risk_rises_from_the_washout_s_bound_to_the_rule_s(angle_deg, risk) -> None:
    head, aircraft = _turned(angle_deg, 9.81), _turned(0.0, 5.0)
    assert false_cue_risk(head, aircraft) == pytest.approx([risk])


def test_a_weak_aircraft_force_has_no_direction_to_keep() -> None:
    head, aircraft = _turned(180.0, 9.81), _turned(0.0, 0.99 * MIN_FORCE_MPS2)
    assert false_cue_risk(head, aircraft) == [0.0]
    assert false_cue_risk(head, _turned(0.0, 1.01 * MIN_FORCE_MPS2)) == [1.0]


def test_rows_are_judged_apart() -> None:
    head = np.vstack([_turned(0.0, 9.81), _turned(120.0, 9.81)])
    aircraft = np.vstack([_turned(0.0, 9.81), _turned(0.0, 9.81)])
    np.testing.assert_allclose(false_cue_risk(head, aircraft), [0.0, 1.0])
