"""Posture potential toward the preferred null-space configuration `q_posture` (eqs. 33–34;
the paper's `q_ref`, named here for what it is: the joint posture the arm leans toward).

`H(q) = (q_posture − q)^T K3 (q_posture − q)`; its linearisation asks the step to remove it:

    min |2 e^T K3 Δq − e^T K3 e|²,   e = q_posture − q^{i−1}                          (eq. 34)

with `K3 = k3·I` (one row). The row vanishes at `q = q_posture`.
"""

from __future__ import annotations

import numpy as np

from app.planner.criteria.base import Criterion
from app.planner.state import TickState


class PostureTask(Criterion):
    """Args: q_posture: preferred posture, (7,), m | rad; k3: weight, 1/rad² (1/m² axis 1)."""

    name = "posture"
    size = 1

    def __init__(self, q_posture: np.ndarray, k3: float) -> None:
        self.q_posture = np.asarray(q_posture, dtype=float).copy()
        self.k3 = k3
        self._e = np.zeros(len(self.q_posture))

    def compute_rows(self, state: TickState, A: np.ndarray, b: np.ndarray) -> None:
        np.subtract(self.q_posture, state.q, out=self._e)
        np.multiply(self._e, 2.0 * self.k3, out=A[0])  # eq. 34
        b[0] = self.k3 * (self._e @ self._e)
