"""Posture potential toward a preferred configuration `q_ref` (eqs. 33–34).

`H(q) = (q_ref − q)^T K3 (q_ref − q)`; its linearisation asks the step to remove it:

    min |2 (q_ref − q^{i−1})^T K3 Δq − (q_ref − q^{i−1})^T K3 (q_ref − q^{i−1})|²     (eq. 34)

with `K3 = k3·I` (one row). The row vanishes at `q = q_ref`.
"""

from __future__ import annotations

import numpy as np

from app.planner.state import TickState


class PostureTask:
    """Args: q_ref: preferred posture, (7,), m | rad; k3: weight, 1/rad² (1/m² axis 1)."""

    name = "posture"
    size = 1

    def __init__(self, q_ref: np.ndarray, k3: float) -> None:
        self.q_ref = np.asarray(q_ref, dtype=float).copy()
        self.k3 = k3
        self._e = np.zeros(len(self.q_ref))

    def compute_rows(self, state: TickState, A: np.ndarray, b: np.ndarray) -> None:
        np.subtract(self.q_ref, state.q, out=self._e)
        np.multiply(self._e, 2.0 * self.k3, out=A[0])  # eq. 34
        b[0] = self.k3 * (self._e @ self._e)
