"""The joint reference inside one tick: what the joint controllers track at every substep.

A command of tick k is the desired state `(q, q̇, q̈)` at the end of that tick, t_k + ΔT (the
planner's `q^i` is reached after its step Δq^i, eq. 11). Between the state at t_k and the command,
the reference is the quintic Hermite polynomial matching position, speed and acceleration at both
ends, evaluated at the substep instants τ_j = j·h, j = 0…n−1 (h = ΔT/n):

    q(τ) = Σ_m c_m·(τ/ΔT)^m, m = 0…5,   c = A⁻¹·[q_0, ΔT·q̇_0, ΔT²·q̈_0, q_1, ΔT·q̇_1, ΔT²·q̈_1]

Without a fresh command the reference brakes to standstill: every joint decelerates at the constant
rate −q̇_0/T, all stopping together after T = max_i |q̇_0,i| / (η·q̈_max,i) (η the hold deceleration
share), so the motion keeps its direction in joint space and stays within the acceleration limit;
then it holds that position. From rest this is holding the last accepted command position.
"""

from __future__ import annotations

import numpy as np

# Rows: p(0), p'(0), p''(0), p(1), p'(1), p''(1) of p(s) = Σ c_m s^m, m = 0…5.
_HERMITE_CONSTRAINTS = np.array(
    [
        [1, 0, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0],
        [0, 0, 2, 0, 0, 0],
        [1, 1, 1, 1, 1, 1],
        [0, 1, 2, 3, 4, 5],
        [0, 0, 2, 6, 12, 20],
    ],
    dtype=float,
)


class JointReference:
    """Reference `(q, q̇, q̈)` of the 7 joints at each of the n substeps of a tick.

    Args:
        q0: Initial position, at rest, shape (7,), m and rad.
        dt: Sample time ΔT, s.
        substeps: Number n of substeps per tick.
        brake_rate: Deceleration of the hold brake η·q̈_max, shape (7,), m/s² and rad/s².

    After `follow` or `hold`, `substeps[j]` holds the rows (q, q̇, q̈) at τ_j = j·ΔT/n and `state`
    the rows (q, q̇, q̈) at the end of the tick (the start of the next one).
    """

    def __init__(self, q0: np.ndarray, dt: float, substeps: int, brake_rate: np.ndarray) -> None:
        n = substeps
        s = np.arange(n) / n
        m = np.arange(6)
        powers = s[:, None] ** m  # (n, 6)
        d1 = np.zeros((n, 6))
        d1[:, 1:] = m[1:] * s[:, None] ** (m[1:] - 1)
        d2 = np.zeros((n, 6))
        d2[:, 2:] = m[2:] * (m[2:] - 1) * s[:, None] ** (m[2:] - 2)
        rows = np.stack([powers, d1 / dt, d2 / dt**2], axis=1).reshape(3 * n, 6)
        scale = np.diag([1.0, dt, dt**2, 1.0, dt, dt**2])
        self._weights = rows @ np.linalg.solve(_HERMITE_CONSTRAINTS, scale)  # (3n, 6)
        self._ends = np.zeros((6, q0.size))  # rows q0, q̇0, q̈0, q1, q̇1, q̈1
        self._ends[0] = q0
        self.state = self._ends[0:3]
        self._flat = np.zeros((3 * n, q0.size))
        self.substeps = self._flat.reshape(n, 3, q0.size)
        self._tau = np.arange(n + 1) * (dt / n)
        self._brake_rate = brake_rate

    def follow(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
        """Interpolate from the current state to the command `(q, q̇, q̈)` at the tick's end."""
        self._ends[3] = q
        self._ends[4] = qd
        self._ends[5] = qdd
        np.matmul(self._weights, self._ends, out=self._flat)
        self._ends[0:3] = self._ends[3:6]

    def hold(self) -> None:
        """Brake from the current state to standstill, or hold the position once at rest."""
        q0, v0 = self.state[0].copy(), self.state[1].copy()
        t_stop = float(np.max(np.abs(v0) / self._brake_rate))
        if t_stop == 0.0:
            self.substeps[:] = 0.0
            self.substeps[:, 0] = q0
            self.state[1:] = 0.0
            return
        a = -v0 / t_stop
        tau = np.minimum(self._tau, t_stop)[:, None]
        q = q0 + v0 * tau + 0.5 * a * tau**2
        qd = v0 + a * tau
        qdd = np.where(self._tau[:, None] < t_stop, a, 0.0)
        self.substeps[:, 0] = q[:-1]
        self.substeps[:, 1] = qd[:-1]
        self.substeps[:, 2] = qdd[:-1]
        self.state[0] = q[-1]
        self.state[1] = qd[-1] if self._tau[-1] < t_stop else 0.0
        self.state[2] = qdd[-1]
