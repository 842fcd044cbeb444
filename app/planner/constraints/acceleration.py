"""Joint acceleration limits (eqs. 19–20)."""

from __future__ import annotations

import numpy as np

from app.planner.constraints.base import BoxLimit
from app.planner.state import TickState


class AccelerationLimit(BoxLimit):
    """`−q̈_max ≤ (Δq^i − Δq^{i−1}) / ΔT² ≤ q̈_max` (eqs. 19–20, with eq. 11).

    Args:
        qdd_max: symmetric joint acceleration limits, (7,), m/s² | rad/s².
    """

    name = "acceleration"

    def __init__(self, qdd_max: np.ndarray) -> None:
        self.qdd_max = np.asarray(qdd_max, dtype=float)

    def compute_bounds(self, state: TickState, lower: np.ndarray, upper: np.ndarray) -> None:
        step = self.qdd_max * state.dt**2
        np.subtract(state.dq, step, out=lower)
        np.add(state.dq, step, out=upper)
