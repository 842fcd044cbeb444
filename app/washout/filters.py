"""Linear filters of the washout and its sigmoid limiter (paper section V).

Each filter is designed as a continuous transfer function with scipy.signal, discretised at ΔT
with the bilinear (Tustin) transform, and run as a discrete state space, one set of states per
channel, so that a step costs the same whatever the history.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import signal


def high_pass_third_order(omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Third-order Butterworth high-pass s³ / ((s + ω)(s² + ωs + ω²)), −3 dB at ω (rad/s).

    Third order so that the doubly integrated position of a sustained acceleration returns to
    zero (position / acceleration = s / den, zero gain at DC)."""
    num, den = signal.butter(3, omega, btype="highpass", analog=True)
    return np.asarray(num, float), np.asarray(den, float)


class LinearFilter:
    """A SISO transfer function with several outputs, run on independent channels.

    `num` holds one numerator per output (rows), `den` the common denominator; the outputs must
    be proper. x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] for every channel at once.
    """

    def __init__(self, num: np.ndarray, den: np.ndarray, dt: float, channels: int) -> None:
        a, b, c, d = signal.tf2ss(np.atleast_2d(num), den)
        ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt, method="bilinear")
        self.dt = dt
        """Sample time ΔT, s."""
        self.system = (ad, bd, cd, dd)
        """Discrete (A, B, C, D) of one channel."""
        n = ad.shape[0]
        self._n = n
        # One product per step: [x[k+1] | y[k]] = [x[k] | u[k]] @ [[Aᵀ, Cᵀ], [Bᵀ, Dᵀ]].
        self._m = np.block([[ad.T, cd.T], [bd.T, dd.T]])
        # Steady state per unit constant input: x = (I − A)⁻¹ B u.
        self._x_per_unit = np.linalg.solve(np.eye(n) - ad, bd).T
        self._z = np.zeros((channels, n + 1))
        self._out = np.zeros((channels, n + cd.shape[0]))

    def reset(self, u0: Sequence[float] | None = None) -> None:
        """States at rest (zero), or steady for a constant input u0 (one value per channel)."""
        if u0 is None:
            self._z[:, : self._n] = 0.0
        else:
            self._z[:, : self._n] = np.asarray(u0, float)[:, None] * self._x_per_unit

    def step(self, u: Sequence[float]) -> np.ndarray:
        """Outputs y[k] (channels × outputs; a view the next step overwrites) of input u[k]."""
        z, n = self._z, self._n
        z[:, n] = u
        np.matmul(z, self._m, out=self._out)
        z[:, :n] = self._out[:, :n]
        return self._out[:, n:]

    def impulse_l1_norm(self, output: int, horizon_s: float) -> float:
        """Σ|h[k]| of one output's impulse response over horizon_s: the largest |y| a channel
        reaches for any input bounded by 1 (the ℓ1 norm, the ℓ∞-induced gain)."""
        ad, bd, cd, dd = self.system
        dt = self.dt
        steps = int(math.ceil(horizon_s / dt))
        _, (h,) = signal.dimpulse(
            (ad, bd, cd[output : output + 1], dd[output : output + 1], dt), n=steps
        )
        return float(np.abs(h).sum())


def sigmoid_limit(v: Sequence[float], limit: float) -> tuple[float, float, float]:
    """v · L tanh(|v|/L) / |v|: keeps the direction, linear for |v| ≪ L, never exceeds L."""
    x, y, z = v
    norm = math.sqrt(x * x + y * y + z * z)
    if norm < 1e-12:
        return (x, y, z)
    k = limit * math.tanh(norm / limit) / norm
    return (x * k, y * k, z * k)
