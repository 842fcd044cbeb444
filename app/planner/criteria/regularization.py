"""Tikhonov rows `λ I Δq = 0`: keep `A` of full column rank (pink's `damping`).

Near a singularity, or with K2 = K3 = 0, eq. 35 leaves directions of `Δq` free; these rows pick
the smallest step among equal optima. `λ` is tiny against K1, so it never competes with them.
"""

from __future__ import annotations

import numpy as np

from app.planner.criteria.base import Criterion
from app.planner.state import TickState


class Regularization(Criterion):
    """Args: weight: λ, dimensionless; n: number of joints."""

    name = "regularization"

    def __init__(self, weight: float, n: int = 7) -> None:
        self.weight = weight
        self.size = n
        self._rows = weight * np.eye(n)

    def compute_rows(self, _state: TickState, A: np.ndarray, b: np.ndarray) -> None:
        A[:] = self._rows
        b[:] = 0.0
