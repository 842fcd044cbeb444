"""Cartesian head tracking by a discrete PID velocity law (eq. 31).

The error of tick i is `e^i = x_ref^i ⊖ x^{i−1}` (6,): position difference (m) and rotation
vector `log3(R_ref R^T)` (rad, W axes), both at the planner's commanded state. The law

    v_cmd = v_ref + K_P e + K_D (v_ref − v^i) + K_I Σ e ΔT,      v^i = J Δq^i / ΔT

has the derivative term on this tick's own head velocity error. Solved for the step, it is

    Δx_PID^i = ΔT [v_ref + (K_P e + K_I Σ e ΔT) / (1 + K_D)]   ⇒   min |K1 W (J Δq − Δx_PID)|²

(eq. 31 with the reference velocity as feed-forward; `W = diag(1, 1, 1, L, L, L)` weighs
rotation against position with the lever arm `L`, m/rad). A backward-difference derivative on
`e` instead would put a closed-loop pole at `−K_D`: unstable for the paper's K_D = 2 at any ΔT.
Without constraints, the error decays as `ė = −K_P/(1 + K_D) e`.

Anti-windup: the integral only accumulates while the last solve ran with no active constraint
(conditional integration), and each component is clamped to `±integral_limit`. The position
error is clipped to `max_position_error_m` in norm (direction kept), so a reference 1 km away
asks for no more than a reachable one at that distance would.
"""

from __future__ import annotations

import math

import numpy as np

from app.planner.config import PlannerConfig
from app.planner.criteria.base import Criterion
from app.planner.rotations import quaternion_to_matrix, rotation_error
from app.planner.state import TickState


class HeadTracking(Criterion):
    """K1 rows of eq. 35: `K1 W J Δq = K1 W Δx_PID`. Call `set_reference` before each tick."""

    name = "tracking"
    size = 6

    def __init__(self, config: PlannerConfig) -> None:
        self.kp, self.kd, self.ki = config.kp, config.kd, config.ki
        self.weight = config.k1 * np.array([1.0, 1.0, 1.0] + [config.orientation_weight_m] * 3)
        self.max_position_error = config.max_position_error_m
        self.integral_limit = config.integral_limit_m_s
        self.error = np.zeros(6)
        """Error `e^i` of the last tick, (6,), m and rad."""
        self.integral = np.zeros(6)
        """`Σ e ΔT`, (6,), m·s and rad·s."""
        self.integrate = True
        """Set by the planner: False freezes the integral (anti-windup)."""
        self._p_ref = np.zeros(3)
        self._R_ref = np.eye(3)
        self._v_ref = np.zeros(6)
        self._hold = True
        self._row_weight = self.weight[:, None]
        self._dt = float("nan")
        self._pid = np.zeros(6)
        self._term = np.zeros(6)

    def reset(self) -> None:
        self.integral[:] = 0.0
        self.error[:] = 0.0
        self.integrate = True
        self._hold = True

    def set_reference(
        self, p_WH: np.ndarray, q_WH: np.ndarray, v_WH: np.ndarray, omega_WH: np.ndarray
    ) -> None:
        """Head reference pose (m; quaternion [w, x, y, z]), velocity (m/s) and angular
        velocity (rad/s, W axes). A non-finite value or a zero quaternion: hold the current
        commanded pose at rest instead (the reference names no pose)."""
        values = [*np.ravel(p_WH).tolist(), *np.ravel(v_WH).tolist(), *np.ravel(omega_WH).tolist()]
        finite = all(map(math.isfinite, values))  # on 9 floats cheaper than numpy's isfinite
        ok = finite and quaternion_to_matrix(np.asarray(q_WH, dtype=float), self._R_ref)
        self._hold = not ok
        if ok:
            self._p_ref[:] = p_WH
            self._v_ref[:3] = v_WH
            self._v_ref[3:] = omega_WH

    def compute_rows(self, state: TickState, A: np.ndarray, b: np.ndarray) -> None:
        terms, dt = state.terms, state.dt
        if self._hold:
            self.error[:] = 0.0
            self._v_ref[:] = 0.0
        else:
            position = self.error[:3]
            np.subtract(self._p_ref, terms.p_WH, out=position)
            norm = float(np.sqrt(position @ position))
            if norm > self.max_position_error:
                self.error[:3] *= self.max_position_error / norm
            self.error[3:] = rotation_error(self._R_ref, terms.R_WH)
        if self.integrate:
            np.multiply(self.error, dt, out=self._term)
            self.integral += self._term
            np.maximum(self.integral, -self.integral_limit, out=self.integral)  # clamp
            np.minimum(self.integral, self.integral_limit, out=self.integral)
        if dt != self._dt:
            self._dt, self._b_weight = dt, dt * self.weight
        pid, term = self._pid, self._term
        np.multiply(self.error, self.kp, out=pid)
        np.multiply(self.integral, self.ki, out=term)
        pid += term
        pid /= 1.0 + self.kd
        np.add(self._v_ref, pid, out=b)
        b *= self._b_weight  # eq. 31, weighted as eq. 35
        np.multiply(terms.J, self._row_weight, out=A)
