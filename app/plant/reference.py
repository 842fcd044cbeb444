"""The joint reference inside one tick: what the joint controllers track at every substep.

The planner's command of tick k is `(q_k, q̇_k, q̈_k)` with q̇_k = Δq_k/ΔT and
q̈_k = (Δq_k − Δq_{k−1})/ΔT² (eq. 11): q̇_k is the *mean* speed over the tick, not the speed at
its end. The continuous trajectory consistent with eq. 11 is the planner's motion delayed by half
a tick: at the end of tick k the reference is at

    p_1 = q_k − ΔT·q̇_k/2 = (q_{k−1} + q_k)/2,   with speed v_1 = q̇_k,

the midpoint of the step Δq_k. Across the tick it is the cubic Hermite polynomial from the
reference's state (p_0, v_0) at the tick's start to (p_1, v_1), evaluated at the substep instants
τ_j = j·h, j = 0…n−1 (h = ΔT/n), and at τ_n = ΔT for the state of the next tick:

    p(s) = Σ c_m·s^m, m = 0…3, s = τ/ΔT,   c = A⁻¹·[p_0, ΔT·v_0, p_1, ΔT·v_1]

For consistent commands (p_1 − p_0 = ΔT·(v_0 + v_1)/2, i.e. v_0 = q̇_{k−1}) the cubic is exactly
the constant-acceleration segment with acceleration (q̇_k − q̇_{k−1})/ΔT = q̈_k: the reference is
the uniform quadratic B-spline of the planner's positions q_k. Its speed stays between q̇_{k−1}
and q̇_k and its acceleration is q̈_k, so it is inside the limits whenever the commands are.
The command's q̈ is therefore not interpolated (the guard still checks it). After a hold the
cubic re-joins the commanded trajectory from wherever the brake left the reference, continuous in
position and speed.

Without a fresh command the reference brakes to standstill: every joint decelerates at the constant
rate −v_0/T, all stopping together after T = max_i |v_0,i| / (η·q̈_max,i) (η the hold deceleration
share), so the motion keeps its direction in joint space and stays within the acceleration limit;
then it holds that position. From rest this is holding where the reference stands.
"""

from __future__ import annotations

import numpy as np

# Rows: p(0), p'(0), p(1), p'(1) of p(s) = Σ c_m s^m, m = 0…3.
_HERMITE_CONSTRAINTS = np.array(
    [[1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 1, 1], [0, 1, 2, 3]],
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
        s = np.arange(n + 1) / n
        m = np.arange(4)
        powers = s[:, None] ** m  # (n + 1, 4)
        d1 = np.zeros((n + 1, 4))
        d1[:, 1:] = m[1:] * s[:, None] ** (m[1:] - 1)
        d2 = np.zeros((n + 1, 4))
        d2[:, 2:] = m[2:] * (m[2:] - 1) * s[:, None] ** (m[2:] - 2)
        rows = np.stack([powers, d1 / dt, d2 / dt**2], axis=1).reshape(3 * (n + 1), 4)
        # [p0, ΔT·v0, p1, ΔT·v1] from the rows [p0, v0, q, q̇] with p1 = q − ΔT·q̇/2, v1 = q̇
        ends = np.array([[1, 0, 0, 0], [0, dt, 0, 0], [0, 0, 1, -0.5 * dt], [0, 0, 0, dt]])
        self._weights = rows @ np.linalg.solve(_HERMITE_CONSTRAINTS, ends)  # (3(n + 1), 4)
        self._ends = np.zeros((4, q0.size))  # rows p0, v0, q, q̇
        self._samples = np.zeros((n + 1, 3, q0.size))  # substeps 0…n−1, then the tick's end
        self._flat = self._samples.reshape(3 * (n + 1), q0.size)
        self._samples[:, 0] = q0
        self.substeps = self._samples[:n]
        self.state = self._samples[n]
        self._tau = np.arange(n + 1) * (dt / n)
        self._brake_rate = brake_rate

    def follow(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Interpolate from the current state to (q − ΔT·q̇/2, q̇) at the tick's end (eq. 11)."""
        ends = self._ends
        ends[0:2] = self.state[0:2]
        ends[2] = q
        ends[3] = qd
        np.matmul(self._weights, ends, out=self._flat)

    def hold(self) -> None:
        """Brake from the current state to standstill, or hold the position once at rest."""
        q0, v0 = self.state[0].copy(), self.state[1].copy()
        t_stop = float(np.max(np.abs(v0) / self._brake_rate))
        samples = self._samples
        if t_stop == 0.0:
            samples[:, 0] = q0
            samples[:, 1:] = 0.0
            return
        a = -v0 / t_stop
        tau = np.minimum(self._tau, t_stop)[:, None]
        moving = self._tau[:, None] < t_stop
        samples[:, 0] = q0 + v0 * tau + 0.5 * a * tau**2
        samples[:, 1] = np.where(moving, v0 + a * tau, 0.0)
        samples[:, 2] = np.where(moving, a, 0.0)
