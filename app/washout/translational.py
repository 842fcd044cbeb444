"""Translational channel (paper section V-A): aircraft acceleration → head position reference.

    a_A = f_A + g_A                       (eq. 37, our sign f = a − g; g_A gravity in A)
    u_W = sigmoid(K_acc R_WH a_A, L)      (scale, transform into W, limit)
    p_WH = p_0 + HP(s)/s² u_W             (third-order high-pass, double integration)

HP(s) is a third-order Butterworth at ω_HP (−3 dB there). Position per unit acceleration is
s / den(s): zero at DC, so a sustained acceleration washes back to the neutral point p_0. The
limiter bound L is chosen from the filter's ℓ1 gain so that |p_WH − p_0| ≤ max_excursion_m for
every input (|u_W| < L and |p − p_0| ≤ L Σ|h_p[k]|).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from app.washout import quaternion as quat
from app.washout.config import WashoutConfig
from app.washout.filters import LinearFilter, high_pass_third_order, sigmoid_limit

_L1_HORIZON_S_PER_RAD = 60.0
"""Impulse response length for the ℓ1 gain, in units of 1/ω_HP (the tail left is < 1e-12)."""


class TranslationalChannel:
    """Head position, velocity and acceleration offsets in W from the aircraft's acceleration."""

    def __init__(self, config: WashoutConfig, dt: float) -> None:
        num, den = high_pass_third_order(config.omega_hp_rad_s)
        if np.any(num[-2:] != 0.0):
            raise ValueError(f"high-pass numerator {num} has no double zero at s = 0")
        # Outputs per unit of the limited acceleration: position s/den, velocity s²/den,
        # acceleration s³/den (the high-passed acceleration the cell displays).
        outputs = np.zeros((3, len(den)))
        outputs[0, 2:] = num[:-2]
        outputs[1, 1:] = num[:-1]
        outputs[2, :] = num
        self._filter = LinearFilter(outputs, den, dt, channels=3)
        self._k_acc = config.k_acc
        horizon_s = _L1_HORIZON_S_PER_RAD / config.omega_hp_rad_s
        self.position_gain_s2 = self._filter.impulse_l1_norm(0, horizon_s)
        """ℓ1 gain from acceleration (m/s²) to position (m) of the discrete filter, s²."""
        self.acceleration_limit_mps2 = config.max_excursion_m / self.position_gain_s2
        """Sigmoid bound L of the transformed acceleration, m/s²."""

    def reset(
        self, a_A: Sequence[float] | None = None, q_WH: Sequence[float] = quat.IDENTITY
    ) -> None:
        """At rest, or in the steady state of a constant acceleration a_A (m/s², in A) shown in
        the cell's orientation q_WH: then the head is at p_0 and still (s/den is zero at DC)."""
        self._filter.reset(None if a_A is None else self._input(a_A, q_WH))

    def step(self, a_A: Sequence[float], q_WH: Sequence[float]) -> np.ndarray:
        """(3 axes × [position m, velocity m/s, acceleration m/s²]) offsets in W, a buffer
        overwritten by the next step, from the aircraft acceleration a_A (m/s², in A, without
        gravity) shown in the cell's orientation q_WH."""
        return self._filter.step(self._input(a_A, q_WH))

    def _input(self, a_A: Sequence[float], q_WH: Sequence[float]) -> tuple[float, float, float]:
        """u_W = sigmoid(K_acc R_WH a_A, L), m/s²."""
        a_W = quat.rotate(q_WH, a_A)
        k = self._k_acc
        return sigmoid_limit((k * a_W[0], k * a_W[1], k * a_W[2]), self.acceleration_limit_mps2)
