"""Hardware stops by braking distance with constant deceleration (eqs. 22–26).

In units of one tick: `d = Δq_j^{i−1}` (the last step, signed), `a = q̈_brake,j ΔT²` (the speed
lost per tick when braking), `δ = q̈_max,j ΔT²` and `v = q̇_max,j ΔT`. The braking distance of
eq. 22 is `s(d) = d² / (2a)` (an upper bound of the sampled braking distance).

Overshoot-safe condition (eq. 26, in the form used here): the largest step this tick may take
toward the stop is `d_w = min(d + δ, v)` (eq. 25's worst case); if

    q_j^{i−1} + d_w + s(d_w) ≥ q_max,j          (toward q_max; mirrored toward q_min)

then the joint brakes: `Δq_j ≤ max(d − a, 0)` (eq. 24 as a bound: at least the constant
deceleration, never reversing on its own). Otherwise any admissible step keeps the invariant
`q_j + s(Δq_j) ≤ q_max,j`, and a braking step keeps it too (`q + d − a + s(d − a) = q + s(d) −
a/2`), so by induction the joint never reaches its stop moving, whatever the reference does.

Eq. 26 of the paper adds the worst-case overshoot to `s(d)` of the last step; using `s(d_w)`
instead also covers the speed gained during that step. The bound replaces the paper's equality
(24): it contains the equality's point and leaves the QP free to brake harder or to move away
from the stop, so it cannot make the problem infeasible where the equality would not.
"""

from __future__ import annotations

import numpy as np

from app.errors import ConfigError
from app.planner.constraints.base import BoxLimit
from app.planner.state import TickState


class HardwareStopLimit(BoxLimit):
    """Args:
    q_min, q_max: joint range (the hardware stops), (7,), m | rad.
    qd_max: speed limits, (7,), m/s | rad/s.
    qdd_max: acceleration limits, (7,), m/s² | rad/s².
    qdd_brake: constant braking deceleration q̈_brake (eq. 22), 0 < q̈_brake ≤ q̈_max, (7,).
    """

    name = "stop"

    def __init__(
        self,
        q_min: np.ndarray,
        q_max: np.ndarray,
        qd_max: np.ndarray,
        qdd_max: np.ndarray,
        qdd_brake: np.ndarray,
    ) -> None:
        self.q_min = np.asarray(q_min, dtype=float)
        self.q_max = np.asarray(q_max, dtype=float)
        self.qd_max = np.asarray(qd_max, dtype=float)
        self.qdd_max = np.asarray(qdd_max, dtype=float)
        self.qdd_brake = np.asarray(qdd_brake, dtype=float)
        if np.any(self.qdd_brake <= 0.0) or np.any(self.qdd_brake > self.qdd_max):
            raise ConfigError(f"qdd_brake = {self.qdd_brake}: need 0 < q̈_brake ≤ q̈_max")
        n = len(self.q_min)
        self.braking = np.zeros(n, dtype=bool)
        """Joints whose braking condition (eq. 26) held in the last `compute_bounds`."""
        self._dt = float("nan")
        # both directions at once: row 0 toward q_max, row 1 toward q_min mirrored (x → −x)
        self._sign = np.array([[1.0], [-1.0]])
        self._limit = np.stack([self.q_max, -self.q_min])
        self._worst = np.zeros((2, n))
        self._reached = np.zeros((2, n))
        self._s = np.zeros((2, n))
        self._brake = np.zeros((2, n), dtype=bool)
        self._moving = np.zeros((2, n), dtype=bool)

    def braking_distance(self, step: np.ndarray, dt: float) -> np.ndarray:
        """Eq. 22 for a step `Δq` (m | rad) per tick: `(Δq/ΔT)² / (2 q̈_brake)`, m | rad."""
        return step**2 / (2.0 * self.qdd_brake * dt**2)

    def _per_tick(self, dt: float) -> None:
        """Constants in units of one tick (a, δ, v of the module docstring) for this ΔT."""
        self._dt = dt
        self._a = self.qdd_brake * dt**2
        self._reach = self.qdd_max * dt**2
        self._v = self.qd_max * dt
        self._half_over_a = 0.5 / self._a

    def compute_bounds(self, state: TickState, lower: np.ndarray, upper: np.ndarray) -> None:
        if state.dt != self._dt:
            self._per_tick(state.dt)
        d, a = state.dq, self._a
        # Row 0: `up = min(d + δ, v)`, the worst-case step toward q_max (eq. 25), and eq. 26
        # `q + up + s(up) ≥ q_max`; row 1 mirrored: `down = min(δ − d, v)` toward q_min and
        # `−q + down + s(down) ≥ −q_min`. Negation is exact, so both equal the one-sided forms.
        worst, reached, s = self._worst, self._reached, self._s
        np.multiply(self._sign, d, out=worst)
        worst += self._reach
        np.minimum(worst, self._v, out=worst)  # eq. 25
        np.multiply(worst, worst, out=s)
        s *= self._half_over_a  # s = Δq² / (2a) (eq. 22 per tick)
        np.multiply(self._sign, state.q, out=reached)
        reached += worst
        reached += s
        np.greater_equal(reached, self._limit, out=self._brake)  # eq. 26
        np.greater(worst, 0.0, out=self._moving)
        self._brake &= self._moving
        brake_up, brake_down = self._brake
        np.logical_or(brake_up, brake_down, out=self.braking)
        if not self.braking.any():
            upper.fill(np.inf)
            lower.fill(-np.inf)
            return
        np.copyto(upper, np.where(brake_up, np.maximum(d - a, 0.0), np.inf))  # eq. 24
        np.copyto(lower, np.where(brake_down, np.minimum(d + a, 0.0), -np.inf))
