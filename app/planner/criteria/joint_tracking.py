"""Joint-space tracking of a planned trajectory (the MPC's plan, `planner.kind = "mpc"`).

The plan gives the joint positions `q_p` at every tick. With the tracking error `e = q − q_p` and
its change per tick `d = Δq − Δq_p` (`Δq_p^i = q_p^i − q_p^{i−1}`), the step this criterion asks
for is

    Δq_ref^i = Δq_p^i + (1 − k_d) d^{i−1} − k_p e^{i−1},      min |W (Δq − Δq_ref)|²

which gives the error dynamics `d^i = (1 − k_d) d^{i−1} − k_p e^{i−1}`, `e^i = e^{i−1} + d^i`,
a double pole at `λ = exp(−ω_t ΔT)` for `k_p = (1 − λ)²`, `k_d = 1 − λ²` (ω_t: the tracking
bandwidth, rad/s; critically damped, no overshoot). On the plan (`e = d = 0`) the step is the
plan's own, `Δq_ref = Δq_p`, so an unconstrained tick follows the plan exactly; after a limit
clipped a step, the error decays at ω_t instead of being closed in one tick. `W = 1/(q̇_max ΔT)`
makes the rows dimensionless (the QP's own scaling, app/planner/solve.py).

`error_after` is the same recursion over several ticks, which the MPC uses to predict where the
planner will be when a new plan starts (app/mpc/core.py).
"""

from __future__ import annotations

import math

import numpy as np

from app.planner.criteria.base import Criterion
from app.planner.state import TickState


def tracking_gains(bandwidth_rad_s: float, dt: float) -> tuple[float, float]:
    """`(k_p, k_d)` of the double pole `exp(−ω_t ΔT)` (module docstring)."""
    lam = math.exp(-bandwidth_rad_s * dt)
    return (1.0 - lam) ** 2, 1.0 - lam**2


def error_after(
    e: np.ndarray, d: np.ndarray, ticks: int, gains: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """The tracking error `(e, d)` after `ticks` unconstrained ticks of the law, from `(e, d)`."""
    k_p, k_d = gains
    e, d = np.array(e, dtype=float), np.array(d, dtype=float)
    for _ in range(ticks):
        d = (1.0 - k_d) * d - k_p * e
        e = e + d
    return e, d


class JointTracking(Criterion):
    """7 rows `W Δq = W Δq_ref`. Call `set_reference` before each tick.

    Args:
        qd_max: joint speed limits, (7,), m/s | rad/s (row scaling).
        bandwidth_rad_s: ω_t, rad/s.
        dt: ΔT, s.
    """

    name = "joint_tracking"

    def __init__(self, qd_max: np.ndarray, bandwidth_rad_s: float, dt: float) -> None:
        self.size = len(qd_max)
        self.gains = tracking_gains(bandwidth_rad_s, dt)
        self._w = 1.0 / (np.asarray(qd_max, dtype=float) * dt)
        self._rows = np.diag(self._w)
        self._q_p = np.zeros((3, self.size))
        self._target = np.zeros(self.size)

    def set_reference(self, q_before: np.ndarray, q_last: np.ndarray, q_next: np.ndarray) -> None:
        """The plan at ticks i − 2, i − 1 and i (m | rad)."""
        self._q_p[0], self._q_p[1], self._q_p[2] = q_before, q_last, q_next

    def target(self, state: TickState) -> np.ndarray:
        """`Δq_ref` of this tick at the planner's commanded state (module docstring), (7,)."""
        k_p, k_d = self.gains
        before, last, nxt = self._q_p
        e = state.q - last
        d = state.dq - (last - before)
        np.subtract(nxt, last, out=self._target)
        self._target += (1.0 - k_d) * d - k_p * e
        return self._target

    def compute_rows(self, state: TickState, A: np.ndarray, b: np.ndarray) -> None:
        A[:] = self._rows
        np.multiply(self._w, self.target(state), out=b)
