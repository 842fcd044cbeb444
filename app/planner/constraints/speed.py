"""Joint speed limits (eqs. 17–18)."""

from __future__ import annotations

import numpy as np

from app.planner.constraints.base import BoxLimit
from app.planner.state import TickState


class SpeedLimit(BoxLimit):
    """`−q̇_max ≤ Δq^i / ΔT ≤ q̇_max` (eqs. 17–18).

    Args:
        qd_max: symmetric joint speed limits, (7,), m/s | rad/s.
    """

    name = "speed"

    def __init__(self, qd_max: np.ndarray) -> None:
        self.qd_max = np.asarray(qd_max, dtype=float)

    def compute_bounds(self, state: TickState, lower: np.ndarray, upper: np.ndarray) -> None:
        np.multiply(self.qd_max, state.dt, out=upper)
        np.negative(upper, out=lower)
