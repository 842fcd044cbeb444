"""Null-space damping of axis 1 (eq. 32): `min |K2 Δq|²`, `K2 = k2·diag[1, 0, …, 0]`.

Axis 1 is the linear axis `q[0]` (docs/conventions.md); only its row is nonzero, so it is one row.
"""

from __future__ import annotations

import numpy as np

from app.planner.criteria.base import Criterion
from app.planner.state import TickState


class NullspaceDamping(Criterion):
    """Args: k2: weight of the damping row, dimensionless (0 switches it off)."""

    name = "nullspace_damping"
    size = 1

    def __init__(self, k2: float, axis: int = 0) -> None:
        self.k2 = k2
        self.axis = axis

    def compute_rows(self, _state: TickState, A: np.ndarray, b: np.ndarray) -> None:
        A[:] = 0.0
        A[0, self.axis] = self.k2  # eq. 32
        b[:] = 0.0
