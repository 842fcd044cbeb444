"""Joint position range `q_min ≤ q^{i−1} + Δq^i ≤ q_max`.

On its own this row would make the QP infeasible at a stop reached at speed (eq. 21); the
hardware-stop braking (`hardware_stop.py`) keeps it slack. It stays in the box as the exact,
last word on position.
"""

from __future__ import annotations

import numpy as np

from app.planner.constraints.base import BoxLimit
from app.planner.state import TickState


class PositionLimit(BoxLimit):
    """Args: q_min, q_max: joint range, (7,), m | rad."""

    name = "position"

    def __init__(self, q_min: np.ndarray, q_max: np.ndarray) -> None:
        self.q_min = np.asarray(q_min, dtype=float)
        self.q_max = np.asarray(q_max, dtype=float)

    def compute_bounds(self, state: TickState, lower: np.ndarray, upper: np.ndarray) -> None:
        np.subtract(self.q_min, state.q, out=lower)
        np.subtract(self.q_max, state.q, out=upper)
