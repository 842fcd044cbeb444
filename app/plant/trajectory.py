"""A smooth joint test trajectory with consistent q, q̇, q̈: for benchmarks and plant tests.

    q(t) = q_0 + A·(1 − cos ωt),   q̇(t) = A·ω·sin ωt,   q̈(t) = A·ω²·cos ωt

per joint, starting at rest in q_0. Peak speed |A|·ω and peak acceleration |A|·ω².
"""

from __future__ import annotations

import numpy as np


class CosineTrajectory:
    """Per-joint raised cosines.

    Args:
        q0: Start position (7,), m and rad.
        amplitude: A (7,), m and rad (the motion spans q_0 … q_0 + 2A).
        omega: ω (7,), rad/s.
    """

    def __init__(self, q0: np.ndarray, amplitude: np.ndarray, omega: np.ndarray) -> None:
        self.q0 = np.asarray(q0, dtype=float)
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.omega = np.asarray(omega, dtype=float)

    @property
    def peak_speed(self) -> np.ndarray:
        """max |q̇| per joint (7,), m/s and rad/s."""
        return np.abs(self.amplitude) * self.omega

    @property
    def peak_acceleration(self) -> np.ndarray:
        """max |q̈| per joint (7,), m/s² and rad/s²."""
        return np.abs(self.amplitude) * self.omega**2

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at time t (s), each (7,)."""
        phase = self.omega * t
        q = self.q0 + self.amplitude * (1.0 - np.cos(phase))
        qd = self.amplitude * self.omega * np.sin(phase)
        qdd = self.amplitude * self.omega**2 * np.cos(phase)
        return q, qd, qdd
