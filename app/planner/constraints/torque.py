"""Motor torque limits from the dynamic model (eqs. 10–14).

With `q̈^i = (Δq^i − Δq^{i−1}) / ΔT²` (eq. 11) and `M, τ_aux` frozen at the last step (eq. 14):

    τ_min ≤ M^{i−1} (Δq^i − Δq^{i−1}) / ΔT² + τ_aux^{i−1} ≤ τ_max        (eqs. 12–13)

where `τ_aux = N + G − τ_cb` is taken from `ModelTerms` (the A2 counterbalance carries part of
the gravity load, the drive limit applies to the motor torque). The limits are tightened by the
`torque_margin` share, a reserve for the one-tick lag of `M, τ_aux`. Rows are divided by
`τ_max` so they are O(1) for the solver.
"""

from __future__ import annotations

import numpy as np

from app.planner.constraints.base import RowLimit
from app.planner.state import TickState


class TorqueLimit(RowLimit):
    """Args:
    tau_max: symmetric motor torque (force) limits, (7,), N·m | N.
    margin: share of `tau_max` kept in reserve, dimensionless, 0 ≤ margin < 1.
    """

    name = "torque"

    def __init__(self, tau_max: np.ndarray, margin: float) -> None:
        self.tau_max = np.asarray(tau_max, dtype=float)
        self.size = len(self.tau_max)
        self.bound = (1.0 - margin) * self.tau_max
        self._scale = 1.0 / self.tau_max
        self._scaled_bound = self.bound * self._scale
        self._dt = float("nan")
        self._offset = np.zeros(self.size)

    def predicted_torque(self, state: TickState, step: np.ndarray) -> np.ndarray:
        """Motor torque `M q̈ + τ_aux` of the step `Δq^i` = exact inverse dynamics at
        `(q^{i−1}, q̇^{i−1}, q̈^i)`, (7,), N·m | N."""
        return state.terms.M @ ((step - state.dq) / state.dt**2) + state.terms.tau_aux

    def compute_rows(
        self, state: TickState, G: np.ndarray, h_l: np.ndarray, h_u: np.ndarray
    ) -> None:
        terms = state.terms
        if state.dt != self._dt:  # row scaling 1/(τ_max ΔT²), constant for one ΔT
            self._dt = state.dt
            self._row_scale = self._scale[:, None] / state.dt**2
        np.multiply(terms.M, self._row_scale, out=G)  # eqs. 12–13, scaled rows
        offset = np.matmul(G, state.dq, out=self._offset)
        offset -= terms.tau_aux * self._scale
        np.subtract(offset, self._scaled_bound, out=h_l)
        np.add(offset, self._scaled_bound, out=h_u)
