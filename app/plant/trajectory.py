"""Joint test trajectories with consistent q, q̇, q̈: for benchmarks and plant tests.

`CosineTrajectory`, per joint, starting at rest in q_0, peak speed |A|·ω, peak acceleration |A|·ω²:

    q(t) = q_0 + A·(1 − cos ωt),   q̇(t) = A·ω·sin ωt,   q̈(t) = A·ω²·cos ωt

Its `commands` are the planner's commands (eq. 11) for the positions q((k + 1)·ΔT).

`planner_commands` is a command stream as the planner sends it (eq. 11): from the per-tick steps
Δq_k = ΔT·v_k it commands q_k = q_{k−1} + Δq_k, q̇_k = Δq_k/ΔT, q̈_k = (Δq_k − Δq_{k−1})/ΔT².
`trapezoid_speeds` gives v_k running each joint at given peak speeds and accelerations.
"""

from __future__ import annotations

import math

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

    def commands(self, ticks: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The planner's commands (eq. 11), each (ticks, 7), for q_k = q((k + 1)·ΔT)."""
        positions = np.array([self.sample((k + 1) * dt)[0] for k in range(ticks)])
        return planner_commands(self.q0, np.diff(positions, axis=0, prepend=[self.q0]) / dt, dt)


def _ramp(v_from: float, v_to: float, step: float) -> list[float]:
    """Speeds after each tick from v_from to v_to, changing by `step` a tick (the last by less)."""
    change = v_to - v_from
    ticks = math.ceil(abs(change) / step)
    return [v_from + math.copysign(min(j * step, abs(change)), change) for j in range(1, ticks + 1)]


def trapezoid_speeds(
    peak: np.ndarray, acceleration: np.ndarray, dt: float, cruise_ticks: int
) -> np.ndarray:
    """Per-tick speeds v_k (K, 7): 0 → +peak, cruise, → −peak, cruise, → 0, then rest.

    Each joint changes speed by acceleration·ΔT a tick (the last tick of a ramp by less) and
    holds ±peak for `cruise_ticks` ticks; it ends where it started. Joints that finish early
    rest until the slowest one is done.

    Args:
        peak: Peak speed per joint (7,), signed (the first motion's direction), m/s and rad/s.
        acceleration: |q̈| of the ramps per joint (7,), m/s² and rad/s².
        dt: Sample time ΔT, s.
        cruise_ticks: Ticks at ±peak.
    """
    profiles = []
    for p, a in zip(peak, acceleration, strict=True):
        step = a * dt
        profile = _ramp(0.0, p, step) + [p] * cruise_ticks + _ramp(p, -p, step)
        profile += [-p] * cruise_ticks + _ramp(-p, 0.0, step)
        profiles.append(profile)
    speeds = np.zeros((max(len(p) for p in profiles) + 1, len(profiles)))
    for i, profile in enumerate(profiles):
        speeds[: len(profile), i] = profile
    return speeds


def planner_commands(
    q0: np.ndarray, speeds: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The planner's commands (q_k, q̇_k, q̈_k), each (K, 7), for the steps Δq_k = ΔT·v_k (eq. 11).

    Args:
        q0: Start position, at rest (7,), m and rad.
        speeds: Mean speeds v_k over each tick (K, 7), m/s and rad/s.
        dt: Sample time ΔT, s.
    """
    q = q0 + dt * np.cumsum(speeds, axis=0)
    qdd = np.diff(speeds, axis=0, prepend=0.0) / dt
    return q, speeds.copy(), qdd
